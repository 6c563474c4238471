// Scene YAML (render, compare --truth, walk --scene, simulate --scene).
#include "fuzz_util.hpp"
#include "gridwalk/sim/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = gridwalk::fuzz::input_text(data, size);
  return gridwalk::fuzz::expect_input_error_only(
      [&] { gridwalk::sim::parse_scene(text, "fuzz.yaml"); });
}
