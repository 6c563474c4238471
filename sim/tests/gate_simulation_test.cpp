// The closed-loop gate simulation (issue: the full gate simulation) and the perception pieces it
// adds: free space from the map (gap filling), free lines of sight along depth edges.
#include "gridwalk/sim/gate_simulation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/movable_space.hpp"
#include "gridwalk/loco/robot_config.hpp"
#include "gridwalk/loco/silhouette.hpp"
#include "gridwalk/loco/view_control.hpp"

namespace gridwalk::sim {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// A camera at `position` looking along world +x (x right = -y, y down = -z).
Eigen::Isometry3d looking_forward(const Eigen::Vector3d& position) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  X.translation() = position;
  return X;
}

bool free_at(const loco::FreeSpaceGrid& g, const map::GridSpec& spec, const Eigen::Vector3d& p) {
  map::CellKey c;
  EXPECT_TRUE(spec.key_of(p, &c));
  return g.free[static_cast<std::size_t>(spec.index(c))] != 0;
}

TEST(FreeSpaceTest, NarrowStreaksWithoutRangeAreFilledWideHolesAndSurfacesAreNot) {
  // A wall 3 m ahead seen by a camera at (0, 0, 0.5); a 2-pixel column without range (a depth
  // edge's invalid pixels) and a 40-pixel block without range.
  const map::GridSpec spec = map::GridSpec::from_bounds(Eigen::Vector3d(1.5, -0.6, 0.2),
                                                        Eigen::Vector3d(3.5, 1.3, 0.8), 0.02);
  map::MapOptions mo;
  mo.band_near_m = 1.0;
  map::DenseGridMap m(spec, mo);
  map::DepthFrame f;
  f.camera = map::PinholeCamera{100, 100, 99.5, 49.5, 200, 100};
  f.depth_m = cv::Mat1f(100, 200, 3.0f);
  f.depth_m.colRange(100, 102).setTo(kInf);  // y from -0.005 x to -0.025 x
  f.depth_m.colRange(20, 60).setTo(kInf);    // y from +0.395 x to +0.795 x
  f.X_WC = looking_forward(Eigen::Vector3d(0, 0, 0.5));
  m.integrate(f);
  // The streak 2.5 m ahead is 0.05 m (2.5 cells) wide, at y -0.0125 to -0.0625.
  const Eigen::Vector3d streak(2.5, -0.03, 0.5);
  map::CellKey c;
  ASSERT_TRUE(spec.key_of(streak, &c));
  ASSERT_EQ(m.state(spec.index(c)), map::CellState::kUnknown);
  const loco::FreeSpaceGrid none = free_space_of(m, 1, 0), filled = free_space_of(m, 1, 3);
  EXPECT_FALSE(free_at(none, spec, streak));
  EXPECT_TRUE(free_at(filled, spec, streak));
  EXPECT_TRUE(free_at(filled, spec, Eigen::Vector3d(2.5, -0.2, 0.5)));  // seen free
  // The 40-pixel hole is 0.64 m wide 1.6 m ahead (y 0.63 to 1.27): still not free.
  EXPECT_FALSE(free_at(filled, spec, Eigen::Vector3d(1.6, 0.595 * 1.6, 0.5)));
  // The wall (occupied, x 2.98 to 3.02) stays not free.
  EXPECT_FALSE(free_at(filled, spec, Eigen::Vector3d(3.0, -0.2, 0.5)));
  // Over the whole grid: filling only adds cells, only Unknown ones, none next to an occupied
  // cell.
  std::int64_t added = 0, next_to_occupied = 0;
  for (std::int64_t i = 0; i < spec.cell_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    ASSERT_LE(none.free[k], filled.free[k]);
    if (!filled.free[k] || none.free[k]) continue;
    ++added;
    EXPECT_EQ(m.state(i), map::CellState::kUnknown);
    const Eigen::Vector3d p = spec.center(i);
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          map::CellKey n;
          if (spec.key_of(p + spec.resolution * Eigen::Vector3d(dx, dy, dz), &n))
            next_to_occupied += m.occupancy(spec.index(n)) == map::Occupancy::kOccupied;
        }
      }
    }
  }
  EXPECT_EQ(next_to_occupied, 0);
  // The streak: about 2.5 cells wide over x 1.5 to 2.96, 0.6 m high: some 2000 cells.
  EXPECT_GT(added, 1000);
}

// Stereo of the paper's first board from 1.5 m in front of it, with and without the free lines
// of sight along depth edges; checked against the scene's solids.
TEST(EdgeFreeSpaceTest, SeesThroughAnOpeningWithoutCarvingIntoSolids) {
  const Scene scene = paper_gate_room();
  const CameraModel cam;
  const Renderer renderer(scene, cam);
  const Eigen::Isometry3d X_WC = camera_pose(Eigen::Vector3d(1.2, 0.05, 1.25), 0.0, 0.12);
  const RenderedFrame frame = renderer.render_stereo(X_WC, 3);
  const map::GridSpec spec = map::GridSpec::from_bounds(Eigen::Vector3d(3.2, -1.0, 0.0),
                                                        Eigen::Vector3d(5.2, 1.0, 1.7), 0.02);
  const GateSimOptions defaults;
  std::int64_t unknown_in_opening[2] = {0, 0}, free_in_solid[2] = {0, 0}, free_cells[2] = {0, 0};
  for (int on = 0; on < 2; ++on) {
    map::StereoDepthOptions so = defaults.stereo;
    so.edge_free_space = on == 1;
    map::StereoDepth stereo(cam.calibration(), so);
    map::DepthFrame d;
    ASSERT_TRUE(stereo.compute(frame.left, frame.right, X_WC, &d));
    map::DenseGridMap m(spec, defaults.map);
    m.integrate(d);
    for (std::int64_t i = 0; i < spec.cell_count(); ++i) {
      const Eigen::Vector3d p = spec.center(i);
      const bool free =
          m.state(i) == map::CellState::kObserved && m.occupancy(i) == map::Occupancy::kFree;
      free_cells[on] += free;
      // Closer than a cell to a surface, the cell is the surface's (its occupied layer).
      if (free && scene.inside_solid(p) && scene.surface_distance(p) > spec.resolution)
        ++free_in_solid[on];
      // In the opening's volume just behind the board, seen through it.
      if (p.x() > 4.1 && p.x() < 4.6 && std::abs(p.y()) < 0.4 && p.z() > 0.1 && p.z() < 1.1)
        unknown_in_opening[on] += m.state(i) == map::CellState::kUnknown;
    }
  }
  std::printf(
      "edge-free off/on: free cells %lld / %lld, in solids %lld / %lld, unknown behind the "
      "opening %lld / %lld\n",
      static_cast<long long>(free_cells[0]), static_cast<long long>(free_cells[1]),
      static_cast<long long>(free_in_solid[0]), static_cast<long long>(free_in_solid[1]),
      static_cast<long long>(unknown_in_opening[0]), static_cast<long long>(unknown_in_opening[1]));
  EXPECT_GT(free_cells[1], free_cells[0]);
  EXPECT_LE(free_in_solid[1], free_in_solid[0] + free_cells[1] / 10000);
  EXPECT_LT(unknown_in_opening[1], unknown_in_opening[0] / 2);
}

