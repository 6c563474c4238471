find_package(octomap REQUIRED)
find_package(ZLIB REQUIRED)
set(GRIDWALK_MAP_SOURCES src/grid_spec.cpp src/grid_map.cpp src/dense_map.cpp src/sparse_map.cpp src/octomap_layer.cpp src/map_compare.cpp
    src/map_export.cpp src/stereo_depth.cpp src/map_builder.cpp src/map_kernel_generic.cpp src/view_gain.cpp)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|i.86")
  list(APPEND GRIDWALK_MAP_SOURCES src/map_kernel_avx2.cpp)
  set_source_files_properties(src/map_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2")
else()
  list(APPEND GRIDWALK_MAP_SOURCES src/map_kernel_noavx2.cpp)
endif()
gridwalk_library(map SOURCES ${GRIDWALK_MAP_SOURCES})
# The AVX2 and portable kernels must label every cell alike: no fused multiply-adds.
target_compile_options(gridwalk_map PRIVATE -ffp-contract=off)
target_link_libraries(gridwalk_map PUBLIC gridwalk::core gridwalk::stereo Eigen3::Eigen opencv_core
                      PRIVATE octomap octomath ZLIB::ZLIB opencv_imgproc Threads::Threads)
target_include_directories(gridwalk_map SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
if(GRIDWALK_BUILD_TESTS)
  gridwalk_test(map_test SOURCES tests/grid_spec_test.cpp tests/dense_map_test.cpp tests/sparse_map_test.cpp tests/view_gain_test.cpp
                LIBS gridwalk::map gridwalk::stereo octomap octomath)
  target_include_directories(map_test SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
endif()
