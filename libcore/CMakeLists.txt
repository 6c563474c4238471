gridwalk_library(core SOURCES src/atomic_file.cpp src/error.cpp)
if(GRIDWALK_BUILD_TESTS)
  gridwalk_test(core_test SOURCES tests/atomic_file_test.cpp LIBS gridwalk::core)
endif()