// A board's part at the image's left edge, beside an opening onto the far floor: in the left
// columns the matcher searches only the disparities that stay in the right image, and a best
// match at the smallest one there says nothing about the depth. Those pixels must not be
// cleared up to the far floor seen through the opening beside them (the board's left part was
// free in the map, 511 cells of it here, and a robot steering through the opening passed 8 mm
// from its edge). Checked against the scene's solids, for the depths searched from 1 m (158
// columns cut short) and from the simulation's 1.7 m.
TEST(EdgeFreeSpaceTest, ClearsNothingWhereTheRangeWasCutShort) {
  Scene scene;
  Gate g;
  g.board_width = 3.0;
  g.openings = {Opening{1.0, 1.6, 0.5, 0.0}};
  scene.gates.push_back(g);
  scene.boxes.push_back({Eigen::Vector3d(10.0, -3.0, 0.0), Eigen::Vector3d(10.2, 3.0, 3.0)});
  const CameraModel cam;
  const Renderer renderer(scene, cam);
  // 3 m before the board, 0.45 m left: the board's left part (y > 1) fills the image's left
  // 110 px.
  const Eigen::Isometry3d X_WC = camera_pose(Eigen::Vector3d(1.0, 0.45, 1.4), 0.0, 0.26);
  const RenderedFrame frame = renderer.render_stereo(X_WC, 5);
  const map::GridSpec spec = map::GridSpec::from_bounds(Eigen::Vector3d(3.5, -1.5, 0.0),
                                                        Eigen::Vector3d(5.0, 1.5, 1.7), 0.02);
  const GateSimOptions defaults;
  for (const double near_m : {1.0, defaults.stereo.depth_near_m}) {
    map::StereoDepthOptions so = defaults.stereo;
    so.depth_near_m = near_m;
    map::StereoDepth stereo(cam.calibration(), so);
    map::DepthFrame d;
    ASSERT_TRUE(stereo.compute(frame.left, frame.right, X_WC, &d));
    map::DenseGridMap m(spec, defaults.map);
    m.integrate(d);
    std::int64_t free_in_board = 0, free_opening = 0;
    for (std::int64_t i = 0; i < spec.cell_count(); ++i) {
      const Eigen::Vector3d p = spec.center(i);
      if (m.state(i) != map::CellState::kObserved || m.occupancy(i) != map::Occupancy::kFree)
        continue;
      if (scene.inside_solid(p) && scene.surface_distance(p) > spec.resolution) ++free_in_board;
      if (p.x() > 4.2 && p.y() > 0.1 && p.y() < 0.9 && p.z() > 0.1 && p.z() < 1.5) ++free_opening;
    }
    std::printf("depths from %.1f m: free cells inside the board %lld, behind the opening %lld\n",
                near_m, static_cast<long long>(free_in_board),
                static_cast<long long>(free_opening));
    EXPECT_EQ(free_in_board, 0) << near_m;
    EXPECT_GT(free_opening, 50000) << near_m;  // the opening is seen through
  }
}

// The background beside a nearer surface's left edge is seen by the left camera only: the
// half-occlusion, about the baseline wide at the surface (B (1 - Z_board / Z_wall)). Next to an
// opening's right edge that background has no range, and the opening's space there stayed
// Unknown: a 0.89 m opening showed 0.82 m free and the robot, which needed 0.85 m, stopped. With
// occlusion_free_space its lines of sight are free up to the wall: the opening's free width at
// the board from one view is within a cell of the truth, against several cells short without,
// and nothing inside the board is cleared.
TEST(OcclusionFreeSpaceTest, TheOpeningsEdgeTheRightCameraCannotSeeIsFree) {
  const Scene scene = parse_scene(
      "gates: [{x: 4.59, thickness: 0.05, board_width: 3, board_height: 2, opening_width: 0.89,\n"
      "         opening_height: 1.34, opening_center_y: 0.31, opening_bottom: 0}]\n"
      "boxes: [{min: [11, -3, 0], max: [11.2, 3, 3]}]\n",
      "occlusion.yaml");
  const CameraModel cam;
  const Renderer renderer(scene, cam);
  const Eigen::Isometry3d X_WC = camera_pose(Eigen::Vector3d(1.95, 0.07, 1.32), 0.0, 0.17);
  const RenderedFrame frame = renderer.render_stereo(X_WC, 2);
  const map::GridSpec spec = map::GridSpec::from_bounds(Eigen::Vector3d(4.0, -1.5, 0.0),
                                                        Eigen::Vector3d(5.0, 1.5, 1.7), 0.02);
  const GateSimOptions defaults;
  double width[2] = {0, 0};
  std::int64_t free_in_board[2] = {0, 0};
  for (int on = 0; on < 2; ++on) {
    map::StereoDepthOptions so = defaults.stereo;
    so.occlusion_free_space = on == 1;
    map::StereoDepth stereo(cam.calibration(), so);
    map::DepthFrame d;
    ASSERT_TRUE(stereo.compute(frame.left, frame.right, X_WC, &d));
    map::DenseGridMap m(spec, defaults.map);
    m.integrate(d);
    auto free_at = [&](const Eigen::Vector3d& p) {
      map::CellKey k;
      if (!spec.key_of(p, &k)) return false;
      const std::int64_t i = spec.index(k);
      return m.state(i) == map::CellState::kObserved && m.occupancy(i) == map::Occupancy::kFree;
    };
    for (std::int64_t i = 0; i < spec.cell_count(); ++i) {
      const Eigen::Vector3d p = spec.center(i);
      if (free_at(p) && scene.inside_solid(p) && scene.surface_distance(p) > spec.resolution)
        ++free_in_board[on];
    }
    // The opening's right edge at the board's back face (its first free cell from the right),
    // the median over the rows 0.3 - 1.1 m up.
    std::vector<double> edges;
    for (double z = 0.31; z < 1.1; z += 0.02) {
      double y = -0.5;
      while (y < 0.31 && !free_at(Eigen::Vector3d(4.63, y, z))) y += 0.02;
      edges.push_back(y - 0.01);  // the cell's right side
    }
    std::nth_element(edges.begin(), edges.begin() + edges.size() / 2, edges.end());
    width[on] = 0.755 - edges[edges.size() / 2];
  }
  std::printf("opening 0.89 m: free to its right edge at the board %.2f m without, %.2f m with; "
              "free in the board %lld / %lld\n",
              width[0], width[1], static_cast<long long>(free_in_board[0]),
              static_cast<long long>(free_in_board[1]));
  EXPECT_LT(width[0], 0.89 - 0.035);       // two cells or more short
  EXPECT_NEAR(width[1], 0.89, 0.02 + 1e-9);  // within a cell
  EXPECT_LE(free_in_board[1], free_in_board[0]);
}

TEST(GateSimOptionsTest, BadOptionsAreNamed) {
  GateSimOptions o;
  o.resolution_m = 0;
  o.frames_per_step = 0;
  o.max_time_s = -1;
  o.map.band_near_m = 1.2;  // nearer than the stereo searches (1.7 m)
  o.min_progress_m = 0;
  o.gaze.max_rad = 1.5;
  try {
    o.validate();
    FAIL();
  } catch (const InputError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("band near = 1.2"), std::string::npos) << w;
    EXPECT_NE(w.find("resolution"), std::string::npos) << w;
    EXPECT_NE(w.find("frames-per-step"), std::string::npos) << w;
    EXPECT_NE(w.find("max-time"), std::string::npos) << w;
    EXPECT_NE(w.find("min-progress = 0"), std::string::npos) << w;
    EXPECT_NE(w.find("gaze (--gaze) = 1.5 (expected 0 (off) to 1 rad)"), std::string::npos) << w;
  }
}

}  // namespace
}  // namespace gridwalk::sim

