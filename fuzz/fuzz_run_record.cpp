// A sweep's run records: a run folder's summary.json and exit.json (gridwalk sweep --resume).
#include "fuzz_util.hpp"
#include "gridwalk/sim/sweep.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = gridwalk::fuzz::input_text(data, size);
  gridwalk::fuzz::expect_input_error_only(
      [&] { gridwalk::sim::parse_run_summary(text, "summary.json"); });
  return gridwalk::fuzz::expect_input_error_only([&] {
    gridwalk::sim::RunFacts f;
    gridwalk::sim::parse_run_exit(text, "exit.json", &f);
  });
}
