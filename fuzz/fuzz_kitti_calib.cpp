// KITTI odometry calib.txt (gridwalk map --dataset .../sequences/NN).
#include "fuzz_util.hpp"
#include "gridwalk/stereo/dataset.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = gridwalk::fuzz::input_text(data, size);
  return gridwalk::fuzz::expect_input_error_only(
      [&] { gridwalk::stereo::parse_kitti_calibration(text, "calib.txt", cv::Size(1226, 370)); });
}
