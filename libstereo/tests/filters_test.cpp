// Each of the paper's filters on an input made to trigger it, and on a clean input it must leave
// alone. Every test switches on only the filter it checks.
#include <gtest/gtest.h>

#include "gridwalk/stereo/evaluation.hpp"
#include "gridwalk/stereo/matcher.hpp"
#include "gridwalk/stereo/synthetic.hpp"
#include "test_util.hpp"

namespace gridwalk::stereo {
namespace {

using testing::bare_options;
using testing::count_reason;

const cv::Size kSize(240, 160);

SyntheticPair render(const std::vector<SyntheticLayer>& layers, double noise = 0.5) {
  SyntheticOptions so;
  so.size = kSize;
  so.noise_sigma = noise;
  return render_synthetic_pair(layers, so);
}

DisparityImage match(const SyntheticPair& p, const MatcherOptions& o) {
  DisparityImage d;
  Status s = SadMatcher(o).compute(p.left, p.right, &d);
  EXPECT_TRUE(s) << s.message();
  return d;
}

cv::Mat1b rect_mask(cv::Rect r) {
  cv::Mat1b m(kSize, std::uint8_t{0});
  m(r).setTo(255);
  return m;
}

// A fronto-parallel textured plane at 12 px: every filter must leave it (almost) whole.
SyntheticPair clean_plane() { return render({slanted_plane(12.0, 0.0, 0.0, 3)}); }

// Pixels with this rejection where every disparity of the range is searched (x >= w + d_max);
// nearer the left edge the true disparity may be out of reach and removing it is right.
long removed_where_all_searched(const DisparityImage& d, Rejection r, const MatcherOptions& o) {
  cv::Mat1b mask(d.rejection.size(), std::uint8_t{0});
  const int x_full = o.window / 2 + std::max(o.max_disparity(), 0);
  mask(cv::Rect(x_full, 0, mask.cols - x_full, mask.rows)).setTo(255);
  return count_reason(d, r, mask);
}

// On a clean input a filter may remove only the rare gross mismatches: every pixel it removes
// had an error over 1 px without it, and they are under 0.05 % of the computed pixels.
void expect_removes_only_errors(const SyntheticPair& p, MatcherOptions with, Rejection r) {
  MatcherOptions without = with;
  switch (r) {
    case Rejection::kLimit:
      without.limit_filter = false;
      break;
    case Rejection::kSpike:
      without.spike_filter = false;
      break;
    default:
      FAIL() << "unsupported";
  }
  const DisparityImage a = match(p, without), b = match(p, with);
  long removed = 0;
  // Where every disparity is searched (near the left edge the true one may be out of reach).
  const int x_full = with.window / 2 + std::max(with.max_disparity(), 0);
  for (int y = 0; y < kSize.height; ++y) {
    for (int x = x_full; x < kSize.width; ++x) {
      if (b.rejection(y, x) != static_cast<std::uint8_t>(r)) continue;
      ++removed;
      EXPECT_GT(std::abs(a.disparity_px(y, x) - p.disparity_px(y, x)), 1.0f)
          << "a correct pixel removed at " << x << "," << y;
    }
  }
  EXPECT_LT(removed, 0.0005 * b.counts.computed);
}

TEST(FilterTest, TextureMaskRemovesAFlatRegionAndKeepsTexture) {
  SyntheticLayer textured = slanted_plane(12.0, 0, 0, 3);
  SyntheticLayer flat = slanted_plane(12.0001, 0, 0, 4);  // in front, over the left half
  flat.region = cv::Rect2d(-100, -100, 100 + 120, 400);
  flat.texture_scale_px = 1e6;  // a blob far larger than the image: no texture at all
  MatcherOptions o = bare_options(9, 0, 24);
  o.texture_filter = true;
  const DisparityImage d = match(render({textured, flat}, 0.0), o);
  const cv::Mat1b flat_area = rect_mask(cv::Rect(30, 10, 80, 140));
  const cv::Mat1b textured_area = rect_mask(cv::Rect(135, 10, 90, 140));
  EXPECT_GT(count_reason(d, Rejection::kTexture, flat_area), 0.95 * 80 * 140);
  EXPECT_EQ(count_reason(d, Rejection::kTexture, textured_area), 0);
  const DisparityImage clean = match(clean_plane(), o);
  EXPECT_EQ(removed_where_all_searched(clean, Rejection::kTexture, o), 0);
}

TEST(FilterTest, LimitFilterRemovesMinimaAtTheEndsOfTheRange) {
  // The plane is at 9 px; the search covers 0..7, so costs fall toward the end of the range and
  // most minima sit on d_max. The filter must remove exactly the pixels whose minimum is at 0 or
  // at the last disparity searched there (7, or x - w near the left edge).
  SyntheticLayer plane = slanted_plane(9.0, 0.0, 0.0, 3);
  plane.texture_scale_px = 8.0;
  const SyntheticPair p = render({plane});
  MatcherOptions o = bare_options(9, 0, 8);
  o.subpixel = false;
  const DisparityImage unfiltered = match(p, o);
  long at_ends = 0;
  for (int y = 0; y < kSize.height; ++y) {
    for (int x = 0; x < kSize.width; ++x) {
      const float v = unfiltered.disparity_px(y, x);
      at_ends += v == 0.0f || v == static_cast<float>(std::min(7, x - 4));
    }
  }
  o.limit_filter = true;
  const DisparityImage d = match(p, o);
  EXPECT_EQ(d.counts.removed(Rejection::kLimit), at_ends);
  EXPECT_GT(d.counts.removed(Rejection::kLimit), 0.8 * d.counts.computed);
  o = bare_options(9, 0, 24);  // 0..23 holds 9
  o.limit_filter = true;
  expect_removes_only_errors(p, o, Rejection::kLimit);
}

TEST(FilterTest, MinSadFilterRemovesPixelsWithNoMatch) {
  // The right image is replaced by an unrelated texture in a band: nothing there matches.
  SyntheticPair p = clean_plane();
  const SyntheticPair other = render({slanted_plane(12.0, 0, 0, 99)});
  other.right(cv::Rect(0, 60, kSize.width, 40)).copyTo(p.right(cv::Rect(0, 60, kSize.width, 40)));
  MatcherOptions o = bare_options(9, 0, 24);
  o.min_sad_filter = true;
  o.min_sad_threshold = 10;
  const DisparityImage d = match(p, o);
  EXPECT_GT(count_reason(d, Rejection::kMinSad, rect_mask(cv::Rect(40, 66, 190, 28))),
            0.9 * 190 * 28);
  const DisparityImage clean = match(clean_plane(), o);
  EXPECT_EQ(removed_where_all_searched(clean, Rejection::kMinSad, o), 0);
}

TEST(FilterTest, SharpnessFilterRemovesFlatCostCurves) {
  // Horizontal stripes: the intensity varies only down the image, so every disparity costs the
  // same and eq. 2 gives Sharp = 0.
  SyntheticPair p = clean_plane();
  for (int y = 0; y < kSize.height; ++y) {
    for (int x = 0; x < 120; ++x) {
      const std::uint8_t v = static_cast<std::uint8_t>(128 + 100 * std::sin(0.9 * y));
      p.left(y, x) = v;
      p.right(y, x) = v;
    }
  }
  MatcherOptions o = bare_options(9, 0, 24);
  o.sharpness_filter = true;
  const DisparityImage d = match(p, o);
  EXPECT_GT(count_reason(d, Rejection::kSharpness, rect_mask(cv::Rect(40, 10, 70, 140))),
            0.95 * 70 * 140);
  const DisparityImage clean = match(clean_plane(), o);
  EXPECT_LT(removed_where_all_searched(clean, Rejection::kSharpness, o),
            0.002 * clean.counts.computed);
}

TEST(FilterTest, CompetitiveFilterRemovesOccludedPixelsThatShareARightPixel) {
  // A board at 24 px in front of a plane at 8 px: the 16 columns left of the board in the left
  // image are hidden from the right camera, so their matches collide with visible pixels'.
  SyntheticLayer back = slanted_plane(8.0, 0, 0, 3);
  SyntheticLayer board = slanted_plane(24.0, 0, 0, 4);
  board.region = cv::Rect2d(130, 30, 60, 100);
  const SyntheticPair p = render({back, board});
  MatcherOptions o = bare_options(7, 0, 32);
  o.competitive_filter = true;
  const DisparityImage d = match(p, o);
  cv::Mat1b occluded = (p.visible == 0) & rect_mask(cv::Rect(110, 40, 30, 80));
  const long occluded_count = cv::countNonZero(occluded);
  ASSERT_GT(occluded_count, 12 * 80);
  EXPECT_GT(count_reason(d, Rejection::kCompetitive, occluded), 0.5 * occluded_count);
  // On the visible board far from its edges, and on a clean plane, one left pixel per right pixel:
  // only the odd noisy mismatch collides with a neighbour (under 0.05 % of the pixels).
  EXPECT_LE(count_reason(d, Rejection::kCompetitive, rect_mask(cv::Rect(145, 45, 40, 70))), 2);
  const DisparityImage clean = match(clean_plane(), o);
  EXPECT_LT(removed_where_all_searched(clean, Rejection::kCompetitive, o), 0.0005 * clean.counts.computed);
}

TEST(FilterTest, SpikeFilterRemovesSmallIslandsAndKeepsLargeOnes) {
  // A 12 x 12 px patch 10 px in front of the plane (144 px < Spike_area 300) and a 30 x 30 px one
  // (900 px): only the small one is a spike.
  SyntheticLayer back = slanted_plane(8.0, 0, 0, 3);
  SyntheticLayer small_patch = slanted_plane(18.0, 0, 0, 4);
  small_patch.region = cv::Rect2d(60, 60, 12, 12);
  SyntheticLayer large_patch = slanted_plane(18.0, 0, 0, 5);
  large_patch.region = cv::Rect2d(150, 50, 30, 30);
  MatcherOptions o = bare_options(5, 0, 24);
  o.spike_filter = true;
  o.spike_threshold = 5.0;  // the paper's Spike_thd
  const DisparityImage d = match(render({back, small_patch, large_patch}), o);
  EXPECT_GT(count_reason(d, Rejection::kSpike, rect_mask(cv::Rect(62, 62, 8, 8))), 0.85 * 64);
  EXPECT_LT(count_reason(d, Rejection::kSpike, rect_mask(cv::Rect(155, 55, 20, 20))), 0.02 * 400);
  expect_removes_only_errors(clean_plane(), o, Rejection::kSpike);
}

TEST(FilterTest, SubpixelInterpolationTurnsIntegersIntoFractions) {
  const SyntheticPair p = render({slanted_plane(10.0, 0.02, 0.0, 8)});
  MatcherOptions o = bare_options(9, 0, 24);
  o.subpixel = false;
  const DisparityImage integer = match(p, o);
  o.subpixel = true;
  const DisparityImage sub = match(p, o);
  long fractional_int = 0, fractional_sub = 0;
  for (int y = 0; y < kSize.height; ++y) {
    for (int x = 0; x < kSize.width; ++x) {
      const float a = integer.disparity_px(y, x), b = sub.disparity_px(y, x);
      if (std::isfinite(a)) fractional_int += a != std::round(a);
      if (std::isfinite(b)) fractional_sub += std::abs(b - std::round(b)) > 0.05f;
    }
  }
  EXPECT_EQ(fractional_int, 0);
  EXPECT_GT(fractional_sub, 0.5 * sub.counts.valid());
  // Mean absolute error (RMS would be dominated by the few gross mismatches no filter removed).
  cv::Mat1b scored = p.visible.clone();
  scored(cv::Rect(0, 0, 4 + 23, kSize.height)).setTo(0);  // where all of 0..23 is searched
  const double mae_int = evaluate_region(integer.disparity_px, p.disparity_px, scored).mean_abs_px;
  const double mae_sub = evaluate_region(sub.disparity_px, p.disparity_px, scored).mean_abs_px;
  EXPECT_NEAR(mae_int, 0.25, 0.03);  // uniform rounding error
  EXPECT_LT(mae_sub, 0.35 * mae_int);
}

TEST(FilterTest, ExtensionsLeftRightAndUniquenessLeaveACleanPlaneAlone) {
  MatcherOptions o = bare_options(9, 0, 24);
  o.left_right_check = true;
  o.uniqueness_ratio = 10;
  const DisparityImage clean = match(clean_plane(), o);
  EXPECT_EQ(removed_where_all_searched(clean, Rejection::kLeftRight, o), 0);
  EXPECT_LT(removed_where_all_searched(clean, Rejection::kUniqueness, o),
            0.002 * clean.counts.computed);
}

}  // namespace
}  // namespace gridwalk::stereo
