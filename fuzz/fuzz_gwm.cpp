// The native map file of either layout (.gwm: gridwalk map --resume, compare, space, report).
#include "fuzz_util.hpp"
#include "gridwalk/map/grid_map.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = gridwalk::fuzz::input_file(data, size, ".gwm");
  return gridwalk::fuzz::expect_input_error_only([&] { gridwalk::map::load_grid_map(path); });
}