namespace gridwalk::sim {
namespace {

// One board 4 m ahead and a wall behind it; the map (and the walk) ends 6.5 m ahead.
Scene one_gate(double width, double height, double center_y) {
  Scene s;
  Gate g;
  g.x = 4.0;
  g.openings = {Opening{width, height, center_y, 0.0}};
  s.gates.push_back(g);
  s.boxes.push_back({Eigen::Vector3d(9.0, -3.0, 0.0), Eigen::Vector3d(9.2, 3.0, 3.0)});
  return s;
}

GateSimOptions short_walk() {
  GateSimOptions o;
  o.map_max.x() = 6.5;
  o.max_time_s = 60;
  return o;
}

// What every passing run must show: the goal reached through `gates` gates, no fall, no touch, the
// clearance, and at every step the robot inside the free space the map showed there.
void expect_passed(const GateSimResult& r, int gates, double min_clearance = 0.02) {
  EXPECT_TRUE(r.goal_reached) << r.stop_reason;
  EXPECT_EQ(r.gates_passed, gates) << r.stop_reason;
  EXPECT_FALSE(r.fell) << r.fall_reason;
  EXPECT_EQ(r.scene_contacts, 0);
  EXPECT_GT(r.min_clearance_m, min_clearance);
  for (const StepRecord& s : r.steps) {
    EXPECT_LE(s.robot_width_m, s.free_width_m + 1e-9) << "x " << s.x;
    EXPECT_LE(s.robot_height_m, s.free_height_m + 1e-9) << "x " << s.x;
  }
}

TEST(GateSimulationTest, StopsInFrontOfAGateTooSmallToPassWithoutTouchingIt) {
  // 0.4 m x 0.9 m: lower than the lowest posture (1.07 m), narrower than the narrowest (0.43 m).
  const Scene scene = one_gate(0.4, 0.9, 0.0);
  GateSimulation sim(scene, short_walk());
  const GateSimResult r = sim.run();
  std::printf("too small: stopped %d (%s), final x %.3f, clearance %.3f m, %d frames, %.1f s\n",
              r.stopped, r.stop_reason.c_str(), r.final_x_m, r.min_clearance_m, r.frames,
              r.sim_time_s);
  EXPECT_TRUE(r.stopped);
  EXPECT_NE(r.stop_reason.find("no posture passes"), std::string::npos) << r.stop_reason;
  EXPECT_FALSE(r.fell) << r.fall_reason;
  EXPECT_EQ(r.scene_contacts, 0);
  EXPECT_EQ(r.gates_passed, 0);
  // It stands at the safe distance (0.15 m) from the board, give or take the last step.
  EXPECT_GT(r.min_clearance_m, 0.08);
  EXPECT_LT(r.min_clearance_m, 0.5);
  EXPECT_LT(r.final_x_m, 4.0);
}

TEST(GateSimulationTest, PassesAnOffsetOpeningSteeringIntoIt) {
  // 1.0 m x 1.6 m, its middle 0.3 m to the left of the path.
  const Scene scene = one_gate(1.0, 1.6, 0.3);
  GateSimulation sim(scene, short_walk());
  const GateSimResult r = sim.run();
  std::printf("offset: gates %d/%d, goal %d, stop '%s', clearance %.3f m (%s), final x %.3f\n",
              r.gates_passed, r.gates_total, r.goal_reached, r.stop_reason.c_str(),
              r.min_clearance_m, r.physics.min_clearance_link.c_str(), r.final_x_m);
  expect_passed(r, 1);
  for (const StepRecord& s : r.steps) {
    if (std::abs(s.x - 4.0) < 0.2) {
      EXPECT_GT(s.y, 0.15) << "x " << s.x;
    }
  }
}

}  // namespace
}  // namespace gridwalk::sim

namespace gridwalk::sim {
namespace {

TEST(GateSimulationTest, PassesANarrowOpeningTwistingTheTrunkAndFoldingTheArms) {
  // The paper's second board alone: 0.8 m x 1.6 m, narrower than the walking posture (0.76 m
  // with the margins of 0.07 m a side).
  const Scene scene = one_gate(0.8, 1.6, 0.0);
  GateSimulation sim(scene, short_walk());
  const GateSimResult r = sim.run();
  double narrowest = 1e9;
  for (const StepRecord& s : r.steps) narrowest = std::min(narrowest, s.robot_width_m);
  std::printf("narrow: gates %d/%d, goal %d, stop '%s', clearance %.3f m (%s), narrowest %.3f m\n",
              r.gates_passed, r.gates_total, r.goal_reached, r.stop_reason.c_str(),
              r.min_clearance_m, r.physics.min_clearance_link.c_str(), narrowest);
  expect_passed(r, 1);
  EXPECT_LE(narrowest, 0.8 - 2 * 0.07);
}

}  // namespace
}  // namespace gridwalk::sim

namespace gridwalk::sim {
namespace {

TEST(GateSimulationTest, DucksUnderALowOpeningOnlyAsMuchAsItNeedsAndRisesAfter) {
  // The paper's first board alone, 1.0 m x 1.2 m; the map and walk go on to 8.5 m.
  const Scene scene = one_gate(1.0, 1.2, 0.0);
  GateSimOptions o = short_walk();
  o.map_max.x() = 8.5;
  GateSimulation sim(scene, o);
  const GateSimResult r = sim.run();
  double lowest = 1e9, lowest_x = 0;
  for (const StepRecord& s : r.steps) {
    if (s.robot_height_m < lowest) {
      lowest = s.robot_height_m;
      lowest_x = s.x;
    }
  }
  const StepRecord& last = r.steps.back();
  std::printf(
      "low: gates %d/%d, goal %d, stop '%s', clearance %.3f m (%s), lowest %.3f m at x "
      "%.2f, last %.3f m at x %.2f\n",
      r.gates_passed, r.gates_total, r.goal_reached, r.stop_reason.c_str(), r.min_clearance_m,
      r.physics.min_clearance_link.c_str(), lowest, lowest_x, last.robot_height_m, last.x);
  expect_passed(r, 1);
  // Standing until the opening is within reach of the smallest rate, then down to under the
  // opening less the clearance. Behind the board the map's ceiling stays the opening's shadow
  // (1.14 to 1.18 m: the cells above were never in view) for about a metre, so the robot stays
  // low there until it sees them (at most the lowest posture, 1.072 m), then up again.
  for (const StepRecord& s : r.steps) {
    if (s.x < 2.5) {
      EXPECT_GT(s.robot_height_m, 1.49) << "x " << s.x;
    }
    if (s.x > 3.9 && s.x < 4.2) {  // under the board: below its top less the clearance
      EXPECT_LE(s.robot_height_m, 1.2 - 0.04 + 1e-9) << "x " << s.x;
    }
  }
  EXPECT_LE(lowest, 1.2 - 0.03);
  EXPECT_GT(lowest, 1.07);
  EXPECT_GT(lowest_x, 3.5);
  EXPECT_LT(lowest_x, 5.5);
  EXPECT_GT(last.robot_height_m, 1.45);
}

}  // namespace
}  // namespace gridwalk::sim

