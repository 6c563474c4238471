// Generating walking patterns: the flat and ducking walks (10.9 s of walking each at 5 ms) with
// each preview model. The requirement: under 1 % of the walk's duration (109 ms). Run:
//   build/bench/loco_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "gridwalk/loco/pattern_generator.hpp"

namespace {

using namespace gridwalk::loco;

void BM_Pattern(benchmark::State& state, const char* walk, PreviewModel model) {
  RobotModel robot = RobotModel::load(default_robot_path());
  PatternOptions o;
  o.preview.model = model;
  PatternGenerator g(robot, o);
  const WalkPlan plan =
      load_walk_plan(std::string(GRIDWALK_SOURCE_DIR) + "/datasets/walks/" + walk);
  double duration = 0;
  for (auto _ : state) {
    const Pattern p = g.generate(plan);
    duration = p.samples.back().t;
    benchmark::DoNotOptimize(p.samples.data());
  }
  state.counters["walk_s"] = duration;
}

void BM_MultibodyZmp(benchmark::State& state) {
  RobotModel robot = RobotModel::load(default_robot_path());
  PatternGenerator g(robot);
  const Pattern p = g.generate(
      load_walk_plan(std::string(GRIDWALK_SOURCE_DIR) + "/datasets/walks/flat_walk.yaml"));
  for (auto _ : state) benchmark::DoNotOptimize(multibody_zmp(robot, p, g.sole()).error_max_m);
}

BENCHMARK_CAPTURE(BM_Pattern, flat_time_varying, "flat_walk.yaml", PreviewModel::kTimeVarying)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Pattern, duck_time_varying, "duck_walk.yaml", PreviewModel::kTimeVarying)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Pattern, duck_fixed, "duck_walk.yaml", PreviewModel::kFixedGains)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Pattern, duck_rescheduled, "duck_walk.yaml", PreviewModel::kRescheduled)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MultibodyZmp)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
