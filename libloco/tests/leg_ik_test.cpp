#include "gridwalk/loco/leg_ik.hpp"

#include <gtest/gtest.h>

#include <random>

#include "gridwalk/core/error.hpp"

namespace gridwalk::loco {
namespace {

TEST(LegIkTest, ReadsTheLegFromTheModel) {
  RobotModel r = RobotModel::load(GRIDWALK_ROBOT_URDF);
  const LegGeometry l = read_leg(r, "LLEG_");
  EXPECT_NEAR(l.thigh, 0.32, 1e-12);
  EXPECT_NEAR(l.shank, 0.32, 1e-12);
  EXPECT_NEAR(l.hip_in_root.y(), 0.095, 1e-12);
  EXPECT_NEAR(l.hip_in_root.z(), -0.08, 1e-12);
  EXPECT_NEAR(l.sole_in_ankle.z(), -0.10, 1e-12);
  EXPECT_THROW(read_leg(r, "XLEG_"), InputError);
}

// Forward kinematics of random joint angles within the limits gives a reachable sole pose; the IK
// of that pose must reproduce it (through Simbody's forward kinematics) to 0.1 mm and 0.01 deg.
TEST(LegIkTest, SolutionsReproduceTheTargetAcrossTheWorkspace) {
  RobotModel r = RobotModel::load(GRIDWALK_ROBOT_URDF);
  std::mt19937 rng(42);
  for (const char* prefix : {"LLEG_", "RLEG_"}) {
    const LegGeometry leg = read_leg(r, prefix);
    int solved = 0;
    for (int trial = 0; trial < 300; ++trial) {
      Posture p = r.zero_posture();
      for (int i = 0; i < 6; ++i) {
        const JointInfo& j = r.joints()[leg.joints[i]];
        // Keep a little inside the limits, and the knee bent (the IK's branch).
        std::uniform_real_distribution<double> u(j.lower + 0.02, j.upper - 0.02);
        p.q[leg.joints[i]] = u(rng);
      }
      if (p.q[leg.joints[3]] < 0.05) continue;
      std::uniform_real_distribution<double> b(-1, 1);
      p.X_WB = Eigen::Translation3d(b(rng), b(rng), 0.8 + 0.1 * b(rng)) *
               Eigen::AngleAxisd(b(rng), Eigen::Vector3d(b(rng), b(rng), 1).normalized());
      r.set_posture(p);
      const Eigen::Isometry3d target = r.link_pose(leg.sole_link);
      std::array<double, 6> q;
      std::string why;
      ASSERT_TRUE(solve_leg(leg, r, p.X_WB, target, &q, &why)) << why;
      Posture s = p;
      for (int i = 0; i < 6; ++i) s.q[leg.joints[i]] = q[i];
      r.set_posture(s);
      const Eigen::Isometry3d got = r.link_pose(leg.sole_link);
      EXPECT_LT((got.translation() - target.translation()).norm(), 1e-4);
      const double angle = Eigen::AngleAxisd(got.linear().transpose() * target.linear()).angle();
      EXPECT_LT(angle * 180 / M_PI, 0.01);
      ++solved;
    }
    EXPECT_GT(solved, 200);
  }
}

TEST(LegIkTest, UnreachableTargetsAndLimitsAreNamed) {
  RobotModel r = RobotModel::load(GRIDWALK_ROBOT_URDF);
  const LegGeometry leg = read_leg(r, "LLEG_");
  const Eigen::Isometry3d waist(Eigen::Translation3d(0, 0, 0.8));
  std::array<double, 6> q;
  std::string why;
  // The hip is 0.72 m above the floor; a sole 0.05 m below the floor is out of reach.
  EXPECT_FALSE(
      solve_leg(leg, r, waist, Eigen::Isometry3d(Eigen::Translation3d(0, 0.095, -0.05)), &q, &why));
  EXPECT_NE(why.find("out of reach by"), std::string::npos) << why;
  // A sole far to the side needs more hip roll than the joint allows.
  EXPECT_FALSE(
      solve_leg(leg, r, waist, Eigen::Isometry3d(Eigen::Translation3d(0, 0.45, 0.3)), &q, &why));
  EXPECT_NE(why.find("LLEG_"), std::string::npos) << why;
  EXPECT_NE(why.find("limit"), std::string::npos) << why;
  // A squat with the waist 0.35 m lower is within the limits (the robot must duck).
  EXPECT_TRUE(solve_leg(leg, r, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.43)),
                        Eigen::Isometry3d(Eigen::Translation3d(0, 0.095, 0)), &q, &why))
      << why;
}

}  // namespace
}  // namespace gridwalk::loco
