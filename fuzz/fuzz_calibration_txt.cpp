// Middlebury calib.txt (gridwalk stereo --calib calib.txt).
#include <filesystem>

#include "fuzz_util.hpp"
#include "gridwalk/stereo/calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The reader knows the format by the name calib.txt.
  const std::string dir = "/tmp/gridwalk_fuzz_calib_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string tmp = gridwalk::fuzz::input_file(data, size, ".txt");
  const std::string path = dir + "/calib.txt";
  std::filesystem::rename(tmp, path);
  return gridwalk::fuzz::expect_input_error_only([&] { gridwalk::stereo::load_calibration(path); });
}
