# Google Benchmark programs: speed is measured here, against a peer in the same run, never
# asserted in tests.
add_executable(stereo_bench stereo_bench.cpp)
target_link_libraries(stereo_bench PRIVATE gridwalk::stereo opencv_calib3d benchmark::benchmark)
gridwalk_warnings(stereo_bench)

add_executable(loco_bench loco_bench.cpp)
target_link_libraries(loco_bench PRIVATE gridwalk::loco benchmark::benchmark)
target_compile_definitions(loco_bench PRIVATE GRIDWALK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gridwalk_warnings(loco_bench)
