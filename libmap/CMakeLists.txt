find_package(octomap REQUIRED)
find_package(ZLIB REQUIRED)
gridwalk_library(map SOURCES src/grid_spec.cpp src/dense_map.cpp src/octomap_layer.cpp src/map_compare.cpp
                             src/map_export.cpp)
target_link_libraries(gridwalk_map PUBLIC gridwalk::core Eigen3::Eigen opencv_core
                      PRIVATE gridwalk::stereo octomap octomath ZLIB::ZLIB opencv_imgproc Threads::Threads)
target_include_directories(gridwalk_map SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
if(GRIDWALK_BUILD_TESTS)
  gridwalk_test(map_test SOURCES tests/grid_spec_test.cpp tests/dense_map_test.cpp
                LIBS gridwalk::map gridwalk::stereo octomap octomath)
  target_include_directories(map_test SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
endif()
