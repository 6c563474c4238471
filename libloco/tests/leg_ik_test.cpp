#include "gridwalk/loco/leg_ik.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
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
  RobotState fk(r), work(r);  // forward kinematics, and the numerical IK's own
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
      fk.set_posture(p);
      const Eigen::Isometry3d target = fk.link_pose(leg.sole_link);
      std::array<double, 6> q;
      std::string why;
      ASSERT_TRUE(solve_leg(leg, work, p.X_WB, target, &q, &why)) << why;
      Posture s = p;
      for (int i = 0; i < 6; ++i) s.q[leg.joints[i]] = q[i];
      fk.set_posture(s);
      const Eigen::Isometry3d got = fk.link_pose(leg.sole_link);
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
  RobotState work(r);  // the numerical IK's kinematics
  const LegGeometry leg = read_leg(r, "LLEG_");
  const Eigen::Isometry3d waist(Eigen::Translation3d(0, 0, 0.8));
  std::array<double, 6> q;
  std::string why;
  // The hip is 0.72 m above the floor; a sole 0.05 m below the floor is out of reach.
  EXPECT_FALSE(solve_leg(leg, work, waist, Eigen::Isometry3d(Eigen::Translation3d(0, 0.095, -0.05)),
                         &q, &why));
  EXPECT_NE(why.find("out of reach by"), std::string::npos) << why;
  // A sole far to the side needs more hip roll than the joint allows.
  EXPECT_FALSE(
      solve_leg(leg, work, waist, Eigen::Isometry3d(Eigen::Translation3d(0, 0.45, 0.3)), &q, &why));
  EXPECT_NE(why.find("LLEG_"), std::string::npos) << why;
  EXPECT_NE(why.find("limit"), std::string::npos) << why;
  // A squat with the waist 0.35 m lower is within the limits (the robot must duck).
  EXPECT_TRUE(solve_leg(leg, work, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.43)),
                        Eigen::Isometry3d(Eigen::Translation3d(0, 0.095, 0)), &q, &why))
      << why;
}

// The numerical solution against the closed form on the project's robot (whose legs have both):
// the same joint angles for the same 300 random sole poses as above (the numerical solution
// stops within 1e-6 m and 1e-6 rad of the pose: the median difference is below 1e-6 rad, the
// largest below 1e-3 rad where the knee is nearly straight and the joints ill-conditioned).
TEST(LegIkTest, NumericalAgreesWithTheClosedForm) {
  RobotModel r = RobotModel::load(GRIDWALK_ROBOT_URDF);
  RobotState fk(r), work(r);  // forward kinematics, and the numerical IK's own
  std::mt19937 rng(7);
  for (const char* prefix : {"LLEG_", "RLEG_"}) {
    const LegGeometry leg = read_leg(r, prefix);
    ASSERT_TRUE(leg.analytic);
    int compared = 0;
    double worst = 0, ms_analytic = 0, ms_numerical = 0;
    std::vector<double> diffs;
    for (int trial = 0; trial < 300; ++trial) {
      Posture p = r.zero_posture();
      for (int i = 0; i < 6; ++i) {
        const JointInfo& j = r.joints()[leg.joints[static_cast<std::size_t>(i)]];
        std::uniform_real_distribution<double> u(j.lower + 0.02, j.upper - 0.02);
        p.q[leg.joints[static_cast<std::size_t>(i)]] = u(rng);
      }
      if (p.q[leg.joints[3]] < 0.05) continue;
      fk.set_posture(p);
      const Eigen::Isometry3d target = fk.link_pose(leg.sole_link);
      std::array<double, 6> qa, qn;
      std::string why_a, why_n;
      const auto t0 = std::chrono::steady_clock::now();
      const bool a = solve_leg_analytic(leg, r, p.X_WB, target, &qa, &why_a);
      const auto t1 = std::chrono::steady_clock::now();
      const bool n = solve_leg_numerical(leg, work, p.X_WB, target, &qn, &why_n);
      const auto t2 = std::chrono::steady_clock::now();
      ms_analytic += std::chrono::duration<double, std::milli>(t1 - t0).count();
      ms_numerical += std::chrono::duration<double, std::milli>(t2 - t1).count();
      ASSERT_TRUE(a) << why_a;
      // The numerical solution starts from the knee bent 0.3 rad: far targets may end on the
      // other branch of the hip (the same sole pose); it must reach the pose in any case.
      ASSERT_TRUE(n) << why_n;
      double d = 0;
      for (int i = 0; i < 6; ++i)
        d = std::max(d,
                     std::abs(qa[static_cast<std::size_t>(i)] - qn[static_cast<std::size_t>(i)]));
      if (d < 1e-3) {
        worst = std::max(worst, d);
        diffs.push_back(d);
        ++compared;
      }
    }
    std::sort(diffs.begin(), diffs.end());
    const double median = diffs.empty() ? 1.0 : diffs[diffs.size() / 2];
    std::printf(
        "  %s: %d of the solutions the same, %.2e rad apart at the median, %.2e at most; "
        "%.4f ms analytic, %.3f ms numerical a solution\n",
        prefix, compared, median, worst, ms_analytic / 300, ms_numerical / 300);
    EXPECT_GT(compared, 280);
    EXPECT_LT(median, 1e-6);
    EXPECT_LT(worst, 1e-3);
  }
}

