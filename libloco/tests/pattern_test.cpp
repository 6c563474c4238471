#include "gridwalk/loco/pattern_generator.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/silhouette.hpp"
#include "gridwalk/loco/view_control.hpp"

namespace gridwalk::loco {
namespace {

std::string walk(const std::string& name) {
  return std::string(GRIDWALK_SOURCE_DIR) + "/datasets/walks/" + name;
}

TEST(ViewControlTest, ThePapersExampleNeedsAbout3Point3Metres) {
  const double theta = 25.4 * M_PI / 180;
  const ViewDirection v = view_direction(1.5, 1.2, theta);
  EXPECT_NEAR(v.distance, 3.3, 0.02 * 3.3);
  // Eq. 8 holds for the solution of eq. 9.
  EXPECT_NEAR(std::tan(v.theta_l), 1.2 / v.distance, 1e-12);
  EXPECT_NEAR(std::tan(theta - v.theta_l), (1.5 - 1.2) / v.distance, 1e-12);
  EXPECT_NEAR(v.neck_pitch, v.theta_l - theta / 2, 1e-15);
  EXPECT_GT(v.neck_pitch, 0.0);  // a lowered camera looks down
  EXPECT_THROW(view_direction(1.5, 1.6, theta), InputError);
}

TEST(PatternTest, TheStandardPostureMeasuresLikeHrp2) {
  RobotModel r = RobotModel::load(GRIDWALK_ROBOT_URDF);
  PatternGenerator g(r);
  const Silhouette s = silhouette(r, g.standard_posture(), 0.0);
  EXPECT_NEAR(s.width, 0.75, 0.03);
  EXPECT_NEAR(s.height, 1.50, 0.02);
  // Twisting the trunk 45 deg narrows the silhouette (what the planner uses at narrow gates).
  Posture twisted = g.standard_posture();
  twisted.q[r.require_joint("CHEST_Y")] = M_PI / 4;
  EXPECT_LT(silhouette(r, twisted, 0.0).width, s.width - 0.08);
}

struct Walked {
  Pattern pattern;
  MultibodyZmp mb;
};

Walked generate(const std::string& file, PreviewModel model, bool compensation) {
  RobotModel r = RobotModel::load(GRIDWALK_ROBOT_URDF);
  PatternOptions o;
  o.preview.model = model;
  o.com_compensation = compensation;
  PatternGenerator g(r, o);
  Walked w;
  w.pattern = g.generate(load_walk_plan(walk(file)));
  w.mb = multibody_zmp(r, w.pattern, g.sole());
  return w;
}

TEST(PatternTest, FlatWalkTracksTheZmpWithinEightMillimetres) {
  const Walked tv = generate("flat_walk.yaml", PreviewModel::kTimeVarying, true);
  const Walked fixed = generate("flat_walk.yaml", PreviewModel::kFixedGains, true);
  std::printf(
      "flat: cart-table ZMP error %.2f mm (time-varying), %.2f mm (fixed); multibody %.1f mm, "
      "margin %.1f mm\n",
      1e3 * tv.pattern.zmp_error_max_m, 1e3 * fixed.pattern.zmp_error_max_m,
      1e3 * tv.mb.error_max_m, 1e3 * tv.mb.min_margin_m);
  EXPECT_LE(tv.pattern.zmp_error_max_m, 0.008);
  EXPECT_LE(fixed.pattern.zmp_error_max_m, 0.008);
  EXPECT_GE(tv.mb.min_margin_m, 0.020);
  // The walk goes where the steps say: 2 m forward, feet together.
  const PatternSample& end = tv.pattern.samples.back();
  EXPECT_NEAR(end.X_WLsole.translation().x(), 2.0, 1e-12);
  EXPECT_NEAR(end.com_plan.x[0], 2.0, 0.005);
}

TEST(PatternTest, DuckingWalkNeedsTheTimeVaryingModel) {
  const Walked tv = generate("duck_walk.yaml", PreviewModel::kTimeVarying, true);
  const Walked fixed = generate("duck_walk.yaml", PreviewModel::kFixedGains, true);
  const Walked resched = generate("duck_walk.yaml", PreviewModel::kRescheduled, true);
  std::printf(
      "duck: cart-table ZMP error %.2f mm (time-varying), %.2f mm (rescheduled), %.2f mm (fixed at "
      "the first height)\n",
      1e3 * tv.pattern.zmp_error_max_m, 1e3 * resched.pattern.zmp_error_max_m,
      1e3 * fixed.pattern.zmp_error_max_m);
  std::printf("duck: multibody ZMP error %.1f mm, support margin %.1f mm\n",
              1e3 * tv.mb.error_max_m, 1e3 * tv.mb.min_margin_m);
  EXPECT_LE(tv.pattern.zmp_error_max_m, 0.010);
  EXPECT_GT(fixed.pattern.zmp_error_max_m, tv.pattern.zmp_error_max_m);
  EXPECT_GE(tv.mb.min_margin_m, 0.020);
  double lowest = 1e9;
  for (const PatternSample& s : tv.pattern.samples) lowest = std::min(lowest, s.z);
  EXPECT_NEAR(lowest, 0.58, 1e-9);
}

TEST(PatternTest, ArmsCaseStaysInsideTheSupportOnlyWithCompensation) {
  const Walked on = generate("arms_walk.yaml", PreviewModel::kTimeVarying, true);
  const Walked off = generate("arms_walk.yaml", PreviewModel::kTimeVarying, false);
  // The arms' CoM shift at the end of the motion: about 2 cm forward and 2 cm left (paper Fig. 9).
  const PatternSample& last = on.pattern.samples.back();
  std::printf(
      "arms: c_err (%.1f, %.1f) mm; multibody ZMP error %.1f / %.1f mm, margin %.1f / %.1f mm "
      "(with / without compensation)\n",
      1e3 * last.com_error.x(), 1e3 * last.com_error.y(), 1e3 * on.mb.error_max_m,
      1e3 * off.mb.error_max_m, 1e3 * on.mb.min_margin_m, 1e3 * off.mb.min_margin_m);
  EXPECT_NEAR(last.com_error.x(), 0.02, 0.01);
  EXPECT_NEAR(last.com_error.y(), 0.02, 0.01);
  EXPECT_GE(on.mb.min_margin_m, 0.020);
  EXPECT_LT(off.mb.min_margin_m, on.mb.min_margin_m - 0.01);
  EXPECT_GT(off.mb.error_max_m, on.mb.error_max_m + 0.01);
}

TEST(PatternTest, BadPlansAreNamed) {
  RobotModel r = RobotModel::load(GRIDWALK_ROBOT_URDF);
  PatternGenerator g(r);
  auto error = [&](const std::string& yaml) {
    try {
      g.generate(parse_walk_plan(yaml, "S.yaml"));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("steps:\n  - {foot: right}\n").find("steps[0].to: missing"), std::string::npos);
  EXPECT_NE(error("steps:\n  - {foot: right, to: [0.2, -0.1, 0], single_support: -0.7}\n")
                .find("single_support = -0.7"),
            std::string::npos);
  EXPECT_NE(error("steps:\n  - {foot: middle, to: [0.2, -0.1, 0]}\n").find("foot = middle"),
            std::string::npos);
  EXPECT_NE(
      error("steps:\n  - {foot: right, to: [0.2, -0.1, 0], speed: 3}\n").find("speed: unknown key"),
      std::string::npos);
  const std::string far = error("steps:\n  - {foot: right, to: [1.5, -0.1, 0]}\n");
  EXPECT_NE(far.find("step 0"), std::string::npos) << far;
  EXPECT_NE(far.find("right leg"), std::string::npos) << far;
  EXPECT_NE(error("steps:\n  - {foot: right, to: [0.2, -0.1, 0], upper_body: {NO_JOINT: 1}}\n")
                .find("NO_JOINT"),
            std::string::npos);
  EXPECT_NE(error("").find("empty"), std::string::npos);
  EXPECT_THROW(load_walk_plan("/nonexistent/steps.yaml"), InputError);
}

}  // namespace
}  // namespace gridwalk::loco
