#include "gridwalk/stereo/matcher.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../src/sad_kernel.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/stereo/evaluation.hpp"
#include "gridwalk/stereo/synthetic.hpp"
#include "test_util.hpp"

namespace gridwalk::stereo {
namespace {

using testing::bare_options;

cv::Mat1b random_image(cv::Size size, unsigned seed) {
  cv::Mat1b m(size);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> u(0, 255);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) m(y, x) = static_cast<std::uint8_t>(u(rng));
  }
  return m;
}

// The SAD of one window, straight from the definition.
std::uint32_t brute_sad(const cv::Mat1b& L, const cv::Mat1b& R, int x, int y, int d, int w) {
  std::uint32_t s = 0;
  for (int j = -w; j <= w; ++j) {
    for (int i = -w; i <= w; ++i) s += std::abs(int(L(y + j, x + i)) - int(R(y + j, x + i - d)));
  }
  return s;
}

struct KernelRun {
  std::vector<std::int16_t> best, right_best;
  std::vector<std::uint32_t> cost, prev, next, second;
};

// Runs one kernel on a pair directly (no filters) over the whole valid area.
KernelRun run_kernel(const cv::Mat1b& L, const cv::Mat1b& R, int w, int d_min, int n, int shift,
                     bool avx2, bool wide) {
  const int W = L.cols, H = L.rows;
  detail::KernelGeometry g;
  g.width = W;
  g.half = w;
  g.min_disparity = d_min;
  g.num_disparities = n;
  g.padded = (n + 15) / 16 * 16;
  g.x_begin = w + std::max(d_min, 0);
  g.x_full = w + std::max(d_min + n - 1, 0);
  g.x_end = W - w + std::min(d_min, 0);
  g.shift = shift;
  cv::Mat1b rev(H, W + g.padded + 32, std::uint8_t{0});
  for (int y = 0; y < H; ++y) {
    for (int j = 0; j < W; ++j) rev(y, j) = R(y, W - 1 - j);
  }
  detail::KernelImages im{L.ptr<std::uint8_t>(), L.step[0], rev.ptr<std::uint8_t>(), rev.step[0]};
  KernelRun r;
  const size_t px = static_cast<size_t>(W) * H;
  r.best.assign(px, -7);
  r.right_best.assign(px, -7);
  r.cost.assign(px, 0);
  r.prev.assign(px, 0);
  r.next.assign(px, 0);
  r.second.assign(px, 0);
  detail::KernelOutput out{r.best.data(), r.cost.data(),       r.prev.data(),
                           r.next.data(), r.right_best.data(), r.second.data()};
  detail::KernelScratch scratch;
  if (avx2) {
    detail::sad_rows_avx2(im, g, w, H - w, out, &scratch);
  } else {
    detail::sad_rows_generic(im, g, w, H - w, wide, out, &scratch);
  }
  return r;
}

