# Cross-library and command-line tests.
gridwalk_test(cli_test SOURCES cli_test.cpp LIBS gridwalk::stereo gridwalk::map nlohmann_json::nlohmann_json)
target_compile_definitions(cli_test PRIVATE GRIDWALK_EXE="$<TARGET_FILE:gridwalk>"
                           GRIDWALK_TESTING_DIR="${CMAKE_BINARY_DIR}/Testing")
target_link_libraries(cli_test PRIVATE opencv_imgcodecs)
add_dependencies(cli_test gridwalk)
gridwalk_test(sweep_cli_test SOURCES sweep_cli_test.cpp LIBS gridwalk::core nlohmann_json::nlohmann_json)
target_compile_definitions(sweep_cli_test PRIVATE GRIDWALK_EXE="$<TARGET_FILE:gridwalk>")
add_dependencies(sweep_cli_test gridwalk)

# Installs the build into a scratch prefix, then configures, builds and runs a tiny outside
# project that finds it with find_package(gridwalk).
add_test(NAME InstallTest.OutsideProjectFindsTheInstalledPackage
         COMMAND ${CMAKE_COMMAND}
                 -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install_consumer
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_test
                 -DSANITIZE=${GRIDWALK_SANITIZE}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(InstallTest.OutsideProjectFindsTheInstalledPackage PROPERTIES TIMEOUT 600)

gridwalk_test(map_integration_test SOURCES map_integration_test.cpp LIBS gridwalk::map gridwalk::sim)
gridwalk_test(fuzz_regression_test SOURCES fuzz_regression_test.cpp
              LIBS gridwalk::stereo gridwalk::map gridwalk::sim gridwalk::loco)
gridwalk_test(real_data_test SOURCES real_data_test.cpp LIBS gridwalk::map gridwalk::stereo opencv_calib3d)
