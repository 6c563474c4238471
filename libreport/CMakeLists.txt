# The figures (drawn by gnuplot at run time) and the HTML report with its 3D view (three.js,
# bundled by esbuild from the npm registry at build time and built into the library).
option(GRIDWALK_REPORT_VIEWER "Bundle the report's three.js 3D view at build time (needs npm)" ON)
gridwalk_library(report SOURCES src/gnuplot.cpp src/table.cpp src/run_files.cpp src/map_view.cpp
                 src/figures.cpp src/report.cpp src/sweep_report.cpp src/viewer_asset.cpp)
target_link_libraries(gridwalk_report PUBLIC gridwalk::core gridwalk::stereo gridwalk::map gridwalk::sim
                      gridwalk::loco opencv_core PRIVATE opencv_imgcodecs opencv_imgproc nlohmann_json::nlohmann_json
                      Threads::Threads)

find_program(GRIDWALK_NPM npm)
if(GRIDWALK_REPORT_VIEWER AND GRIDWALK_NPM)
  set(viewer_src ${CMAKE_CURRENT_SOURCE_DIR}/viewer)
  set(viewer_build ${CMAKE_CURRENT_BINARY_DIR}/viewer)
  set(viewer_js ${viewer_build}/viewer.bundle.js)
  file(MAKE_DIRECTORY ${viewer_build})
  add_custom_command(
    OUTPUT ${viewer_js}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${viewer_build}/src
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${viewer_src}/package.json ${viewer_src}/package-lock.json
            ${viewer_build}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${viewer_src}/src/viewer.js ${viewer_build}/src
    COMMAND ${GRIDWALK_NPM} ci --no-audit --no-fund --loglevel=error
    COMMAND ${viewer_build}/node_modules/.bin/esbuild src/viewer.js --bundle --minify --format=iife
            --target=es2020 --legal-comments=inline --log-level=warning --outfile=${viewer_js}
    WORKING_DIRECTORY ${viewer_build}
    DEPENDS ${viewer_src}/package.json ${viewer_src}/package-lock.json ${viewer_src}/src/viewer.js
    COMMENT "Bundling the report's 3D view (three.js) with esbuild"
    VERBATIM)
  add_custom_target(gridwalk_report_viewer DEPENDS ${viewer_js})
  add_dependencies(gridwalk_report gridwalk_report_viewer)
  set_source_files_properties(src/viewer_asset.cpp PROPERTIES OBJECT_DEPENDS ${viewer_js})
  target_compile_definitions(gridwalk_report PRIVATE GRIDWALK_VIEWER_JS="${viewer_js}")
else()
  message(STATUS "gridwalk: the report's 3D view is not built (GRIDWALK_REPORT_VIEWER=${GRIDWALK_REPORT_VIEWER}, npm: ${GRIDWALK_NPM})")
endif()

if(GRIDWALK_BUILD_TESTS)
  gridwalk_test(report_test SOURCES tests/report_test.cpp LIBS gridwalk::report gridwalk::sim
                gridwalk::map nlohmann_json::nlohmann_json opencv_imgcodecs)
  # The run folder written from code against the command line's.
  target_compile_definitions(report_test PRIVATE GRIDWALK_EXE="$<TARGET_FILE:gridwalk>"
                             GRIDWALK_TESTING_DIR="${CMAKE_BINARY_DIR}/Testing")
  add_dependencies(report_test gridwalk)
endif()