TEST(SadKernelTest, CostsAndMinimaMatchBruteForce) {
  const cv::Mat1b L = random_image({80, 40}, 1), R = random_image({80, 40}, 2);
  const int w = 3, d_min = 2, n = 20;
  const KernelRun r = run_kernel(L, R, w, d_min, n, 0, false, false);
  int checked = 0;
  for (int y = w; y < L.rows - w; y += 3) {
    for (int x = w + d_min + n - 1; x < L.cols - w; x += 2) {
      std::uint32_t best_cost = UINT32_MAX;
      int best_k = -1;
      std::vector<std::uint32_t> costs(n);
      for (int k = 0; k < n; ++k) {
        costs[k] = brute_sad(L, R, x, y, d_min + k, w);
        if (costs[k] < best_cost) {
          best_cost = costs[k];
          best_k = k;
        }
      }
      const size_t i = static_cast<size_t>(y) * L.cols + x;
      ASSERT_EQ(r.best[i], best_k) << "at " << x << "," << y;
      ASSERT_EQ(r.cost[i], best_cost);
      ASSERT_EQ(r.prev[i],
                best_k > 0 ? costs[best_k - 1] : costs[best_k + 1]);  // mirrored at the ends
      ASSERT_EQ(r.next[i], best_k + 1 < n ? costs[best_k + 1] : costs[best_k - 1]);
      std::uint32_t second = UINT32_MAX;
      for (int k = 0; k < n; ++k) {
        if (std::abs(k - best_k) > 1) second = std::min(second, costs[k]);
      }
      ASSERT_EQ(r.second[i], second);
      ++checked;
    }
  }
  EXPECT_GT(checked, 200);
  // Near the left edge only the disparities whose window fits are searched: d <= x - w.
  for (int y = w; y < L.rows - w; y += 5) {
    for (int x = w + d_min; x < w + d_min + n - 1; ++x) {
      const int k_last = x - w - d_min;
      std::uint32_t best_cost = UINT32_MAX;
      int best_k = -1;
      for (int k = 0; k <= k_last; ++k) {
        const std::uint32_t c = brute_sad(L, R, x, y, d_min + k, w);
        if (c < best_cost) {
          best_cost = c;
          best_k = k;
        }
      }
      const size_t i = static_cast<size_t>(y) * L.cols + x;
      ASSERT_EQ(r.best[i], best_k) << "at " << x << "," << y;
      ASSERT_EQ(r.cost[i], best_cost);
      if (k_last > 0 && best_k == k_last) {
        ASSERT_EQ(r.next[i], brute_sad(L, R, x, y, d_min + k_last - 1, w));  // mirrored
      }
    }
  }
}

TEST(SadKernelTest, Avx2AndPortableKernelsAgreeExactly) {
  if (!detail::cpu_has_avx2()) GTEST_SKIP() << "this CPU has no AVX2";
  const cv::Mat1b L = random_image({150, 60}, 3), R = random_image({150, 60}, 4);
  for (int shift : {0, 2}) {
    for (int n : {7, 16, 40}) {
      const KernelRun a = run_kernel(L, R, 2, -3, n, shift, true, false);
      const KernelRun b = run_kernel(L, R, 2, -3, n, shift, false, false);
      const KernelRun c = run_kernel(L, R, 2, -3, n, shift, false, true);
      EXPECT_EQ(a.best, b.best) << "n " << n << " shift " << shift;
      EXPECT_EQ(a.cost, b.cost);
      EXPECT_EQ(a.prev, b.prev);
      EXPECT_EQ(a.next, b.next);
      EXPECT_EQ(a.second, b.second);
      EXPECT_EQ(a.right_best, b.right_best);
      EXPECT_EQ(b.best, c.best);
      EXPECT_EQ(b.cost, c.cost);
    }
  }
}

TEST(SadKernelTest, ShiftedWindowCostIsTheSmallestOfThreeWindows) {
  const cv::Mat1b L = random_image({90, 30}, 5), R = random_image({90, 30}, 6);
  const int w = 2, n = 10, s = 2;
  const KernelRun r = run_kernel(L, R, w, 0, n, s, false, false);
  const int x_begin = w + n - 1, x_end = L.cols - w;
  for (int y = w; y < L.rows - w; y += 4) {
    for (int x = x_begin + s; x < x_end - s; x += 3) {
      std::uint32_t best = UINT32_MAX;
      for (int k = 0; k < n; ++k) {
        const std::uint32_t c =
            std::min({brute_sad(L, R, x - s, y, k, w), brute_sad(L, R, x, y, k, w),
                      brute_sad(L, R, x + s, y, k, w)});
        best = std::min(best, c);
      }
      EXPECT_EQ(r.cost[static_cast<size_t>(y) * L.cols + x], best);
    }
  }
}

TEST(SadKernelTest, RightViewWinnersMatchBruteForce) {
  const cv::Mat1b L = random_image({70, 20}, 7), R = random_image({70, 20}, 8);
  const int w = 1, n = 12;
  const KernelRun r = run_kernel(L, R, w, 0, n, 0, false, false);
  const int x_end = L.cols - w;
  const int y = 10;
  for (int xr = 0; xr < L.cols; ++xr) {
    std::uint32_t best = UINT32_MAX;
    int best_k = -1;
    for (int k = 0; k < n; ++k) {
      const int x = xr + k;
      if (x - k - w < 0 || x >= x_end) continue;  // the window must fit in both images
      const std::uint32_t c = brute_sad(L, R, x, y, k, w);
      if (c < best) {
        best = c;
        best_k = k;
      }
    }
    EXPECT_EQ(r.right_best[static_cast<size_t>(y) * L.cols + xr], best_k) << "xr " << xr;
  }
}

