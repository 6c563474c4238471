// Trajectory files of either format, TUM lines or KITTI rows (gridwalk map --poses).
#include "fuzz_util.hpp"
#include "gridwalk/core/pose_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = gridwalk::fuzz::input_text(data, size);
  return gridwalk::fuzz::expect_input_error_only(
      [&] { gridwalk::parse_pose_file(text, "poses.txt"); });
}
