// EuRoC / ASL camera sensor.yaml (gridwalk map --dataset .../mav0).
#include "fuzz_util.hpp"
#include "gridwalk/stereo/dataset.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = gridwalk::fuzz::input_text(data, size);
  return gridwalk::fuzz::expect_input_error_only(
      [&] { gridwalk::stereo::parse_euroc_camera(text, "sensor.yaml"); });
}
