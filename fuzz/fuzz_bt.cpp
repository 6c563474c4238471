// OctoMap .bt files (gridwalk compare), read through OctoMap.
#include "fuzz_util.hpp"
#include "gridwalk/map/octomap_layer.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = gridwalk::fuzz::input_file(data, size, ".bt");
  return gridwalk::fuzz::expect_input_error_only([&] { gridwalk::map::OctoMapLayer::load(path); });
}
