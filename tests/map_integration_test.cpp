// The paper's mapping experiments on rendered scenes: stereo -> dense map, scored against the
// scene's true surfaces and cross-checked against OctoMap fed the same range data.
#include <gtest/gtest.h>

#include <cmath>

#include "gridwalk/map/dense_map.hpp"
#include "gridwalk/map/map_builder.hpp"
#include "gridwalk/map/map_compare.hpp"
#include "gridwalk/map/octomap_layer.hpp"
#include "gridwalk/map/stereo_depth.hpp"
#include "gridwalk/sim/renderer.hpp"
#include "gridwalk/sim/scene.hpp"

namespace gridwalk {
namespace {

using map::DenseGridMap;
using map::GridSpec;

struct Views {
  std::vector<map::DepthFrame> stereo, truth;
};

Views render_views(const sim::Scene& scene, const std::vector<Eigen::Isometry3d>& poses) {
  const sim::CameraModel cam;
  const sim::Renderer renderer(scene, cam);
  map::StereoDepth stereo(cam.calibration(), map::StereoDepthOptions());
  Views v;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const sim::RenderedFrame f = renderer.render_stereo(poses[i], i);
    map::DepthFrame d;
    EXPECT_TRUE(stereo.compute(f.left, f.right, poses[i], &d));
    v.stereo.push_back(d);
    d.depth_m = f.depth_m;
    v.truth.push_back(d);
  }
  return v;
}

// A builder of the paper's fixed box.
map::MapBuilderOptions box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double band_near,
                           double band_far, bool octomap = false) {
  map::MapBuilderOptions o;
  o.fixed_grid = true;
  o.grid_min = lo;
  o.grid_max = hi;
  o.map.band_near_m = band_near;
  o.map.band_far_m = band_far;
  o.octomap = octomap;
  return o;
}

map::SurfaceScore score(const map::GridMap& m, const sim::Scene& scene, int tolerance_cells) {
  return map::score_surfaces(
      m.bounds(), map::occupancy_of(m),
      [&](const Eigen::Vector3d& p) { return scene.surface_distance(p); }, tolerance_cells);
}

TEST(MapIntegrationTest, Fig6OneFrameOfTheGateScene) {
  // The paper's Fig. 6: one 616 x 472 frame of the gates, range 1 m to 10 m, map space 2.5 m to
  // 7.5 m deep, 2 m wide, 2 m high from 0.5 m under the floor, 2 cm cells.
  const sim::Scene scene = sim::paper_gate_scene();
  const Views v = render_views(scene, {sim::camera_pose(Eigen::Vector3d(0, 0, 1.3), 0.0, 0.1)});
  const map::MapBuilderOptions o =
      box(Eigen::Vector3d(2.5, -1.0, -0.5), Eigen::Vector3d(7.5, 1.0, 1.5), 1.0, 10.0);
  map::MapBuilder stereo_map(o), truth_map(o);
  ASSERT_TRUE(stereo_map.add(v.stereo[0]));
  ASSERT_TRUE(truth_map.add(v.truth[0]));
  const DenseGridMap& from_stereo = *stereo_map.dense();
  const DenseGridMap& from_truth = *truth_map.dense();
  const GridSpec& g = from_stereo.spec();
  ASSERT_EQ(g.cell_count(), 2560451);
  const map::SurfaceScore s2 = score(from_stereo, scene, 2), t1 = score(from_truth, scene, 1);
  std::printf(
      "Fig. 6: stereo precision %.4f (2 cells), recall %.4f; true depth precision %.4f (1 cell), "
      "occupied %lld / %lld\n",
      s2.precision, s2.recall, t1.precision, static_cast<long long>(s2.occupied),
      static_cast<long long>(t1.occupied));
  EXPECT_GT(s2.occupied, 5000);
  EXPECT_GE(s2.precision, 0.95);
  EXPECT_GT(t1.occupied, 5000);
  EXPECT_EQ(t1.precision, 1.0);
  // The board's front face (x = 4) beside the opening is seen: its cells are occupied.
  map::CellKey c;
  ASSERT_TRUE(g.key_of(Eigen::Vector3d(4.01, 0.75, 1.0), &c));
  EXPECT_EQ(from_truth.occupancy(g.index(c)), map::Occupancy::kOccupied);
  ASSERT_TRUE(g.key_of(Eigen::Vector3d(3.5, 0.0, 0.6), &c));  // in front of the opening: free
  EXPECT_EQ(from_stereo.occupancy(g.index(c)), map::Occupancy::kFree);
}

