// OpenCV YAML stereo calibration (gridwalk stereo --calib F.yaml, map datasets' calib.yaml).
#include "fuzz_util.hpp"
#include "gridwalk/stereo/calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = gridwalk::fuzz::input_file(data, size, ".yaml");
  return gridwalk::fuzz::expect_input_error_only([&] { gridwalk::stereo::load_calibration(path); });
}
