// gridwalk's SAD matcher against OpenCV StereoBM on the same synthetic pairs, single-threaded,
// at the sizes of the Middlebury pairs and of the paper's HRP-2 images. Run:
//   build/bench/stereo_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// and compare the medians of a row pair (the ratio `gridwalk bench stereo` prints on real images).
#include <benchmark/benchmark.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>

#include "gridwalk/stereo/matcher.hpp"
#include "gridwalk/stereo/synthetic.hpp"

namespace {

using namespace gridwalk::stereo;

struct Shape {
  int width, height, num_disparities, window;
};
constexpr Shape kShapes[] = {{384, 288, 16, 9}, {434, 383, 32, 9}, {616, 472, 144, 15}};

const SyntheticPair& pair_for(int index) {
  static SyntheticPair pairs[3];
  static bool made[3] = {false, false, false};
  if (!made[index]) {
    const Shape s = kShapes[index];
    SyntheticOptions so;
    so.size = cv::Size(s.width, s.height);
    so.supersampling = 1;
    so.noise_sigma = 1.0;
    SyntheticLayer back =
        slanted_plane(0.3 * s.num_disparities, 0.0005 * s.num_disparities, 0.0, 3);
    SyntheticLayer front = slanted_plane(0.8 * s.num_disparities, 0.0, 0.0, 4);
    front.region = cv::Rect2d(s.width * 0.4, s.height * 0.3, s.width * 0.3, s.height * 0.4);
    pairs[index] = render_synthetic_pair({back, front}, so);
    made[index] = true;
  }
  return pairs[index];
}

void BM_GridwalkSad(benchmark::State& state) {
  const Shape s = kShapes[state.range(0)];
  const SyntheticPair& p = pair_for(static_cast<int>(state.range(0)));
  MatcherOptions o;
  o.window = s.window;
  o.num_disparities = s.num_disparities;
  o.threads = static_cast<int>(state.range(1));
  SadMatcher matcher(o);
  DisparityImage d;
  for (auto _ : state) {
    if (!matcher.compute(p.left, p.right, &d)) state.SkipWithError("compute failed");
    benchmark::DoNotOptimize(d.disparity_px.data);
  }
  state.counters["valid_pct"] =
      100.0 * d.counts.valid() / static_cast<double>(d.disparity_px.total());
  state.SetLabel(std::to_string(s.width) + "x" + std::to_string(s.height) + " d" +
                 std::to_string(s.num_disparities) + " w" + std::to_string(s.window) + " " +
                 matcher.kernel_name());
}

void BM_OpenCvStereoBM(benchmark::State& state) {
  const Shape s = kShapes[state.range(0)];
  const SyntheticPair& p = pair_for(static_cast<int>(state.range(0)));
  cv::setNumThreads(1);
  cv::Ptr<cv::StereoBM> bm = cv::StereoBM::create(s.num_disparities, s.window);
  bm->setTextureThreshold(10);
  bm->setUniquenessRatio(15);
  bm->setSpeckleWindowSize(100);
  bm->setSpeckleRange(32);
  bm->setDisp12MaxDiff(1);
  cv::Mat out;
  for (auto _ : state) {
    bm->compute(p.left, p.right, out);
    benchmark::DoNotOptimize(out.data);
  }
  state.SetLabel(std::to_string(s.width) + "x" + std::to_string(s.height) + " d" +
                 std::to_string(s.num_disparities) + " w" + std::to_string(s.window));
}

BENCHMARK(BM_GridwalkSad)->ArgsProduct({{0, 1, 2}, {1}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenCvStereoBM)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GridwalkSad)->ArgsProduct({{2}, {2}})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