namespace gridwalk::sim {
namespace {

// The ablation of perception (--depth-source truth): the same walk's views mapped from the
// renderer's true depths instead of the matched pair. Through one board, 8 s: the cells that
// stereo leaves without a range (the texture too fine at a distance, grazing surfaces, the
// filters' rejections) get one, so the map labels more cells and leaves almost none unknown,
// and its surfaces are thinner; the walk's views are as many (the truth replaces the depths
// only).
TEST(GateSimulationTest, TrueDepthsLabelTheCellsStereoLeavesUnknown) {
  const Scene scene = one_gate(1.0, 1.2, 0.0);
  GateSimOptions o = short_walk();
  o.max_time_s = 8;
  map::MapStats st[2];
  int frames[2] = {0, 0};
  for (int run = 0; run < 2; ++run) {
    o.depth_source = run == 0 ? DepthSource::kStereo : DepthSource::kTruth;
    GateSimulation sim(scene, o);
    const GateSimResult r = sim.run();
    st[run] = sim.map().stats();
    frames[run] = r.frames;
    std::printf("  %s: %d frames, %lld observed, %lld unknown, %lld occupied, %lld free\n",
                depth_source_name(o.depth_source), r.frames,
                static_cast<long long>(st[run].observed), static_cast<long long>(st[run].unknown),
                static_cast<long long>(st[run].occupied), static_cast<long long>(st[run].free));
  }
  EXPECT_EQ(frames[0], frames[1]);
  // Measured: 278,774 cells in view left without a range by stereo, none by the truth; 2.6 %
  // more cells labelled; 35 % fewer occupied (matching widens surfaces by a cell or two).
  EXPECT_GT(st[0].unknown, 100000);
  EXPECT_LT(st[1].unknown, st[0].unknown / 100);
  EXPECT_GT(st[1].observed, st[0].observed);
  EXPECT_LT(st[1].occupied, st[0].occupied);
  EXPECT_EQ(parse_depth_source("truth"), DepthSource::kTruth);
  EXPECT_THROW(parse_depth_source("lidar"), InputError);
}

TEST(GateSimulationTest, ThePapersGatesAllPassedSeeingThemOnlyThroughStereo) {
  // The default scene of gridwalk simulate: 1.0 x 1.2 m at 4 m, 0.8 x 1.6 m at 7 m and 10 m.
  const Scene scene = paper_gate_room();
  GateSimulation sim(scene, GateSimOptions());
  const GateSimResult r = sim.run();
  double lowest = 1e9, lowest_x = 0, narrowest_at_7 = 1e9;
  for (const StepRecord& s : r.steps) {
    if (s.robot_height_m < lowest) {
      lowest = s.robot_height_m;
      lowest_x = s.x;
    }
    if (std::abs(s.x - 7.0) < 0.2) narrowest_at_7 = std::min(narrowest_at_7, s.robot_width_m);
  }
  std::printf(
      "paper gates: %d/%d passed, goal %d, fell %d, contacts %d, clearance %.3f m (%s at %.2f s), "
      "final x %.3f, lowest %.3f m at x %.2f, narrowest at gate 2 %.3f m, %d frames, sim %.1f s, "
      "wall %.1f s\n",
      r.gates_passed, r.gates_total, r.goal_reached, r.fell, r.scene_contacts, r.min_clearance_m,
      r.physics.min_clearance_link.c_str(), r.physics.min_clearance_t_s, r.final_x_m, lowest,
      lowest_x, narrowest_at_7, r.frames, r.sim_time_s, r.wall_time_s);
  EXPECT_EQ(r.gates_total, 3);
  expect_passed(r, 3);
  // Down for the first board only (and over the metre behind it that the map shows only up to
  // the opening's shadow), narrow for the second; standing straight at the end.
  EXPECT_LT(lowest, 1.2 - 0.04 + 1e-9);
  EXPECT_GT(lowest_x, 3.5);
  EXPECT_LT(lowest_x, 5.5);
  for (const StepRecord& s : r.steps) {
    // Up again at the second board: 1.38 - 1.46 m over seeds 1 to 3 (the space seen above
    // the first opening's 1.2 m behind it depends on where across the robot looked through it),
    // well above the 1.11 m under the first.
    if (s.x > 6.6 && s.x < 7.3) {
      EXPECT_GT(s.robot_height_m, 1.33) << "x " << s.x;
    }
  }
  EXPECT_LE(narrowest_at_7, 0.8 - 2 * 0.08 + 1e-9);
  EXPECT_GT(r.steps.back().robot_height_m, 1.49);
}

}  // namespace
}  // namespace gridwalk::sim

namespace gridwalk::sim {
namespace {

TEST(GateSimulationTest, TheSameInputsGiveBitIdenticalMapsAndTrajectoriesOnAnyThreads) {
  const Scene scene = one_gate(1.0, 1.2, 0.0);
  GateSimOptions o = short_walk();
  o.max_time_s = 8;
  std::vector<std::uint32_t> cells[2];
  std::vector<TraceRow> trace[2];
  for (int run = 0; run < 2; ++run) {
    o.render.threads = 1 + run;
    o.stereo.matcher.threads = 1 + run;
    o.map.threads = 1 + run;
    GateSimulation sim(scene, o);
    const GateSimResult r = sim.run();
    cells[run] = dynamic_cast<const map::DenseGridMap&>(sim.map()).raw();
    trace[run] = r.physics.trace;
  }
  ASSERT_EQ(cells[0].size(), cells[1].size());
  EXPECT_TRUE(cells[0] == cells[1]);
  ASSERT_EQ(trace[0].size(), trace[1].size());
  ASSERT_GT(trace[0].size(), 1000u);
  std::size_t differing = 0;
  for (std::size_t i = 0; i < trace[0].size(); ++i) {
    const TraceRow &a = trace[0][i], &b = trace[1][i];
    differing += a.t != b.t || a.base != b.base || a.trunk_roll_deg != b.trunk_roll_deg ||
                 a.trunk_pitch_deg != b.trunk_pitch_deg || a.cop != b.cop;
  }
  EXPECT_EQ(differing, 0u);
}

}  // namespace
}  // namespace gridwalk::sim

