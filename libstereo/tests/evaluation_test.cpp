#include "gridwalk/stereo/evaluation.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>

#include "gridwalk/core/error.hpp"
#include "gridwalk/stereo/matcher.hpp"
#include "test_util.hpp"

namespace gridwalk::stereo {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(EvaluationTest, CountsBadPixelsStrictlyAndInvalidAsBadInTheAllFigure) {
  cv::Mat1f gt(1, 6), d(1, 6);
  const float g[6] = {5, 5, 5, 5, 5, std::numeric_limits<float>::quiet_NaN()};
  const float e[6] = {5.4f, 6.0f, 6.5f,
                      8.0f, kInf, 1.0f};  // errors 0.4, 1.0, 1.5, 3.0, invalid; unknown GT
  for (int i = 0; i < 6; ++i) {
    gt(0, i) = g[i];
    d(0, i) = e[i];
  }
  const cv::Mat1b mask(1, 6, std::uint8_t{255});
  const RegionScores s = evaluate_region(d, gt, mask);
  EXPECT_EQ(s.pixels, 5);
  EXPECT_EQ(s.valid, 4);
  EXPECT_DOUBLE_EQ(s.density_pct, 80.0);
  EXPECT_DOUBLE_EQ(s.bad0_5_valid_pct, 75.0);  // 1.0, 1.5, 3.0
  EXPECT_DOUBLE_EQ(s.bad1_valid_pct, 50.0);    // 1.0 is not bad at T = 1 (strict)
  EXPECT_DOUBLE_EQ(s.bad2_valid_pct, 25.0);
  EXPECT_DOUBLE_EQ(s.bad1_all_pct, 60.0);  // (2 bad + 1 invalid) / 5
  EXPECT_NEAR(s.rms_px, std::sqrt((0.16 + 1.0 + 2.25 + 9.0) / 4), 1e-6);
  EXPECT_NEAR(s.mean_abs_px, (0.4 + 1.0 + 1.5 + 3.0) / 4, 1e-6);
}

cv::Mat1f stereo_bm(const MiddleburyDataset& ds, int num_disparities) {
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  cv::Ptr<cv::StereoBM> bm = cv::StereoBM::create(num_disparities, 9);
  bm->setTextureThreshold(10);
  bm->setUniquenessRatio(15);
  bm->setSpeckleWindowSize(100);
  bm->setSpeckleRange(32);
  bm->setDisp12MaxDiff(1);
  cv::Mat1s raw;
  bm->compute(ds.left, ds.right, raw);
  cv::setNumThreads(threads);
  cv::Mat1f d(raw.size());
  for (int y = 0; y < raw.rows; ++y) {
    for (int x = 0; x < raw.cols; ++x) d(y, x) = raw(y, x) >= 0 ? raw(y, x) / 16.0f : kInf;
  }
  return d;
}

struct Case {
  const char* name;
  int num_disparities;
  double bm_density, bm_bad1;  // measured on this project's machine (REFERENCES.md)
};

class MiddleburyTest : public ::testing::TestWithParam<Case> {};

TEST_P(MiddleburyTest, DefaultsAreDenserAndMoreAccurateThanStereoBM) {
  const Case c = GetParam();
  GRIDWALK_REQUIRE_SHARED(dir, std::string("middlebury/") + c.name);
  const MiddleburyDataset ds = load_middlebury(dir);
  const RegionScores bm = evaluate_middlebury(stereo_bm(ds, c.num_disparities), ds).nonocc;
  // Our evaluation reproduces the figures measured independently for StereoBM.
  EXPECT_NEAR(bm.density_pct, c.bm_density, 0.1);
  EXPECT_NEAR(bm.bad1_valid_pct, c.bm_bad1, 0.05);

  MatcherOptions o;  // the defaults: only the disparity range changes per pair
  o.num_disparities = c.num_disparities;
  DisparityImage d;
  ASSERT_TRUE(SadMatcher(o).compute(ds.left, ds.right, &d));
  const RegionScores ours = evaluate_middlebury(d.disparity_px, ds).nonocc;
  RecordProperty("gridwalk_density_pct", std::to_string(ours.density_pct));
  RecordProperty("gridwalk_bad1_valid_pct", std::to_string(ours.bad1_valid_pct));
  RecordProperty("stereobm_density_pct", std::to_string(bm.density_pct));
  RecordProperty("stereobm_bad1_valid_pct", std::to_string(bm.bad1_valid_pct));
  std::printf(
      "%s nonocc: gridwalk density %.2f %% bad1 %.2f %% rms %.3f px | StereoBM density %.2f %% "
      "bad1 %.2f %%\n",
      c.name, ours.density_pct, ours.bad1_valid_pct, ours.rms_px, bm.density_pct,
      bm.bad1_valid_pct);
  EXPECT_GE(ours.density_pct, bm.density_pct);
  EXPECT_LE(ours.bad1_valid_pct, bm.bad1_valid_pct);
}

INSTANTIATE_TEST_SUITE_P(Pairs, MiddleburyTest,
                         ::testing::Values(Case{"tsukuba", 16, 89.3, 3.79},
                                           Case{"venus", 32, 84.2, 1.62}),
                         [](const ::testing::TestParamInfo<Case>& param_info) {
                           return std::string(param_info.param.name);
                         });

TEST(MiddleburyLoadTest, MissingFolderOrFileIsNamed) {
  try {
    load_middlebury("/nonexistent/tsukuba");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/tsukuba"), std::string::npos);
  }
}

}  // namespace
}  // namespace gridwalk::stereo
