// EuRoC / ASL data.csv files: a camera's image list and the ground truth's states.
#include "fuzz_util.hpp"
#include "gridwalk/stereo/dataset.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = gridwalk::fuzz::input_text(data, size);
  const int a = gridwalk::fuzz::expect_input_error_only(
      [&] { gridwalk::stereo::parse_euroc_image_list(text, "cam0/data.csv"); });
  const int b = gridwalk::fuzz::expect_input_error_only([&] {
    gridwalk::stereo::parse_euroc_groundtruth(text, "state_groundtruth_estimate0/data.csv");
  });
  return a | b;
}
