# Google Benchmark programs: speed is measured here, against a peer in the same run, never
# asserted in tests.
add_executable(stereo_bench stereo_bench.cpp)
target_link_libraries(stereo_bench PRIVATE gridwalk::stereo opencv_calib3d benchmark::benchmark)
gridwalk_warnings(stereo_bench)
