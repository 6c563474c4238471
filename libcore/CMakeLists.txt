gridwalk_library(core SOURCES src/atomic_file.cpp src/error.cpp src/tum.cpp src/pose_file.cpp src/texture.cpp
                 src/stderr_capture.cpp src/camera.cpp)
target_link_libraries(gridwalk_core PUBLIC Eigen3::Eigen)
if(GRIDWALK_BUILD_TESTS)
  gridwalk_test(core_test SOURCES tests/atomic_file_test.cpp tests/tum_test.cpp tests/pose_file_test.cpp tests/camera_test.cpp
              LIBS gridwalk::core)
endif()
