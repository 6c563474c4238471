// PCD point clouds (read through PCL).
#include "fuzz_util.hpp"
#include "gridwalk/stereo/point_cloud.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = gridwalk::fuzz::input_file(data, size, ".pcd");
  return gridwalk::fuzz::expect_input_error_only([&] { gridwalk::stereo::read_pcd(path); });
}
