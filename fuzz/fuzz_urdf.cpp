// The URDF loading path (--robot): urdfdom's parser, then the model built in Simbody.
#include "fuzz_util.hpp"
#include "gridwalk/loco/robot_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = gridwalk::fuzz::input_file(data, size, ".urdf");
  return gridwalk::fuzz::expect_input_error_only([&] { gridwalk::loco::RobotModel::load(path); });
}
