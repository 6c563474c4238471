#pragma once
// Helpers shared by the libstereo tests.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "gridwalk/stereo/matcher.hpp"
#include "gridwalk/stereo/synthetic.hpp"

namespace gridwalk::stereo::testing {

/// The shared data folder, or "" (and the test is skipped, saying why) when it is absent.
inline std::string shared_dataset(const std::string& relative) {
  const std::filesystem::path p =
      std::filesystem::path(GRIDWALK_SHARED_DIR) / "datasets" / relative;
  if (!std::filesystem::exists(p)) return "";
  return p.string();
}

#define GRIDWALK_REQUIRE_SHARED(var, relative)                                                  \
  const std::string var = ::gridwalk::stereo::testing::shared_dataset(relative);                \
  if (var.empty())                                                                              \
  GTEST_SKIP() << "shared dataset " << (relative) << " not found under " << GRIDWALK_SHARED_DIR \
               << "/datasets (../shared is absent)"

/// Number of pixels with this rejection inside `mask` (all pixels when mask is empty).
inline long count_reason(const DisparityImage& d, Rejection r,
                         const cv::Mat1b& mask = cv::Mat1b()) {
  long n = 0;
  for (int y = 0; y < d.rejection.rows; ++y) {
    for (int x = 0; x < d.rejection.cols; ++x) {
      if (!mask.empty() && !mask(y, x)) continue;
      n += d.rejection(y, x) == static_cast<std::uint8_t>(r);
    }
  }
  return n;
}

/// Options with every filter off, so that a test can switch on just the one it checks.
inline MatcherOptions bare_options(int window, int min_d, int num_d) {
  MatcherOptions o;
  o.window = window;
  o.min_disparity = min_d;
  o.num_disparities = num_d;
  o.competitive_filter = o.sharpness_filter = o.min_sad_filter = false;
  o.texture_filter = o.limit_filter = o.spike_filter = false;
  o.window_shift = 0;
  return o;
}

}  // namespace gridwalk::stereo::testing
