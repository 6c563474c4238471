cmake_minimum_required(VERSION 3.22)
# C is enabled because Debian's VTK 9.1 (pulled in by PCL) needs MPI::MPI_C in its config.
project(gridwalk VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)  # Simbody 3.7's headers do not compile as C++20.
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRIDWALK_BUILD_TESTS "Build the unit and integration tests" ON)
option(GRIDWALK_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(GRIDWALK_WERROR "Treat warnings as errors on the project's own targets" ON)
option(GRIDWALK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GRIDWALK_FUZZ "Build the libFuzzer targets in fuzz/ (clang; everything instrumented)" OFF)

include(GNUInstallDirs)
include(cmake/GridwalkTargets.cmake)

if(GRIDWALK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GRIDWALK_FUZZ needs clang (CXX=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # (object-size off: Simbody's Mat row views, instantiated in our code from its headers, bind
  # references past their declared object; ASan still checks every access.)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize=object-size
                      -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GRIDWALK_SANITIZE)
  # (GCC's array-bounds analysis under ASan flags Simbody's Row/Mat views, instantiated from its
  # headers in our code; ASan checks every access at run time.)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
                      -Wno-array-bounds)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d video features2d)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PCL 1.10 REQUIRED COMPONENTS common io)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

if(GRIDWALK_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(GRIDWALK_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Where tests find the read-only shared datasets (they skip, saying why, when it is absent).
set(GRIDWALK_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared" CACHE PATH "The shared data folder")

add_subdirectory(libcore)
add_subdirectory(libstereo)
add_subdirectory(libmap)
add_subdirectory(libodometry)
add_subdirectory(libloco)
add_subdirectory(libestimate)
add_subdirectory(sim)
add_subdirectory(libreport)
add_subdirectory(tools)
if(GRIDWALK_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(GRIDWALK_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(GRIDWALK_FUZZ)
  add_subdirectory(fuzz)
endif()

# --- installation as a CMake package -------------------------------------------------------
include(CMakePackageConfigHelpers)
install(EXPORT gridwalkTargets NAMESPACE gridwalk:: FILE gridwalkTargets.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gridwalk)
configure_package_config_file(cmake/gridwalkConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/gridwalkConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gridwalk)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/gridwalkConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/gridwalkConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/gridwalkConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gridwalk)
