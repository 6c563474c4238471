# libFuzzer targets, one per reader of outside input (configure with clang and
# -DGRIDWALK_FUZZ=ON; scripts/fuzz.sh does it and runs each for a while on the seed corpus in
# corpus/<target>/).
set(GRIDWALK_FUZZ_TARGETS calibration_yaml calibration_txt pfm pcd gwm bt scene steps tum urdf
    kitti_calib euroc_sensor euroc_csv pose_file robot_config courses run_record)
add_custom_target(fuzz_all)
foreach(t ${GRIDWALK_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE gridwalk::core gridwalk::stereo gridwalk::map gridwalk::sim
                        gridwalk::loco)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_all fuzz_${t})
endforeach()