TEST(MapIntegrationTest, Fig7AccumulationAroundAFigureAndOctoMapCrossCheck) {
  // The paper's Fig. 7: a camera walking a 3 m circle around a human-sized figure, a view every
  // 15 deg, map space 1 m x 1 m x 1.7 m, accumulation band 2 m to 4 m.
  const sim::Scene scene = sim::paper_figure_scene();
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 24; ++i) {
    const double a = i * M_PI / 12;
    poses.push_back(sim::camera_pose(Eigen::Vector3d(3 * std::cos(a), 3 * std::sin(a), 1.3),
                                     a + M_PI, std::atan2(0.5, 3.0)));
  }
  const Views v = render_views(scene, poses);
  map::MapBuilder builder(
      box(Eigen::Vector3d(-0.5, -0.5, 0.0), Eigen::Vector3d(0.5, 0.5, 1.7), 2.0, 4.0, true));
  for (const map::DepthFrame& f : v.stereo) ASSERT_TRUE(builder.add(f));
  map::GridMap& m = builder.map();
  const GridSpec g = m.bounds();
  const map::OctoMapLayer& octo = *builder.octomap();
  std::int64_t previous = -1;
  for (double p_thd : {90.0, 50.0, 10.0}) {
    m.set_p_thd(p_thd);
    const map::SurfaceScore s = score(m, scene, 1);
    std::printf(
        "Fig. 7 p_thd %2.0f %%: precision %.3f recall %.3f occupied %lld, extent x %.2f..%.2f y "
        "%.2f..%.2f z ..%.2f\n",
        p_thd, s.precision, s.recall, static_cast<long long>(s.occupied), s.occupied_min.x(),
        s.occupied_max.x(), s.occupied_min.y(), s.occupied_max.y(), s.occupied_max.z());
    EXPECT_GE(s.precision, 0.85) << p_thd;
    EXPECT_GE(s.recall, 0.95) << p_thd;
    EXPECT_GT(s.occupied, previous);  // a lower threshold keeps more cells
    previous = s.occupied;
    if (p_thd == 50.0) {
      // The figure is 0.28 m deep (x) and 0.60 m across the arms (y); mapped within 6 cm.
      EXPECT_NEAR(s.occupied_min.x(), -0.14, 0.06);
      EXPECT_NEAR(s.occupied_max.x(), 0.14, 0.06);
      EXPECT_NEAR(s.occupied_min.y(), -0.30, 0.06);
      EXPECT_NEAR(s.occupied_max.y(), 0.30, 0.06);
    }
  }
  m.set_p_thd(50);
  const map::OccupancyAt octo_at = [&](const Eigen::Vector3d& p) { return octo.occupancy_at(p); };
  const map::Agreement ag = map::compare_maps(g, map::occupancy_of(m), octo_at);
  const map::SurfaceScore so = map::score_surfaces(
      g, octo_at, [&](const Eigen::Vector3d& p) { return scene.surface_distance(p); }, 1);
  std::printf(
      "dense vs OctoMap: occupied Jaccard %.3f, known agreement %.4f; OctoMap precision %.3f "
      "recall %.3f\n",
      ag.occupied_jaccard, ag.known_agreement, so.precision, so.recall);
  EXPECT_GE(ag.known_agreement, 0.97);
  EXPECT_GE(ag.occupied_jaccard, 0.6);
  EXPECT_GE(so.precision, 0.85);
  EXPECT_GE(so.recall, 0.95);
}

TEST(MapIntegrationTest, SparseMapLabelsRenderedStereoExactlyAsTheDenseBox) {
  // The gate scene seen walking in, yawing and pitching: the sparse blocks and the paper's box
  // hold the same labels and counts in every cell of the box, from the same stereo frames.
  const sim::Scene scene = sim::paper_gate_scene();
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 6; ++i)
    poses.push_back(sim::camera_pose(Eigen::Vector3d(0.3 * i, 0.05 * i, 1.3 - 0.02 * i),
                                     0.04 * (i - 3), 0.05 + 0.03 * i));
  const Views v = render_views(scene, poses);
  map::MapBuilderOptions dense_options =
      box(Eigen::Vector3d(2.5, -1.0, -0.5), Eigen::Vector3d(7.5, 1.0, 1.5), 2.0, 4.0);
  map::MapBuilderOptions sparse_options = dense_options;
  sparse_options.fixed_grid = false;
  map::MapBuilder dense(dense_options), sparse(sparse_options);
  for (const map::DepthFrame& f : v.stereo) {
    ASSERT_TRUE(dense.add(f));
    ASSERT_TRUE(sparse.add(f));
  }
  const DenseGridMap& d = *dense.dense();
  const auto& s = dynamic_cast<const map::SparseGridMap&>(sparse.map());
  const GridSpec& g = d.spec();
  std::int64_t differ = 0, occupied = 0;
  for (std::int64_t i = 0; i < g.cell_count(); ++i) {
    const std::uint32_t a = d.raw()[static_cast<std::size_t>(i)];
    differ += a != s.raw_at_lattice(s.lattice_key_of(g.center(i)));
    occupied += d.occupancy(i) == map::Occupancy::kOccupied;
  }
  EXPECT_GT(occupied, 5000);
  EXPECT_EQ(differ, 0);
  // What the sparse map holds beyond the box: the rest of the frustums' bands (the box is 2 m
  // wide, the views reach past 1.5 m to either side at 4 m).
  const map::MapStats ss = s.stats(), ds = d.stats();
  EXPECT_GT(ss.observed, ds.observed);
  EXPECT_GT(s.bounds().max_corner().y(), 1.5);
  EXPECT_LT(s.bounds().min_corner().y(), -1.5);
}

}  // namespace
}  // namespace gridwalk