// Issue 17: scenes beyond three boards on a line, and impassable variants. None of them is one
// the issue reports (a 1.0 x 1.3 m opening 0.4 m off the path, a corridor then an offset
// opening).
namespace gridwalk::sim {
namespace {

Box box(double x0, double y0, double z0, double x1, double y1, double z1) {
  return {Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1)};
}

Gate board(double x, std::vector<Opening> openings) {
  Gate g;
  g.openings.clear();  // (GCC 12 warns, wrongly, of the default opening otherwise)
  g.x = x;
  g.board_width = 3.0;
  g.openings = std::move(openings);
  return g;
}

// A 3 m wide map (the boards as wide) to map_end, a wall behind it.
GateSimResult run_wide(Scene s, double map_end, PoseSource source = PoseSource::kEstimated,
                       double gaze_rad = GateSimOptions().gaze.max_rad) {
  s.boxes.push_back(box(map_end + 2.5, -3.0, 0.0, map_end + 2.7, 3.0, 3.0));
  GateSimOptions o;
  o.pose_source = source;
  o.gaze.max_rad = gaze_rad;
  o.map_min.y() = -1.5;
  o.map_max.y() = 1.5;
  o.map_max.x() = map_end;
  o.max_time_s = 90;
  GateSimulation sim(s, o);
  GateSimResult r = sim.run();
  std::printf(
      "  gates %d/%d, goal %d, stopped %d '%s', contacts %d, clearance %.3f m (%s), final x "
      "%.3f, %zu steps\n",
      r.gates_passed, r.gates_total, r.goal_reached, r.stopped, r.stop_reason.c_str(),
      r.scene_contacts, r.min_clearance_m, r.physics.min_clearance_link.c_str(), r.final_x_m,
      r.steps.size());
  return r;
}

// Passed: as expect_passed, and every step inside the free run the map showed there.
void expect_through(const GateSimResult& r, int gates) {
  expect_passed(r, gates);
  for (const StepRecord& s : r.steps) {
    EXPECT_LE(s.free_right_m, s.y + 1e-9) << "x " << s.x;
    EXPECT_GE(s.free_left_m, s.y - 1e-9) << "x " << s.x;
  }
}

// Stopped untouched in front of an obstacle whose front is at x_front, saying why.
void expect_stopped_before(const GateSimResult& r, double x_front) {
  EXPECT_TRUE(r.stopped);
  EXPECT_FALSE(r.goal_reached);
  EXPECT_NE(r.stop_reason.find("no posture passes at x = "), std::string::npos) << r.stop_reason;
  EXPECT_FALSE(r.fell) << r.fall_reason;
  EXPECT_EQ(r.scene_contacts, 0);
  EXPECT_GT(r.min_clearance_m, 0.08);
  EXPECT_LT(r.final_x_m, x_front);
  // The place named is the obstacle's, not where the robot stood.
  const std::size_t at = r.stop_reason.find("x = ");
  ASSERT_NE(at, std::string::npos);
  const double x_named = std::stod(r.stop_reason.substr(at + 4));
  EXPECT_GT(x_named, x_front - 0.05) << r.stop_reason;
  EXPECT_LT(x_named, x_front + 0.6) << r.stop_reason;
}

double y_at_x(const GateSimResult& r, double x) {
  double best = 1e9, y = 0;
  for (const StepRecord& s : r.steps)
    if (std::abs(s.x - x) < best) {
      best = std::abs(s.x - x);
      y = s.y;
    }
  return y;
}

// A sparse map within the dense one's box gives the same walk, bit for bit: the same steps and
// the same physics trace (the planner reads the dense window of the sparse map's cells).
TEST(GrowingMapTest, ASparseMapInsideTheBoxWalksBitForBitAsTheDenseOne) {
  const Scene scene = one_gate(1.0, 1.2, 0.3);
  GateSimOptions o = short_walk();
  o.max_time_s = 10;
  GateSimResult r[2];
  for (int run = 0; run < 2; ++run) {
    o.map_layout = run == 0 ? map::MapLayout::kDense : map::MapLayout::kSparse;
    GateSimulation sim(scene, o);
    r[run] = sim.run();
    EXPECT_EQ(sim.map().layout(), o.map_layout);
  }
  ASSERT_GT(r[0].steps.size(), 8u);
  ASSERT_EQ(r[0].steps.size(), r[1].steps.size());
  for (std::size_t i = 0; i < r[0].steps.size(); ++i) {
    EXPECT_EQ(r[0].steps[i].x, r[1].steps[i].x) << i;
    EXPECT_EQ(r[0].steps[i].y, r[1].steps[i].y) << i;
    EXPECT_EQ(r[0].steps[i].duck, r[1].steps[i].duck) << i;
  }
  ASSERT_EQ(r[0].physics.trace.size(), r[1].physics.trace.size());
  EXPECT_EQ(r[0].physics.trace.back().base, r[1].physics.trace.back().base);
  EXPECT_EQ(r[0].goal_rule, "the map's far end");
  EXPECT_EQ(r[1].goal_x_m, r[0].goal_x_m);
}

// No map box: three boards, the last 12.5 m ahead, past the paper's box (its far end 12 m), and a
// wall far behind. The map grows with what the views reach, the robot passes all three, and the
// walk ends past the last (the goal followed the map: 4 m ahead at the start, past each board as
// it came into view).
TEST(GrowingMapTest, NoMapBoxThreeBoardsToPastTwelveMetresAndTheWalkEndsPastTheLast) {
  Scene s;
  const double xs[3] = {4.0, 8.0, 12.5}, ys[3] = {0.3, -0.3, 0.0};
  for (int k = 0; k < 3; ++k) s.gates.push_back(board(xs[k], {Opening{1.0, 1.6, ys[k], 0.0}}));
  s.boxes.push_back(box(21.0, -4.0, 0.0, 21.2, 4.0, 3.0));
  GateSimOptions o;
  o.map_layout = map::MapLayout::kSparse;
  o.map_min.x() = o.map_min.y() = -std::numeric_limits<double>::infinity();
  o.map_max.x() = o.map_max.y() = std::numeric_limits<double>::infinity();
  o.max_time_s = 90;
  GateSimulation sim(s, o);
  const GateSimResult r = sim.run();
  std::printf("  goal %.3f (%s), reached %d, stop '%s', final rear x %.3f, clearance %.3f\n",
              r.goal_x_m, r.goal_rule.c_str(), r.goal_reached, r.stop_reason.c_str(),
              r.final_rear_x_m, r.min_clearance_m);
  expect_passed(r, 3);
  EXPECT_EQ(r.goal_rule, "past the last obstacle seen");
  EXPECT_NEAR(y_at_x(r, 8.0), -0.3, 0.2);  // through the second board's opening
  // The goal: past the last board's far face (12.55 m) by the rear and 0.3 m, and past what
  // the map holds hidden behind it in the corridor (never seen from in front, within the depth
  // band's reach beyond it); the wall at 21 m not yet in view.
  const double rear = -sim.planner().back();
  EXPECT_GT(r.goal_x_m, 12.55 + rear + 0.3 - 0.02);
  EXPECT_LT(r.goal_x_m, 12.55 + o.map.band_far_m + rear + 0.3);
  EXPECT_GT(r.final_rear_x_m, 12.55);
  EXPECT_EQ(sim.map().layout(), map::MapLayout::kSparse);
  EXPECT_GT(sim.map().bounds().max_corner().x(), 14.0);  // beyond the paper's box
}

TEST(SceneRunTest, OpeningsOffThePathEitherSideAndBackToTheGoalLine) {
  for (const double cy : {0.4, -0.5, 0.6, -0.6}) {
    Scene s;
    s.gates.push_back(board(4.0, {Opening{1.0, 1.6, cy, 0.0}}));
    std::printf("opening at y = %.1f:\n", cy);
    const GateSimResult r = run_wide(s, 7.5);
    expect_through(r, 1);
    EXPECT_NEAR(y_at_x(r, 4.05), cy, 0.2) << cy;       // inside the opening's middle part
    EXPECT_LT(std::abs(r.steps.back().y), 0.1) << cy;  // back on the goal's line
  }
}

// Three boards 3.5 m apart, their openings 0.3 m left, right and left of the path: the robot
// turns into each and back (its path into the second needs a sidestep in front of it, the way
// diagonally into it cutting the opening's edge: PlannerTest.SidestepsFirst...).
TEST(SceneRunTest, AZigzagOfThreeBoards) {
  Scene s;
  const double ys[3] = {0.3, -0.3, 0.3};
  for (int k = 0; k < 3; ++k)
    s.gates.push_back(board(4.0 + 3.5 * k, {Opening{1.0, 1.6, ys[k], 0.0}}));
  const GateSimResult r = run_wide(s, 14.0);
  expect_through(r, 3);
  for (int k = 0; k < 3; ++k)  // inside each opening's middle part (0.307, -0.259, 0.204 m)
    EXPECT_NEAR(y_at_x(r, 4.05 + 3.5 * k), ys[k], 0.15) << "board " << k;
  EXPECT_LT(std::abs(r.steps.back().y), 0.1);  // back on the goal's line
}

// Three boards at the paper's spacing, 3 m apart, their openings 0.35 m left, right and left.
// Behind the second board the way back to the left is seen only from before it, through its
// opening, and only where the head looks: looking along the path, the map never shows the
// floor there free (the robot stopped untouched 0.7 m after the second board, "no posture
// passes at x = 8.388 m ... free width 0.62 m"). With the gaze the head turns toward the first
// place not seen free on an optimistic route to the goal, and the robot passes all three.
TEST(SceneRunTest, AZigzagAtThePapersSpacingPassesWithTheGaze) {
  Scene s;
  const double ys[3] = {0.35, -0.35, 0.35};
  for (int k = 0; k < 3; ++k)
    s.gates.push_back(board(4.0 + 3.0 * k, {Opening{1.0, 1.6, ys[k], 0.0}}));
  const GateSimResult r = run_wide(s, 13.0, PoseSource::kEstimated, 0.3);
  expect_through(r, 3);
  EXPECT_GT(r.min_clearance_m, 0.04);
  for (int k = 0; k < 3; ++k)  // inside each opening (its middle 0.5 m)
    EXPECT_NEAR(y_at_x(r, 4.05 + 3.0 * k), ys[k], 0.25) << "board " << k;
  EXPECT_LT(std::abs(r.steps.back().y), 0.1);
  // The head turned right before the first board (the way on to the second opening, right) and
  // left behind the second (the way to the third), by at most 0.3 rad.
  double most_right = 0, most_left = 0;
  for (const StepRecord& st : r.steps) {
    EXPECT_LE(std::abs(st.gaze_rad), 0.3 + 1e-12);
    if (st.x > 3.0 && st.x < 4.0) most_right = std::min(most_right, st.gaze_rad);
    if (st.x > 7.0 && st.x < 9.5) most_left = std::max(most_left, st.gaze_rad);
  }
  EXPECT_LT(most_right, -0.08);
  EXPECT_GT(most_left, 0.08);
}

TEST(SceneRunTest, ALowOpeningOffThePathDucksAndSteers) {
  Scene s;
  s.gates.push_back(board(4.0, {Opening{1.0, 1.3, -0.35, 0.0}}));
  const GateSimResult r = run_wide(s, 7.5);
  expect_through(r, 1);
  EXPECT_LT(y_at_x(r, 4.05), -0.15);
  double lowest = 9;
  for (const StepRecord& st : r.steps)
    if (std::abs(st.x - 4.05) < 0.2) lowest = std::min(lowest, st.robot_height_m);
  EXPECT_LE(lowest, 1.3 - 0.04 + 1e-9);
}

TEST(SceneRunTest, ABoardWithTwoOpeningsTakesThePassableOne) {
  // Straight ahead one too small for any posture; 0.75 m to the left one it passes.
  Scene s;
  s.gates.push_back(board(4.0, {Opening{0.4, 1.0, 0.0, 0.0}, Opening{0.95, 1.6, 0.75, 0.0}}));
  const GateSimResult r = run_wide(s, 7.5);
  expect_through(r, 1);
  EXPECT_GT(y_at_x(r, 4.05), 0.5);
}

TEST(SceneRunTest, ABeamThenACorridor) {
  Scene s;
  s.boxes.push_back(box(3.5, -1.5, 1.22, 3.65, 1.5, 1.6));  // a beam 1.22 m up
  s.boxes.push_back(box(5.5, -1.5, 0.0, 6.3, -0.5, 1.65));  // a corridor 1.0 m wide
  s.boxes.push_back(box(5.5, 0.5, 0.0, 6.3, 1.5, 1.65));
  // On the robot's estimate (0.038 m, the head). It used to stall behind the beam there (x
  // 5.1 m), where the map shows only the beam's shadow (1.16 m) above it for a metre; it still
  // does with a block after the corridor (CreepingInFrontOfABlock... below).
  const GateSimResult r = run_wide(s, 8.5);
  expect_passed(r, 0);
  double lowest_at_beam = 9, widest_in_corridor = 0;
  for (const StepRecord& st : r.steps) {
    if (std::abs(st.x - 3.55) < 0.2) lowest_at_beam = std::min(lowest_at_beam, st.robot_height_m);
    if (st.x > 5.6 && st.x < 6.2)
      widest_in_corridor = std::max(widest_in_corridor, st.robot_width_m);
  }
  EXPECT_LE(lowest_at_beam, 1.22 - 0.04 + 1e-9);
  EXPECT_LE(widest_in_corridor, 1.0 - 2 * 0.09 + 1e-9);  // inside it the whole length
}

// A beam 1.244 m up across a room (seed 505's course_036 of `gridwalk courses --count 100`, its
// textures, image noise and friction 0.69). Ducked, the pattern's waist keeps the standing
// posture's mass offset, so the robot walks up to 0.038 m higher than the silhouette the planner
// fits; the steps ask for z_c less that rise (PostureLevel::walk_height), and the head keeps the
// planner's clearance under the beam (0.052 m; asking for z_c itself, 0.017 m).
TEST(SceneRunTest, AHeadUnderALowBeamKeepsThePlannersClearance) {
  Scene s;
  s.texture_seed = 3672404314u;
  s.boxes.push_back(box(3.75, -1.5, 1.244, 4.04, 1.5, 1.494));  // the beam
  s.boxes.push_back(box(-1.0, 1.5, 0.0, 7.73, 1.6, 2.5));       // the side walls
  s.boxes.push_back(box(-1.0, -1.6, 0.0, 7.73, -1.5, 2.5));
  s.boxes.push_back(box(7.73, -1.6, 0.0, 7.93, 1.6, 3.0));  // the back wall
  GateSimOptions o;
  o.map_min.y() = -1.5;
  o.map_max.y() = 1.5;
  o.map_max.x() = 5.41;
  o.render.noise_seed = 869255;
  o.physics.set_friction(0.69);
  o.max_time_s = 90;
  GateSimulation sim(s, o);
  const GateSimResult r = sim.run();
  std::printf("  stop '%s', contacts %d, clearance %.3f m (%s), final x %.3f\n",
              r.stop_reason.c_str(), r.scene_contacts, r.min_clearance_m,
              r.physics.min_clearance_link.c_str(), r.final_x_m);
  expect_passed(r, 0);
  EXPECT_GT(r.final_rear_x_m, 4.04);
  EXPECT_GT(r.min_clearance_m, 0.035);
}

TEST(SceneRunTest, ABlockWithRoomOnItsLeftIsWalkedAround) {
  Scene s;
  s.boxes.push_back(box(4.0, -0.9, 0.0, 4.3, 0.2, 1.65));  // 1.3 m of room to the map's edge
  const GateSimResult r = run_wide(s, 7.5);
  expect_through(r, 0);
  for (const StepRecord& st : r.steps) {
    if (st.x > 3.8 && st.x < 4.5) {  // beside the block: its left face at 0.2 m, with a margin
      EXPECT_GT(st.y - 0.5 * st.robot_width_m, 0.2 + 0.04) << "x " << st.x;
    }
  }
}

// A beam, a corridor, then a block across the path with room on its left that the map does not
// show (the space beside and behind it is seen only from afar). The robot steps in place, its
// soles creeping a few millimetres a step, and stops untouched when eight plans in a row get no
// 0.03 m further (GateSimOptions::min_progress_m). It did so in front of the block (7.62 m);
// since the lateral path checks the way between its stations it does so behind the beam
// (4.94 m), between the beam's shadow behind it and the corridor's entrance ahead (README: the
// planner's box silhouettes). With the old threshold (1 mm a plan) it crept from 7.63 m to
// 7.77 m over 30 s and touched the block with a shin and the head.
TEST(SceneRunTest, CreepingInFrontOfABlockAfterABeamAndACorridorStopsUntouched) {
  Scene s;
  s.boxes.push_back(box(13.5, -3.0, 0.0, 13.7, 3.0, 3.0));  // the back wall (first: textures
                                                            // follow the boxes' order)
  s.boxes.push_back(box(3.5, -1.5, 1.22, 3.65, 1.5, 1.6));  // a beam 1.22 m up
  s.boxes.push_back(box(5.5, -1.5, 0.0, 6.3, -0.5, 1.65));  // a corridor 1.0 m wide
  s.boxes.push_back(box(5.5, 0.5, 0.0, 6.3, 1.5, 1.65));
  s.boxes.push_back(box(8.0, -0.9, 0.0, 8.3, 0.2, 1.65));  // the block
  GateSimOptions o;
  o.map_min.y() = -1.5;
  o.map_max.y() = 1.5;
  o.map_max.x() = 11.0;
  o.max_time_s = 90;
  GateSimulation sim(s, o);
  const GateSimResult r = sim.run();
  std::printf("  stopped %d '%s', contacts %d, clearance %.3f m (%s), final x %.3f\n", r.stopped,
              r.stop_reason.c_str(), r.scene_contacts, r.min_clearance_m,
              r.physics.min_clearance_link.c_str(), r.final_x_m);
  EXPECT_TRUE(r.stopped);
  EXPECT_FALSE(r.goal_reached);
  EXPECT_FALSE(r.fell) << r.fall_reason;
  EXPECT_EQ(r.scene_contacts, 0);
  EXPECT_GT(r.min_clearance_m, 0.02);  // 0.035 m (the head at the beam)
  EXPECT_LT(r.final_x_m, 7.8);         // 7.62 m
  EXPECT_NE(r.stop_reason.find("no progress for 8 steps (none 0.03 m past x = "), std::string::npos)
      << r.stop_reason;
}

TEST(SceneRunTest, ImpassableVariantsStopUntouchedBeforeTheObstacleSayingWhere) {
  struct Case {
    const char* name;
    Scene scene;
    double x_front;
  };
  std::vector<Case> cases;
  {
    Scene s;  // a beam 0.95 m up: below the lowest posture
    s.boxes.push_back(box(4.0, -1.5, 0.95, 4.15, 1.5, 1.6));
    cases.push_back({"low beam", s, 4.0});
  }
  {
    Scene s;  // a corridor 0.4 m wide
    s.boxes.push_back(box(4.0, -1.5, 0.0, 5.0, -0.2, 1.65));
    s.boxes.push_back(box(4.0, 0.2, 0.0, 5.0, 1.5, 1.65));
    cases.push_back({"narrow corridor", s, 4.0});
  }
  {
    Scene s;  // a board whose only opening (0.6 m off the path) is too small
    s.gates.push_back(board(4.0, {Opening{0.4, 0.9, 0.6, 0.0}}));
    cases.push_back({"small offset opening", s, 4.0});
  }
  {
    Scene s;  // a block with 0.35 m gaps beside it
    s.boxes.push_back(box(4.0, -0.6, 0.0, 4.5, 0.6, 1.65));
    s.boxes.push_back(box(4.0, -1.5, 0.0, 4.5, -0.95, 1.65));
    s.boxes.push_back(box(4.0, 0.95, 0.0, 4.5, 1.5, 1.65));
    cases.push_back({"block without room", s, 4.0});
  }
  {
    Scene s;  // a board whose two openings are each too small (too narrow ahead, too low aside)
    s.gates.push_back(board(4.0, {Opening{0.4, 1.0, 0.0, 0.0}, Opening{0.95, 0.9, 0.75, 0.0}}));
    cases.push_back({"two small openings", s, 4.0});
  }
  {
    Scene s;  // the zigzag of AZigzagOfThreeBoards, its third opening 0.4 m wide
    const double ys[3] = {0.3, -0.3, 0.3};
    for (int k = 0; k < 3; ++k)
      s.gates.push_back(board(4.0 + 3.5 * k, {Opening{k < 2 ? 1.0 : 0.4, 1.6, ys[k], 0.0}}));
    cases.push_back({"zigzag, the third too narrow", s, 11.0});
  }
  for (const Case& c : cases) {
    std::printf("%s:\n", c.name);
    const GateSimResult r = run_wide(c.scene, c.x_front > 6.0 ? 14.0 : 7.0);
    SCOPED_TRACE(c.name);
    expect_stopped_before(r, c.x_front);
  }
}

}  // namespace
}  // namespace gridwalk::sim

