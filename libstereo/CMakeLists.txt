set(GRIDWALK_STEREO_SOURCES
  src/calibration.cpp
  src/dataset.cpp
  src/evaluation.cpp
  src/ground_plane.cpp
  src/image_io.cpp
  src/matcher.cpp
  src/point_cloud.cpp
  src/range_image.cpp
  src/sad_kernel_generic.cpp
  src/synthetic.cpp)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|i.86")
  list(APPEND GRIDWALK_STEREO_SOURCES src/sad_kernel_avx2.cpp)
  set_source_files_properties(src/sad_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2")
else()
  list(APPEND GRIDWALK_STEREO_SOURCES src/sad_kernel_noavx2.cpp)
endif()

find_package(yaml-cpp REQUIRED)
gridwalk_library(stereo SOURCES ${GRIDWALK_STEREO_SOURCES})
target_link_libraries(gridwalk_stereo
  PUBLIC gridwalk::core opencv_core opencv_imgproc opencv_calib3d pcl_common
  PRIVATE opencv_imgcodecs pcl_io yaml-cpp Threads::Threads)

if(GRIDWALK_BUILD_TESTS)
  gridwalk_test(stereo_test
    SOURCES tests/matcher_test.cpp tests/filters_test.cpp tests/calibration_test.cpp
            tests/io_test.cpp tests/evaluation_test.cpp tests/dataset_test.cpp
    LIBS gridwalk::stereo opencv_imgcodecs opencv_video)
endif()
# The AVX2 and portable paths must give bit-identical disparities: no fused multiply-adds.
target_compile_options(gridwalk_stereo PRIVATE -ffp-contract=off)
