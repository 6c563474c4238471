// Robot configuration files (gridwalk pattern / walk --robot-config).
#include "fuzz_util.hpp"
#include "gridwalk/loco/robot_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = gridwalk::fuzz::input_text(data, size);
  return gridwalk::fuzz::expect_input_error_only(
      [&] { gridwalk::loco::RobotConfig::parse(text, "fuzz.yaml"); });
}
