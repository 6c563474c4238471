// PFM images (disparities, true depth).
#include "fuzz_util.hpp"
#include "gridwalk/stereo/image_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = gridwalk::fuzz::input_file(data, size, ".pfm");
  return gridwalk::fuzz::expect_input_error_only([&] { gridwalk::stereo::read_pfm(path); });
}