// JVRC-1's legs (hips pitch-roll-yaw, ankles roll-pitch) are not HRP-2's: read as numerical, and
// the solution reproduces random reachable sole poses (forward kinematics of random angles within
// the limits) to 1e-6 m and 1e-6 rad.
TEST(LegIkTest, NumericalRoundTripsOnJvrc1) {
  const std::string path = std::string(GRIDWALK_SHARED_DIR) + "/datasets/jvrc1/urdf/jvrc1.urdf";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not found (../shared is absent)";
  RobotModel r = RobotModel::load(path);
  RobotState fk(r), work(r);  // forward kinematics, and the numerical IK's own
  std::mt19937 rng(11);
  const Eigen::Isometry3d X_LinkSole(Eigen::Translation3d(0.03, 0.0, -0.1));
  for (const std::string side : {"L_", "R_"}) {
    const std::array<std::string, 6> names = {side + "HIP_P", side + "HIP_R",   side + "HIP_Y",
                                              side + "KNEE",  side + "ANKLE_R", side + "ANKLE_P"};
    const LegGeometry leg = read_leg(r, names, side + "ANKLE_P_S", X_LinkSole, "jvrc1 leg");
    EXPECT_FALSE(leg.analytic);
    EXPECT_NE(leg.not_analytic.find(side + "HIP_P turns about"), std::string::npos)
        << leg.not_analytic;
    int solved = 0, tried = 0;
    double worst_m = 0, worst_rad = 0;
    for (int trial = 0; trial < 200; ++trial) {
      Posture p = r.zero_posture();
      for (int i = 0; i < 6; ++i) {
        const JointInfo& j = r.joints()[leg.joints[static_cast<std::size_t>(i)]];
        // Walking's range: within a radian of zero and the limits, the knee bent.
        const double lo = std::max(j.lower + 0.02, -1.0), hi = std::min(j.upper - 0.02, 1.0);
        std::uniform_real_distribution<double> u(lo, hi);
        p.q[leg.joints[static_cast<std::size_t>(i)]] = u(rng);
      }
      std::uniform_real_distribution<double> knee(0.2, 1.8);
      p.q[leg.joints[3]] = knee(rng);
      fk.set_posture(p);
      const Eigen::Isometry3d target = fk.link_pose(leg.sole_link) * X_LinkSole;
      std::array<double, 6> q;
      std::string why;
      ++tried;
      if (!solve_leg(leg, work, p.X_WB, target, &q, &why)) {
        std::printf("  %s trial %d: %s\n", side.c_str(), trial, why.c_str());
        continue;
      }
      Posture s = p;
      for (int i = 0; i < 6; ++i)
        s.q[leg.joints[static_cast<std::size_t>(i)]] = q[static_cast<std::size_t>(i)];
      fk.set_posture(s);
      const Eigen::Isometry3d got = fk.link_pose(leg.sole_link) * X_LinkSole;
      worst_m = std::max(worst_m, (got.translation() - target.translation()).norm());
      worst_rad = std::max(worst_rad,
                           Eigen::AngleAxisd(got.linear().transpose() * target.linear()).angle());
      ++solved;
    }
    std::printf("  jvrc1 %sleg: %d of %d solved, worst %.2e m, %.2e rad\n", side.c_str(), solved,
                tried, worst_m, worst_rad);
    EXPECT_GE(solved, tried * 95 / 100);
    EXPECT_LT(worst_m, 1e-6);
    EXPECT_LT(worst_rad, 1e-6);
  }
}

TEST(LegIkTest, LegsThatAreNotOneChainAreNamed) {
  RobotModel r = RobotModel::load(GRIDWALK_ROBOT_URDF);
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  auto error_of = [&](const std::array<std::string, 6>& names, const std::string& sole) {
    try {
      read_leg(r, names, sole, I, "left leg");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::array<std::string, 6> good = {"LLEG_HIP_Y", "LLEG_HIP_R",   "LLEG_HIP_P",
                                           "LLEG_KNEE",  "LLEG_ANKLE_P", "LLEG_ANKLE_R"};
  EXPECT_EQ(error_of(good, "LLEG_SOLE"), "accepted");
  std::array<std::string, 6> missing = good;
  missing[3] = "LLEG_KNEE_X";
  EXPECT_NE(error_of(missing, "LLEG_SOLE").find("left leg: no joint LLEG_KNEE_X"),
            std::string::npos);
  std::array<std::string, 6> twice = good;
  twice[4] = "LLEG_KNEE";
  EXPECT_NE(error_of(twice, "LLEG_SOLE").find("LLEG_KNEE is named twice"), std::string::npos);
  std::array<std::string, 6> swapped = good;
  std::swap(swapped[1], swapped[2]);
  EXPECT_NE(error_of(swapped, "LLEG_SOLE").find("LLEG_HIP_P does not come before LLEG_HIP_R"),
            std::string::npos)
      << error_of(swapped, "LLEG_SOLE");
  EXPECT_NE(error_of(good, "LLEG_HEEL").find("no link LLEG_HEEL"), std::string::npos);
  EXPECT_NE(error_of(good, "RLEG_SOLE").find("does not move the sole link RLEG_SOLE"),
            std::string::npos);
}

}  // namespace
}  // namespace gridwalk::loco
