// A course set's courses.json (gridwalk sweep --courses DIR).
#include "fuzz_util.hpp"
#include "gridwalk/sim/courses.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = gridwalk::fuzz::input_text(data, size);
  return gridwalk::fuzz::expect_input_error_only(
      [&] { gridwalk::sim::parse_course_set(text, "courses.json", "/nonexistent", false); });
}
