// Step files (gridwalk pattern / walk --steps).
#include "fuzz_util.hpp"
#include "gridwalk/loco/walk_plan.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = gridwalk::fuzz::input_text(data, size);
  return gridwalk::fuzz::expect_input_error_only(
      [&] { gridwalk::loco::parse_walk_plan(text, "fuzz.yaml"); });
}
