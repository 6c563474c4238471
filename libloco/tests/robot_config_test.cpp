// Robot configurations (issue: any humanoid): the project's file is today's defaults, JVRC-1's
// fits its URDF and drives the generator's numerical legs, bad files are named.
#include "gridwalk/loco/robot_config.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "gridwalk/core/error.hpp"

namespace gridwalk::loco {
namespace {

std::string robots(const std::string& name) {
  return std::string(GRIDWALK_SOURCE_DIR) + "/datasets/robots/" + name;
}
const std::string kJvrc = std::string(GRIDWALK_SHARED_DIR) + "/datasets/jvrc1/urdf/jvrc1.urdf";

TEST(RobotConfigTest, TheProjectsFileIsTheDefaults) {
  const RobotConfig f = RobotConfig::load(robots("gridwalker.yaml"));
  const RobotConfig d = RobotConfig::defaults();
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(f.left_leg.joints[i], d.left_leg.joints[i]);
    EXPECT_EQ(f.right_leg.joints[i], d.right_leg.joints[i]);
  }
  EXPECT_EQ(f.left_leg.sole_link, d.left_leg.sole_link);
  EXPECT_EQ(f.camera_left_link, d.camera_left_link);
  EXPECT_EQ(f.chest_pitch_joint, d.chest_pitch_joint);
  EXPECT_EQ(f.neck_yaw_joint, d.neck_yaw_joint);
  EXPECT_EQ(f.standard_upper, d.standard_upper);
  EXPECT_EQ(f.folded_arms, d.folded_arms);
  EXPECT_EQ(f.lowest_waist_drop_m, d.lowest_waist_drop_m);
  EXPECT_EQ(f.max_step_out_m, d.max_step_out_m);
  EXPECT_EQ(f.kp_leg, d.kp_leg);
  EXPECT_EQ(f.stabilizer_gain, d.stabilizer_gain);
  EXPECT_EQ(f.stabilizer_damping, d.stabilizer_damping);
  RobotModel model = RobotModel::load(default_robot_path());
  EXPECT_NO_THROW(f.check(model));
  PatternOptions with_height;
  f.apply(&with_height, model);  // the robot's height is the paper's H
  EXPECT_EQ(with_height.standard_height_m, PatternOptions().standard_height_m);
  // The same pattern from the file's options as from the defaults, sample for sample.
  PatternOptions from_file;
  f.apply(&from_file);
  const WalkPlan plan =
      load_walk_plan(std::string(GRIDWALK_SOURCE_DIR) + "/datasets/walks/flat_walk.yaml");
  PatternGenerator a(model, PatternOptions());
  const Pattern pa = a.generate(plan);
  PatternGenerator b(model, from_file);
  const Pattern pb = b.generate(plan);
  ASSERT_EQ(pa.samples.size(), pb.samples.size());
  double d_max = 0;
  for (std::size_t k = 0; k < pa.samples.size(); ++k)
    d_max =
        std::max(d_max, (pa.samples[k].posture.q - pb.samples[k].posture.q).cwiseAbs().maxCoeff());
  EXPECT_EQ(d_max, 0.0);
}

// JVRC-1's file names its joints and links; with it the generator reads the legs as numerical
// ones and stands the robot: the soles where the pattern puts them, through the forward
// kinematics, to 1e-5 m.
TEST(RobotConfigTest, Jvrc1sFileFitsItsUrdfAndStandsTheRobot) {
  if (!std::filesystem::exists(kJvrc)) GTEST_SKIP() << kJvrc << " not found (../shared is absent)";
  RobotModel model = RobotModel::load(kJvrc);
  const RobotConfig c = RobotConfig::load(robots("jvrc1.yaml"));
  ASSERT_NO_THROW(c.check(model));
  PatternOptions o;
  c.apply(&o);
  PatternGenerator g(model, o);
  const Posture p = g.standard_posture();
  const RobotState at(model, p);
  const Eigen::Isometry3d X_LinkSole(Eigen::Translation3d(0.03, 0.0, -0.108));
  const Eigen::Vector3d l =
      (at.link_pose(model.require_link("L_ANKLE_P_S")) * X_LinkSole).translation();
  const Eigen::Vector3d r =
      (at.link_pose(model.require_link("R_ANKLE_P_S")) * X_LinkSole).translation();
  std::printf(
      "  jvrc1 standard posture: root at %.3f m, soles at z %.2e / %.2e m, %.3f m apart, "
      "standard waist height %.3f m\n",
      p.X_WB.translation().z(), l.z(), r.z(), l.y() - r.y(), g.standard_waist_height());
  EXPECT_NEAR(l.z(), 0.0, 1e-5);
  EXPECT_NEAR(r.z(), 0.0, 1e-5);
  EXPECT_GT(l.y() - r.y(), 0.1);
  EXPECT_GT(p.X_WB.translation().z(), 0.6);
}

TEST(RobotConfigTest, BadFilesAreNamed) {
  auto error_of = [](const std::string& yaml, const RobotModel* model) {
    try {
      const RobotConfig c = RobotConfig::parse(yaml, "test.yaml");
      if (model) c.check(*model);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  RobotModel model = RobotModel::load(default_robot_path());
  const std::string legs =
      "legs:\n  left: {joints: [LLEG_HIP_Y, LLEG_HIP_R, LLEG_HIP_P, LLEG_KNEE, LLEG_ANKLE_P, "
      "LLEG_ANKLE_R], sole: LLEG_SOLE}\n";
  EXPECT_EQ(error_of(legs, &model), "accepted");
  // A joint the URDF lacks.
  std::string e = error_of(
      "legs:\n  left: {joints: [LLEG_HIP_Y, LLEG_HIP_R, LLEG_HIP_X, LLEG_KNEE, LLEG_ANKLE_P, "
      "LLEG_ANKLE_R]}\n",
      &model);
  EXPECT_NE(e.find("legs.left.joints[2] = LLEG_HIP_X"), std::string::npos) << e;
  // A leg with five joints.
  e = error_of(
      "legs:\n  left: {joints: [LLEG_HIP_Y, LLEG_HIP_R, LLEG_HIP_P, LLEG_KNEE, "
      "LLEG_ANKLE_P]}\n",
      nullptr);
  EXPECT_NE(e.find("legs.left.joints: 5 joints (a leg needs six"), std::string::npos) << e;
  // A sole frame missing.
  e = error_of("legs:\n  right: {sole: RLEG_HEEL}\n", &model);
  EXPECT_NE(e.find("legs.right.sole = RLEG_HEEL"), std::string::npos) << e;
  e = error_of("cameras: {left: EYE}\n", &model);
  EXPECT_NE(e.find("cameras.left = EYE"), std::string::npos) << e;
  e = error_of("folded_arms: {LARM_SHOULDER_R: 9}\n", &model);
  EXPECT_NE(e.find("folded_arms.LARM_SHOULDER_R = 9"), std::string::npos) << e;
  EXPECT_NE(e.find("within its limits"), std::string::npos) << e;
  // The cameras' images and field of view.
  const RobotConfig cams = RobotConfig::parse(
      "cameras: {left: CAMERA_L_OPTICAL, right: CAMERA_R_OPTICAL, width: 640, height: 480, "
      "hfov_deg: 90}\n",
      "test.yaml");
  EXPECT_EQ(cams.camera_width_px, 640);
  EXPECT_EQ(cams.camera_height_px, 480);
  EXPECT_NEAR(cams.camera_vfov_deg, 2 * std::atan(0.75) * 180 / M_PI, 1e-9);  // tan 45 deg x 3/4
  EXPECT_EQ(RobotConfig::parse("cameras: {vfov_deg: 30}\n", "t").camera_vfov_deg, 30.0);
  // Sideways steps: into the planner's options; a negative one named.
  PlannerOptions steps;
  RobotConfig::parse("steps: {max_step_out: 0.04}\n", "t").apply(&steps);
  EXPECT_EQ(steps.max_step_out_m, 0.04);
  e = error_of("steps: {max_step_out: -0.1}\n", nullptr);
  EXPECT_NE(e.find("steps.max_step_out = -0.1 (expected >= 0)"), std::string::npos) << e;
  // The soles' stiffness, alone or with their bricks; zero or negative named.
  const RobotConfig stiff = RobotConfig::parse("soles: {stiffness: 2.5e5}\n", "t");
  EXPECT_EQ(stiff.sole_stiffness_n_per_m, 2.5e5);
  EXPECT_EQ(stiff.sole_half_size, Eigen::Vector3d::Zero());
  EXPECT_EQ(RobotConfig::defaults().sole_stiffness_n_per_m, 0.0);  // the physics' default
  e = error_of("soles: {half_size: [0.1, 0.04, 0.01], stiffness: 0}\n", nullptr);
  EXPECT_NE(e.find("soles.stiffness = 0 (expected > 0)"), std::string::npos) << e;
  e = error_of("cameras: {width: 640}\n", nullptr);
  EXPECT_NE(e.find("cameras: width and height go together"), std::string::npos) << e;
  e = error_of("cameras: {width: 640.5, height: 480}\n", nullptr);
  EXPECT_NE(e.find("cameras.width = 640.5 (expected a whole number of pixels"), std::string::npos)
      << e;
  e = error_of("cameras: {hfov_deg: 60}\n", nullptr);
  EXPECT_NE(e.find("cameras.hfov_deg needs the images' width and height"), std::string::npos) << e;
  e = error_of("cameras: {vfov_deg: 30, hfov_deg: 40, width: 64, height: 48}\n", nullptr);
  EXPECT_NE(e.find("vfov_deg or hfov_deg, not both"), std::string::npos) << e;
  e = error_of("cameras: {vfov_deg: 180}\n", nullptr);
  EXPECT_NE(e.find("cameras.vfov_deg = 180 (expected 1 to 170 deg)"), std::string::npos) << e;
  e = error_of("arms: {}\n", nullptr);
  EXPECT_NE(e.find("arms: unknown key"), std::string::npos) << e;
  e = error_of("servo: {kp_leg: -1}\n", nullptr);
  EXPECT_NE(e.find("servo.kp_leg = -1"), std::string::npos) << e;
  e = error_of("stabilizer: {damping: 0}\n", nullptr);
  EXPECT_NE(e.find("stabilizer.damping = 0"), std::string::npos) << e;
  e = error_of("legs: [", nullptr);
  EXPECT_NE(e.find("test.yaml: not YAML"), std::string::npos) << e;
  try {
    RobotConfig::load("/nonexistent/robot.yaml");
    FAIL() << "accepted";
  } catch (const InputError& x) {
    EXPECT_NE(std::string(x.what()).find("/nonexistent/robot.yaml: cannot be read"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace gridwalk::loco