namespace gridwalk::sim {
namespace {

// The loop on the robot's own estimate (issue: no ground-truth pose): the map's views at the
// estimated camera pose, the plans from the estimated soles. Scored against the truth the
// physics keeps: the camera's error over the views, the root's at the end, and the legs + IMU
// alone beside it.
void print_estimate(const char* what, const GateSimResult& r) {
  std::printf(
      "%s (%s): gates %d/%d, goal %d, contacts %d, clearance %.3f m (%s), camera RMSE %.4f m, "
      "yaw max %.3f deg, final %.4f m (legs + IMU alone %.4f m), vision %d taken, %d gated, %d "
      "lost\n",
      what, r.pose_source.c_str(), r.gates_passed, r.gates_total, r.goal_reached, r.scene_contacts,
      r.min_clearance_m, r.physics.min_clearance_link.c_str(), r.camera_position_rmse_m,
      r.camera_yaw_error_max_deg, r.final_position_error_m, r.odometry_final_position_error_m,
      r.vision_updates, r.vision_rejected, r.vision_lost);
}

// Camera errors recomputed from the poses the run reports (an independent check of the
// summary's figures).
double camera_rmse(const GateSimResult& r) {
  double sq = 0;
  for (std::size_t k = 0; k < r.cameras.size(); ++k)
    sq +=
        (r.cameras[k].X_WS.translation() - r.camera_estimates[k].X_WS.translation()).squaredNorm();
  return std::sqrt(sq / static_cast<double>(r.cameras.size()));
}

TEST(EstimatedPoseTest, ThePapersGatesOnTheRobotsOwnEstimate) {
  GateSimOptions o;
  o.pose_source = PoseSource::kEstimated;
  GateSimulation sim(paper_gate_room(), o);
  const GateSimResult r = sim.run();
  print_estimate("paper gates", r);
  expect_passed(r, 3);
  ASSERT_EQ(r.cameras.size(), r.camera_estimates.size());
  ASSERT_EQ(static_cast<int>(r.cameras.size()), r.frames);
  EXPECT_NEAR(camera_rmse(r), r.camera_position_rmse_m, 1e-9);
  // The targets: 1 cm and 2 cm. Measured 0.0061 m, 0.34 deg, 0.0074 m; the legs + IMU
  // alone 0.29 m; 192 motions taken, 30 gated, 5 frames lost (close to the boards).
  EXPECT_LT(r.camera_position_rmse_m, 0.01);
  // 0.34 deg with the head's nod (0.12 rad every 1.6 s), 0.09 deg without.
  EXPECT_LT(r.camera_yaw_error_max_deg, 0.4);
  EXPECT_LT(r.final_position_error_m, 0.02);
  EXPECT_GT(r.odometry_final_position_error_m, 10 * r.final_position_error_m);
  EXPECT_GT(r.vision_updates, 150);
  EXPECT_LT(r.vision_rejected + r.vision_lost, r.vision_updates / 5);
}

// A held-out scene on the estimate: an opening 0.4 m off the path (steering into it and back),
// and on the legs + IMU alone, whose heading drifts.
TEST(EstimatedPoseTest, AnOffsetOpeningOnTheEstimateAndOnTheLegsAndImuAlone) {
  double estimated_rmse = 0;
  for (const PoseSource source : {PoseSource::kEstimated, PoseSource::kOdometry}) {
    Scene s;
    s.gates.push_back(board(4.0, {Opening{1.0, 1.6, 0.4, 0.0}}));
    s.boxes.push_back(box(10.0, -3.0, 0.0, 10.2, 3.0, 3.0));
    GateSimOptions o;
    o.map_min.y() = -1.5;
    o.map_max.y() = 1.5;
    o.map_max.x() = 7.5;
    o.max_time_s = 90;
    o.pose_source = source;
    GateSimulation sim(s, o);
    const GateSimResult r = sim.run();
    print_estimate("opening 0.4 m left", r);
    expect_passed(r, 1);
    EXPECT_EQ(r.pose_source, pose_source_name(source));
    if (source == PoseSource::kEstimated) {
      EXPECT_LT(r.camera_position_rmse_m, 0.01);   // 0.0027 m
      EXPECT_LT(r.final_position_error_m, 0.015);  // 0.0070 m
      EXPECT_EQ(r.vision_lost, 0);
      estimated_rmse = r.camera_position_rmse_m;
    } else {  // the heading drifts without vision: 0.051 m against 0.0027 m
      EXPECT_EQ(r.vision_updates, 0);
      EXPECT_GT(r.camera_position_rmse_m, 5 * estimated_rmse);
    }
  }
}

// The slippery floor (friction 0.4; 3.6 mm of slip a step): the paper's gates untouched
// on the estimate, within 2 cm at the end (the issue asks 5 cm), while the legs + IMU alone
// drift further. Seed 1, the issue's: its soles land millimetres off the plan in the first
// opening, nearer its edge than the clearance; the planner keeps the clearance it has there
// (PlannerOptions::recovery_clearance_m), and the robot walks on (seeds 1 - 5 pass, README).
TEST(EstimatedPoseTest, ThePapersGatesOnASlipperyFloor) {
  GateSimOptions o;
  o.pose_source = PoseSource::kEstimated;
  o.physics.set_friction(0.4);
  o.render.noise_seed = 1;
  GateSimulation sim(paper_gate_room(), o);
  const GateSimResult r = sim.run();
  print_estimate("paper gates, friction 0.4", r);
  expect_passed(r, 3, 0.025);                                                   // 0.031 m
  EXPECT_LT(r.final_position_error_m, 0.02);                                    // 0.0029 m
  EXPECT_LT(r.camera_position_rmse_m, 0.01);
  EXPECT_GT(r.odometry_final_position_error_m, 10 * r.final_position_error_m);  // 0.34 m
  EXPECT_GT(r.physics.max_slip_m, 0.002);
}

TEST(EstimatedPoseTest, PoseSourcesAreNamed) {
  EXPECT_EQ(parse_pose_source("odometry"), PoseSource::kOdometry);
  EXPECT_STREQ(pose_source_name(PoseSource::kTruth), "truth");
  try {
    parse_pose_source("gps");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pose source = gps"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gridwalk::sim

namespace gridwalk::sim {
namespace {

const std::string kJvrcUrdf = std::string(GRIDWALK_SHARED_DIR) + "/datasets/jvrc1/urdf/jvrc1.urdf";
const std::string kJvrcConfig = std::string(GRIDWALK_SOURCE_DIR) + "/datasets/robots/jvrc1.yaml";

// JVRC-1's configuration into the gate simulation: its cameras from the URDF (lcamera and
// rcamera, 0.03 m either side in NECK_P_S, rpy -2.0944 about x: looking 30 deg down), the images
// and the field of view from the file (640 x 480 px, 1.0 rad across, the URDF's sensors), and
// view control aiming the mounted camera as eq. 10 says (checked against the kinematics).
TEST(OtherRobotTest, Jvrc1sConfigurationGivesItsCamerasAndViewControl) {
  if (!std::filesystem::exists(kJvrcUrdf))
    GTEST_SKIP() << kJvrcUrdf << " not found (../shared is absent)";
  loco::RobotModel model = loco::RobotModel::load(kJvrcUrdf);
  const loco::RobotConfig c = loco::RobotConfig::load(kJvrcConfig);
  GateSimOptions o;
  apply_robot_config(c, model, &o);
  EXPECT_EQ(o.camera_link, "lcamera");
  EXPECT_EQ(o.pattern.camera_link, "lcamera");
  EXPECT_NEAR(o.camera.baseline_m, 0.06, 1e-6);
  EXPECT_EQ(o.camera.width_px, 640);
  EXPECT_EQ(o.camera.height_px, 480);
  const double f = 320 / std::tan(0.5);  // 1.0 rad across 640 px
  EXPECT_NEAR(o.camera.pinhole().fx_px, f, 1e-3);
  EXPECT_NEAR(o.pattern.camera_vfov_rad, 2 * std::atan(240 / f), 1e-6);
  EXPECT_GE(o.map_max.z(), o.pattern.standard_height_m);
  EXPECT_NO_THROW(o.validate());
  loco::PatternGenerator g(model, o.pattern);
  EXPECT_NEAR(g.camera_mount_pitch(), M_PI / 6, 1e-4);
  // H: the standard posture's top, 0.15 m over.
  const loco::Silhouette sil = loco::silhouette(model, g.standard_posture(), 0.0);
  EXPECT_NEAR(o.pattern.standard_height_m, sil.height + 0.15, 0.005 + 1e-9);
  loco::Posture p = g.standard_posture();
  loco::RobotState at(model, p);
  const int camera = model.require_link("lcamera");
  const double Hc = at.link_pose(camera).translation().z();
  g.apply_view_control(&p, 0.0);
  at.set_posture(p);
  const Eigen::Vector3d axis = at.link_pose(camera).linear().col(2);
  const double pitch = std::atan2(-axis.z(), std::hypot(axis.x(), axis.y()));
  const loco::ViewDirection v =
      loco::view_direction(o.pattern.standard_height_m, Hc, o.pattern.camera_vfov_rad);
  std::printf(
      "  jvrc1: cameras %.3f m apart, %.1f deg high, H %.2f m, camera at %.3f m looks "
      "%.4f rad down (eq. 10: %.4f), neck %.4f rad\n",
      o.camera.baseline_m, o.camera.vfov_deg, o.pattern.standard_height_m, Hc, pitch, v.neck_pitch,
      p.q[model.require_joint("NECK_P")]);
  EXPECT_NEAR(pitch, v.neck_pitch, 1e-6);
  // A pair that is not rectified is named.
  loco::RobotConfig bad = c;
  bad.camera_right_link = "NECK_P_S";
  GateSimOptions ob;
  try {
    apply_robot_config(bad, model, &ob);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("cameras.right = NECK_P_S"), std::string::npos) << w;
    EXPECT_NE(w.find("beside lcamera along its x axis"), std::string::npos) << w;
  }
}

// JVRC-1 in the closed loop on the paper's gates: its own cameras, map, plans and estimate. Its
// lowest posture (1.63 m high: the knees' 100 N m keep the mass point at 0.807 m or higher, the
// trunk bends 0.2 rad) does not pass the first board's 1.2 m opening: it stops before it,
// untouched, and says which limit.
TEST(OtherRobotTest, Jvrc1StopsUntouchedBeforeTheFirstBoardNamingItsKneesLimit) {
  if (!std::filesystem::exists(kJvrcUrdf))
    GTEST_SKIP() << kJvrcUrdf << " not found (../shared is absent)";
  loco::RobotModel model = loco::RobotModel::load(kJvrcUrdf);
  GateSimOptions o;
  o.robot_urdf = kJvrcUrdf;
  apply_robot_config(loco::RobotConfig::load(kJvrcConfig), model, &o);
  o.max_time_s = 40;
  GateSimulation sim(paper_gate_room(), o);
  const GateSimResult r = sim.run();
  std::printf(
      "  jvrc1: stopped %d at x %.3f m, clearance %.3f m, %d frames, camera rmse %.4f m, "
      "%.1f s simulated in %.1f s: %s\n",
      r.stopped, r.final_x_m, r.min_clearance_m, r.frames, r.camera_position_rmse_m, r.sim_time_s,
      r.wall_time_s, r.stop_reason.c_str());
  EXPECT_TRUE(r.stopped);
  EXPECT_NE(r.stop_reason.find("no posture passes at x = 3.9"), std::string::npos) << r.stop_reason;
  EXPECT_NE(r.stop_reason.find("L_KNEE 100 N m"), std::string::npos) << r.stop_reason;
  EXPECT_FALSE(r.fell) << r.fall_reason;
  EXPECT_EQ(r.scene_contacts, 0);
  EXPECT_EQ(r.gates_passed, 0);
  EXPECT_GT(r.final_x_m, 3.0);
  EXPECT_LT(r.final_x_m, 4.0);
  EXPECT_GT(r.min_clearance_m, 0.1);
  EXPECT_LT(r.camera_position_rmse_m, 0.05);
}

}  // namespace
}  // namespace gridwalk::sim
