add_executable(gridwalk src/main.cpp src/stereo_commands.cpp src/map_commands.cpp src/loco_commands.cpp src/sim_commands.cpp
                        src/odometry_commands.cpp src/sweep_commands.cpp src/cli_util.cpp)
target_link_libraries(gridwalk PRIVATE gridwalk::report gridwalk::stereo gridwalk::map gridwalk::sim gridwalk::loco gridwalk::odometry octomap octomath opencv_imgcodecs
                      opencv_calib3d CLI11::CLI11 nlohmann_json::nlohmann_json)
target_include_directories(gridwalk SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
gridwalk_warnings(gridwalk)
install(TARGETS gridwalk EXPORT gridwalkTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
