#include "gridwalk/sim/loop_stages.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace gridwalk::sim {
namespace {

// A planar motion and its inverse compose to none; the soles' motion takes one pair's mid point
// and heading onto the other's (two ways: the motion applied, and the pairs' own geometry).
TEST(LoopStagesTest, PlanarMotionsInvertAndTakeOnePairOfSolesOntoAnother) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d D(u(rng), u(rng), u(rng)), p(u(rng), u(rng), u(rng));
    const Eigen::Vector3d back = apply_planar(invert_planar(D), apply_planar(D, p));
    EXPECT_NEAR((back - p).norm(), 0.0, 1e-12);
    // Soles 0.19 m apart, turned by yaw a; the same pair moved by D.
    const double yaw = u(rng);
    const Eigen::Vector3d mid(u(rng), u(rng), yaw);
    const Eigen::Vector3d left = apply_planar(mid, Eigen::Vector3d(0, 0.095, 0));
    const Eigen::Vector3d right = apply_planar(mid, Eigen::Vector3d(0, -0.095, 0));
    const Eigen::Vector3d a[2] = {left, right};
    const Eigen::Vector3d b[2] = {apply_planar(D, left), apply_planar(D, right)};
    const Eigen::Vector3d M = soles_motion(a, b);
    EXPECT_NEAR(std::remainder(M.z() - D.z(), 2 * M_PI), 0.0, 1e-12);
    EXPECT_NEAR((apply_planar(M, mid).head<2>() - apply_planar(D, mid).head<2>()).norm(), 0.0,
                1e-12);
  }
}

// The goal past the last obstacle: the furthest cell held occupied or hidden within the corridor
// across the goal's line and the heights, its far face, plus the robot's rear and the margin;
// cells beside the corridor, under the floor's clearance, above the robot, never seen or free do
// not count; never nearer than min_x_m.
TEST(LoopStagesTest, TheGoalIsPastTheLastObstacleWithinTheCorridor) {
  loco::FreeSpaceGrid g;
  g.resolution = 0.05;
  g.origin = Eigen::Vector3d(1.0, -2.0, 0.025);
  g.size = Eigen::Vector3i(200, 80, 40);  // x 0.975 to 10.975, y -2.025 to 1.975, z 0 to 2
  const std::size_t n = static_cast<std::size_t>(g.size.prod());
  g.free.assign(n, 1);
  g.evidence.assign(n, static_cast<std::uint8_t>(loco::CellEvidence::kFree));
  auto put = [&](double x, double y, double z, loco::CellEvidence e) {
    const int i = static_cast<int>(std::lround((x - g.origin.x()) / g.resolution));
    const int j = static_cast<int>(std::lround((y - g.origin.y()) / g.resolution));
    const int k = static_cast<int>(std::lround((z - g.origin.z()) / g.resolution));
    const std::size_t c = static_cast<std::size_t>(i + g.size.x() * (j + g.size.y() * k));
    g.free[c] = 0;
    g.evidence[c] = static_cast<std::uint8_t>(e);
  };
  using E = loco::CellEvidence;
  put(5.0, 0.3, 1.0, E::kOccupied);    // in the corridor: the last obstacle
  put(4.0, -0.5, 0.5, E::kOccupied);   // nearer
  put(8.0, 1.5, 1.0, E::kOccupied);    // beside the corridor (a side wall)
  put(9.0, 0.0, 0.025, E::kOccupied);  // under the floor's clearance
  put(9.5, 0.0, 1.975, E::kOccupied);  // above the robot
  put(10.0, 0.0, 1.0, E::kUnseen);     // never seen
  GoalRule rule;
  rule.half_width_m = 0.8;
  rule.z_low_m = 0.1;
  rule.z_high_m = 1.8;
  rule.rear_m = 0.2;
  rule.past_m = 0.3;
  rule.min_x_m = 4.0;
  double last = 0;
  EXPECT_NEAR(goal_past_obstacles(g, 0.0, rule, &last), 5.025 + 0.2 + 0.3, 1e-9);
  EXPECT_NEAR(last, 5.025, 1e-9);
  // The corridor moved with the goal's line onto the side wall: it is the last one then.
  EXPECT_NEAR(goal_past_obstacles(g, 1.2, rule, &last), 8.025 + 0.5, 1e-9);
  // Hidden behind a surface counts: how deep it goes is not seen.
  put(6.0, -0.7, 0.5, E::kHidden);
  EXPECT_NEAR(goal_past_obstacles(g, 0.0, rule, &last), 6.025 + 0.5, 1e-9);
  // Nothing occupied: no nearer than min_x_m.
  std::fill(g.evidence.begin(), g.evidence.end(), static_cast<std::uint8_t>(E::kFree));
  EXPECT_DOUBLE_EQ(goal_past_obstacles(g, 0.0, rule, &last), 4.0);
  EXPECT_TRUE(std::isinf(last) && last < 0);
  // A grid without evidence: nothing is known occupied.
  g.evidence.clear();
  EXPECT_DOUBLE_EQ(goal_past_obstacles(g, 0.0, rule), 4.0);
}

