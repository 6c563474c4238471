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