// A slanted, textured plane: d = 20 + 0.03 u + 0.015 v, exactly known at every pixel.
SyntheticPair slanted_pair(double noise = 0.0) {
  SyntheticOptions so;
  so.size = cv::Size(320, 240);
  so.noise_sigma = noise;
  return render_synthetic_pair({slanted_plane(20.0, 0.03, 0.015, 5)}, so);
}

TEST(SadMatcherTest, SubpixelRmsOnASlantedPlaneIsBelowATenthOfAPixel) {
  const SyntheticPair pair = slanted_pair(0.5);
  MatcherOptions o;
  o.num_disparities = 48;
  SadMatcher matcher(o);
  DisparityImage d;
  ASSERT_TRUE(matcher.compute(pair.left, pair.right, &d));
  // Scored where a match was computed (the border has none) and the right camera sees the point.
  const cv::Mat1b scored = pair.visible & (d.rejection != static_cast<int>(Rejection::kBorder));
  const RegionScores s = evaluate_region(d.disparity_px, pair.disparity_px, scored);
  EXPECT_LT(s.rms_px, 0.1);
  EXPECT_GT(s.density_pct, 93.0);  // near the left edge the true 20 px is out of reach of x < 24
  EXPECT_EQ(s.bad1_valid_pct, 0.0);
}

TEST(SadMatcherTest, EquiangularFitBeatsTheParabolaOnSadCosts) {
  // Pixel locking: the parabola pulls sub-pixel estimates toward integers on SAD costs; the
  // symmetric V fit does not. Both are measured on the same pair.
  const SyntheticPair pair = slanted_pair(0.5);
  MatcherOptions o;
  o.num_disparities = 48;
  o.subpixel_fit = SubpixelFit::kParabola;
  DisparityImage para, equi, integer;
  ASSERT_TRUE(SadMatcher(o).compute(pair.left, pair.right, &para));
  o.subpixel_fit = SubpixelFit::kEquiangular;
  ASSERT_TRUE(SadMatcher(o).compute(pair.left, pair.right, &equi));
  o.subpixel = false;
  ASSERT_TRUE(SadMatcher(o).compute(pair.left, pair.right, &integer));
  const double rms_para =
      evaluate_region(para.disparity_px, pair.disparity_px, pair.visible).rms_px;
  const double rms_equi =
      evaluate_region(equi.disparity_px, pair.disparity_px, pair.visible).rms_px;
  const double rms_int =
      evaluate_region(integer.disparity_px, pair.disparity_px, pair.visible).rms_px;
  EXPECT_LT(rms_equi, rms_para);
  EXPECT_LT(rms_para, rms_int);
  EXPECT_NEAR(rms_int, 1.0 / std::sqrt(12.0), 0.05);  // rounding to integers: uniform error
}

TEST(SadMatcherTest, ThreadsGiveBitIdenticalResults) {
  const SyntheticPair pair = slanted_pair(2.0);
  MatcherOptions o;
  o.num_disparities = 48;
  DisparityImage one, four;
  ASSERT_TRUE(SadMatcher(o).compute(pair.left, pair.right, &one));
  o.threads = 4;
  ASSERT_TRUE(SadMatcher(o).compute(pair.left, pair.right, &four));
  EXPECT_EQ(cv::norm(one.rejection, four.rejection, cv::NORM_INF), 0.0);
  EXPECT_EQ(std::memcmp(one.disparity_px.data, four.disparity_px.data,
                        one.disparity_px.total() * sizeof(float)),
            0);
  EXPECT_EQ(one.counts.by_reason, four.counts.by_reason);
}

