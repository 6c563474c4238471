# Helpers shared by the project's own targets.

# Warnings (as errors when GRIDWALK_WERROR) on the project's own code only; third-party headers
# come in as SYSTEM includes.
function(gridwalk_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                         -Woverloaded-virtual -Wcast-qual -Wformat=2 -Wimplicit-fallthrough
                         -Wmissing-declarations)
  if(GRIDWALK_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# A library of the project: gridwalk_<name>, alias gridwalk::<name>, exported and installed.
# Public headers live in include/, sources in src/.
function(gridwalk_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES" ${ARGN})
  add_library(gridwalk_${name} ${ARG_SOURCES})
  add_library(gridwalk::${name} ALIAS gridwalk_${name})
  set_target_properties(gridwalk_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME gridwalk_${name}
                        POSITION_INDEPENDENT_CODE ON)
  target_include_directories(gridwalk_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_compile_features(gridwalk_${name} PUBLIC cxx_std_17)
  gridwalk_warnings(gridwalk_${name})
  install(TARGETS gridwalk_${name} EXPORT gridwalkTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

# A GoogleTest program registered with CTest.
function(gridwalk_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    GRIDWALK_SHARED_DIR="${GRIDWALK_SHARED_DIR}"
    GRIDWALK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gridwalk_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

# Files that include Simbody's headers (through gridwalk/loco/simbody.hpp) are compiled as
# Debian's libsimbody 3.7 was, without NDEBUG: its headers change CacheEntryInfo's members under
# #ifndef NDEBUG, and inline State code compiled with NDEBUG corrupts the library's memory.
# (Source properties are per directory: call this where the target is defined.)
function(gridwalk_simbody_sources)
  set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS "-UNDEBUG")
endfunction()
