gridwalk_library(estimate SOURCES src/leg_imu_ekf.cpp src/leg_kinematics.cpp)
target_link_libraries(gridwalk_estimate PUBLIC gridwalk::core gridwalk::loco Eigen3::Eigen)
if(GRIDWALK_BUILD_TESTS)
  gridwalk_test(estimate_test SOURCES tests/estimator_test.cpp
                LIBS gridwalk::estimate gridwalk::sim gridwalk::loco)
endif()
