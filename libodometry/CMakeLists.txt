find_package(Ceres REQUIRED)
gridwalk_library(odometry SOURCES src/stereo_odometry.cpp src/trajectory.cpp)
target_link_libraries(gridwalk_odometry PUBLIC gridwalk::core gridwalk::stereo Eigen3::Eigen opencv_core
                      PRIVATE Ceres::ceres opencv_video opencv_features2d opencv_calib3d opencv_imgproc)
if(GRIDWALK_BUILD_TESTS)
  gridwalk_test(odometry_test SOURCES tests/odometry_test.cpp
                LIBS gridwalk::odometry gridwalk::stereo gridwalk::sim opencv_imgcodecs)
endif()