TEST(SadMatcherTest, SimdAndPortablePathsGiveBitIdenticalResults) {
  if (!detail::cpu_has_avx2()) GTEST_SKIP() << "this CPU has no AVX2";
  const SyntheticPair pair = slanted_pair(3.0);
  for (SubpixelFit fit : {SubpixelFit::kEquiangular, SubpixelFit::kParabola}) {
    MatcherOptions o;
    o.num_disparities = 40;
    o.subpixel_fit = fit;
    o.uniqueness_ratio = 5;
    o.left_right_check = true;
    DisparityImage simd, portable;
    ASSERT_TRUE(SadMatcher(o).compute(pair.left, pair.right, &simd));
    o.simd = false;
    ASSERT_TRUE(SadMatcher(o).compute(pair.left, pair.right, &portable));
    EXPECT_EQ(cv::norm(simd.rejection, portable.rejection, cv::NORM_INF), 0.0);
    EXPECT_EQ(std::memcmp(simd.disparity_px.data, portable.disparity_px.data,
                          simd.disparity_px.total() * sizeof(float)),
              0);
    EXPECT_EQ(simd.counts.by_reason, portable.counts.by_reason);
    EXPECT_GT(simd.counts.valid(), 0.5 * simd.counts.computed);
  }
}

TEST(SadMatcherTest, CountsAddUpToThePixels) {
  const SyntheticPair pair = slanted_pair(2.0);
  MatcherOptions o;
  o.num_disparities = 48;
  DisparityImage d;
  ASSERT_TRUE(SadMatcher(o).compute(pair.left, pair.right, &d));
  std::int64_t sum = 0;
  for (std::int64_t c : d.counts.by_reason) sum += c;
  EXPECT_EQ(sum, static_cast<std::int64_t>(d.disparity_px.total()));
  EXPECT_EQ(d.counts.computed, sum - d.counts.removed(Rejection::kBorder));
  // The border is exactly the window: 4 columns left and right, 4 rows top and bottom (near the
  // left edge the disparities that fit are searched).
  EXPECT_EQ(d.counts.computed, static_cast<std::int64_t>((320 - 8) * (240 - 8)));
  EXPECT_EQ(d.counts.valid(),
            cv::countNonZero((d.disparity_px == d.disparity_px) & (d.disparity_px < 1e30f)));
}

TEST(SadMatcherTest, BadInputsReturnAnErrorNamingTheProblem) {
  MatcherOptions o;
  o.num_disparities = 16;
  SadMatcher m(o);
  DisparityImage d;
  const cv::Mat1b a = random_image({64, 48}, 1), b = random_image({60, 48}, 2);
  Status s = m.compute(a, b, &d);
  EXPECT_FALSE(s);
  EXPECT_NE(s.message().find("64x48"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("60x48"), std::string::npos) << s.message();
  s = m.compute(cv::Mat(), a, &d);
  EXPECT_FALSE(s);
  EXPECT_NE(s.message().find("left"), std::string::npos) << s.message();
  const cv::Mat1b tiny = random_image({20, 20}, 3);
  s = m.compute(tiny, tiny, &d);
  EXPECT_FALSE(s);
  EXPECT_NE(s.message().find("too small"), std::string::npos) << s.message();
  cv::Mat1w deep(48, 64, std::uint16_t{0});
  s = m.compute(deep, deep, &d);
  EXPECT_FALSE(s);
  EXPECT_NE(s.message().find("16 bits"), std::string::npos) << s.message();
}

TEST(MatcherOptionsTest, ValidateNamesEveryBadField) {
  MatcherOptions o;
  o.window = 8;
  o.num_disparities = 0;
  o.threads = 0;
  o.sharpness_threshold = 1.5;
  try {
    o.validate();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("window = 8"), std::string::npos) << m;
    EXPECT_NE(m.find("num-disparities = 0"), std::string::npos) << m;
    EXPECT_NE(m.find("threads = 0"), std::string::npos) << m;
    EXPECT_NE(m.find("sharpness-threshold = 1.5"), std::string::npos) << m;
  }
  EXPECT_NO_THROW(MatcherOptions().validate());
  EXPECT_THROW(SadMatcher{o}, InputError);
}

}  // namespace
}  // namespace gridwalk::stereo
