// TUM pose files (gridwalk render --poses, dataset poses.txt).
#include "fuzz_util.hpp"
#include "gridwalk/core/tum.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = gridwalk::fuzz::input_text(data, size);
  return gridwalk::fuzz::expect_input_error_only([&] { gridwalk::parse_tum(text, "fuzz.txt"); });
}