TEST(LoopStagesTest, ProgressCountsStepsThatGetNoFurther) {
  ProgressMonitor p(0.03, 10.0, 0.0, 0.02, 0.0);
  EXPECT_EQ(p.update(0.25, 0.0), 0);  // further along
  EXPECT_EQ(p.update(0.27, 0.0), 1);  // 0.02 m: not enough
  EXPECT_EQ(p.update(0.29, 0.0), 0);  // 0.04 m past the furthest (0.25)
  EXPECT_DOUBLE_EQ(p.furthest_x(), 0.29);
  // Sidestepping in place: further across than ever since counts, back and forth does not.
  EXPECT_EQ(p.update(0.29, 0.05), 0);
  EXPECT_EQ(p.update(0.29, 0.10), 0);
  EXPECT_EQ(p.update(0.29, 0.05), 1);
  EXPECT_EQ(p.update(0.29, 0.11), 2);  // 0.01 m wider than the widest: not enough
  EXPECT_EQ(p.update(0.29, 0.14), 0);
  // At the goal's x, closer across to its line counts.
  ProgressMonitor g(0.03, 5.0, 0.0, 0.02, 0.3);
  EXPECT_EQ(g.update(4.99, 0.3), 0);
  EXPECT_EQ(g.update(4.99, 0.3), 1);
  EXPECT_EQ(g.update(4.99, 0.25), 0);  // 0.05 m closer to y = 0
  EXPECT_EQ(g.update(4.99, 0.30), 1);  // back where it last got further
}

TEST(LoopStagesTest, HoldsEndAfterTheirCountAtOnePlaceAndComeBackWhereItMoves) {
  HoldTracker h(3);
  EXPECT_TRUE(h.observe());
  h.update(true, true, 8.0);
  h.update(true, true, 8.05);  // within 0.1 m: the same place
  EXPECT_TRUE(h.observe());
  h.update(true, true, 7.98);
  EXPECT_EQ(h.held(), 3);
  EXPECT_FALSE(h.observe());
  h.update(false, true, 8.02);  // walking up to it: still released
  EXPECT_FALSE(h.observe());
  h.update(false, true, 8.5);  // the way opened up to a new place: hold there again
  EXPECT_TRUE(h.observe());
  h.update(true, true, 8.5);
  EXPECT_EQ(h.held(), 1);
  h.update(false, false, 0.0);  // not blocked
  EXPECT_EQ(h.held(), 0);
  EXPECT_TRUE(h.observe());
  // The blocked place moving back and forth between two slices 0.22 m apart as the views come
  // in (seed 505's course_079 with true depths: 8.046 m where some posture stands across, 8.262
  // m where none does) is one place: the hold ends after three plans all the same.
  HoldTracker k(3);
  k.update(true, true, 8.046);
  k.update(true, true, 8.262);
  k.update(true, true, 8.042);
  EXPECT_EQ(k.held(), 3);
  EXPECT_FALSE(k.observe());
  k.update(true, true, 8.042 + kHoldPlaceTolerance + 0.01);  // further than that: a new place
  EXPECT_EQ(k.held(), 1);
}

TEST(LoopStagesTest, TheHoldIsWhereTheViewCoversTheBlockedPlaceWithinTheDepthBand) {
  // Band 1.7 to 4 m, margin 0.25 m: a view covering from 2.6 m holds 2.85 m short.
  EXPECT_DOUBLE_EQ(observe_distance(1.7, 4.0, 2.6, 0.25), 2.85);
  // One covering nearer than the band's near end: no nearer than that (the cameras map nothing
  // nearer).
  EXPECT_DOUBLE_EQ(observe_distance(1.7, 4.0, 1.2, 0.25), 1.95);
  EXPECT_DOUBLE_EQ(observe_distance(1.7, 4.0, 0.0, 0.25), 1.95);
  // One covering only beyond the band, or never: as far back as the band lets it see the place.
  EXPECT_DOUBLE_EQ(observe_distance(1.7, 4.0, 5.0, 0.25), 4.0);
  EXPECT_DOUBLE_EQ(observe_distance(1.7, 4.0, std::numeric_limits<double>::infinity(), 0.25), 4.0);
  EXPECT_DOUBLE_EQ(observe_distance(1.7, 4.0, std::nan(""), 0.25), 1.95);
}

TEST(LoopStagesTest, TheGazeTurnsAtMostItsStepFromWhereTheLastStepsLeftIt) {
  EXPECT_DOUBLE_EQ(limit_gaze(0.3, 0.0, 0.15), 0.15);
  EXPECT_DOUBLE_EQ(limit_gaze(-0.3, 0.15, 0.15), 0.0);
  EXPECT_DOUBLE_EQ(limit_gaze(-0.3, 0.0, 0.15), -0.15);
  EXPECT_DOUBLE_EQ(limit_gaze(0.1, 0.05, 0.15), 0.1);
  EXPECT_EQ(limit_gaze(1e-12, 0.0, 0.15), 0.0);
}

}  // namespace
}  // namespace gridwalk::sim
