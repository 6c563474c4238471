#include "gridwalk/loco/pattern_generator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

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

// The neck turns smoothly as the camera goes below H (a trunk bending forward takes it there):
// a camera at or above H aims as it would 1 cm below. Before, view control switched on there and
// JVRC-1's neck jumped 0.33 rad in one 5 ms sample (its multibody ZMP 9.5 m off for a sample).
TEST(ViewControlTest, TheNeckIsContinuousAsTheCameraGoesBelowH) {
  RobotModel model = RobotModel::load(default_robot_path());
  PatternOptions o;
  o.standard_height_m = 1.5;
  const PatternGenerator g(model, o);
  const int neck = model.require_joint(o.neck_pitch_joint);
  auto neck_at = [&](double hc) {
    Eigen::VectorXd q = model.zero_posture().q;
    g.apply_view_control(&q, hc, 0.0);
    return q[neck];
  };
  const double below = neck_at(1.5 - 0.01 - 1e-4), at = neck_at(1.5), above = neck_at(1.7);
  const ViewDirection v = view_direction(1.5, 1.49, o.camera_vfov_rad);
  EXPECT_NEAR(at, v.neck_pitch, 1e-12);
  EXPECT_EQ(above, at);
  EXPECT_NEAR(below, at, 1e-3);
  // At H the camera looks down by half its field of view: the view's upper edge level.
  EXPECT_NEAR(at, 0.5 * o.camera_vfov_rad, 0.005);
  // Below the clamp the paper's view direction.
  EXPECT_NEAR(neck_at(1.2), view_direction(1.5, 1.2, o.camera_vfov_rad).neck_pitch, 1e-12);
}

// Where the view as walked first covers a span of heights: the points at that distance on the
// heights' ends are on the image's edges (projected through the camera's pose nodded and not);
// against eq. 9 on the camera's height, the paper's view (no nod) covers the floor up to H at
// about D (the neck's pitch moves the camera a little, which eq. 9 does not count); a nod brings
// the floor nearer and leaves the heights above the camera where they were.
TEST(ViewControlTest, TheViewCoversTheFloorUpToHFirstAboutEquation9sDistance) {
  RobotModel model = RobotModel::load(default_robot_path());
  PatternOptions o;
  o.standard_height_m = 1.65;
  o.view_nod_rad = 0.12;
  const PatternGenerator g(model, o);
  const int camera = model.require_link(o.camera_link);
  // The camera's pose as walked, nodded by `nod`; the standard posture stands with its mid-soles
  // point at the origin.
  auto pose = [&](double nod) {
    Posture p = g.standard_posture();
    g.apply_view_control(&p, nod);
    return RobotState(model, p).link_pose(camera);
  };
  // The angle below the optical axis at which the camera sees a point (optical y down).
  auto below_axis = [&](const Eigen::Isometry3d& X, const Eigen::Vector3d& point) {
    const Eigen::Vector3d c = X.inverse() * point;
    return std::atan2(c.y(), c.z());
  };
  const double half = 0.5 * o.camera_vfov_rad;
  const double d_top = g.view_cover_distance(1.4, 1.65);
  EXPECT_NEAR(below_axis(pose(0), Eigen::Vector3d(d_top, 0, 1.65)), -half, 1e-6);
  const double d_floor = g.view_cover_distance(0.1, 1.2);
  EXPECT_NEAR(below_axis(pose(1), Eigen::Vector3d(d_floor, 0, 0.1)), half, 1e-6);
  EXPECT_DOUBLE_EQ(g.view_cover_distance(0.1, 1.65), std::max(d_top, d_floor));
  // The heights the gate simulation's hold covers: the floor's clearance, the standing posture's
  // top and clearance.
  const double top = g.standard_posture_height() + 0.04;
  std::printf("view covers 0.1 m from %.3f m, %.3f m from %.3f m (mid-soles point ahead)\n",
              g.view_cover_distance(0.1, 1.0), top, g.view_cover_distance(1.4, top));
  // Against eq. 9 without the nod.
  const RobotState standing(model, g.standard_posture());
  const Eigen::Vector3d c = standing.link_pose(camera).translation();
  const ViewDirection v = view_direction(1.65, c.z(), o.camera_vfov_rad);
  PatternOptions plain_o = o;
  plain_o.view_nod_rad = 0;
  const PatternGenerator plain(model, plain_o);
  EXPECT_NEAR(plain.view_cover_distance(0.0, 1.65), c.x() + v.distance, 0.05 * v.distance);
  EXPECT_NEAR(plain.view_cover_distance(0.0, c.z()), c.x() + v.distance, 0.05 * v.distance);
  // The nod: the floor 0.9 m nearer (0.12 rad deeper at about 1.4 m high), the top the same.
  EXPECT_LT(g.view_cover_distance(0.0, c.z()), plain.view_cover_distance(0.0, c.z()) - 0.8);
  EXPECT_DOUBLE_EQ(g.view_cover_distance(1.4, 1.65), plain.view_cover_distance(1.4, 1.65));
  // No camera to look with: nothing to cover.
  o.camera_link = "NO_SUCH_LINK";
  EXPECT_EQ(PatternGenerator(model, o).view_cover_distance(0.0, 1.65), 0.0);
}

// The lift: a camera lower than the standard posture's, not nodded, raises its view's upper edge
// by the elevation to H at view_lift_distance_m less eq. 9's (less the same standing); nodded fully
// down, it looks as without the lift; standing, the lift is none.
TEST(ViewControlTest, ADuckedCameraNodsUpByTheLiftThatCoversHAtTheLiftDistance) {
  RobotModel model = RobotModel::load(default_robot_path());
  PatternOptions o;
  o.standard_height_m = 1.65;
  o.view_nod_rad = 0.12;
  const PatternGenerator plain(model, o);
  o.view_lift_distance_m = 2.8;
  const PatternGenerator lifted(model, o);
  const int camera = model.require_link(o.camera_link);
  // The upper edge's elevation of a posture, nodded by `nod`.
  auto upper_edge = [&](const PatternGenerator& g, Posture p, double nod) {
    g.apply_view_control(&p, nod);
    const Eigen::Vector3d axis = RobotState(model, p).link_pose(camera).linear().col(2);
    return std::atan2(axis.z(), std::hypot(axis.x(), axis.y())) + 0.5 * o.camera_vfov_rad;
  };
  const Posture standing = plain.standard_posture();
  EXPECT_NEAR(upper_edge(lifted, standing, 0), upper_edge(plain, standing, 0), 1e-12);
  // Eq. 9's distance and the elevation to H at 2.8 m, at a camera height.
  const double H = 1.65;
  auto lift_at = [&](double hc) {
    return std::atan((H - hc) / 2.8) -
           std::atan((H - hc) / view_direction(H, hc, o.camera_vfov_rad).distance);
  };
  const double hc_std = RobotState(model, standing).link_pose(camera).translation().z();
  for (const double down : {0.15, 0.3}) {
    const Posture ducked = plain.balanced_posture(plain.standard_waist_height() - down, {});
    const double hc = RobotState(model, ducked).link_pose(camera).translation().z();
    const double want = lift_at(hc) - lift_at(hc_std);
    EXPECT_NEAR(upper_edge(lifted, ducked, 0) - upper_edge(plain, ducked, 0), want, 1e-9);
    EXPECT_NEAR(lifted.upper_edge_lift(hc) - lifted.upper_edge_lift(hc_std), want, 1e-12);
    EXPECT_NEAR(upper_edge(lifted, ducked, 1), upper_edge(plain, ducked, 1), 1e-12);
    EXPECT_NEAR(upper_edge(lifted, ducked, 0.5) - upper_edge(plain, ducked, 0.5), 0.5 * want, 1e-9);
    std::printf("camera %.3f m (standing %.3f m): lift %.4f rad\n", hc, hc_std, want);
    EXPECT_GT(want, down == 0.3 ? 0.025 : 0.012);
  }
  EXPECT_NEAR(lift_at(hc_std), lifted.upper_edge_lift(hc_std), 1e-12);
  EXPECT_EQ(plain.upper_edge_lift(1.0), 0.0);
  o.view_lift_distance_m = -1;
  EXPECT_THROW(PatternGenerator(model, o), InputError);
}

// The gaze: a step's neck yaw target turns the cameras from the path by that much at the step's
// end (measured on the camera's optical axis through the kinematics), held within
// view_gaze_max_rad; with no gaze allowed the cameras look along the path whatever the step asks.
TEST(ViewControlTest, TheGazeTurnsTheCamerasFromThePathWithinItsMaximum) {
  RobotModel model = RobotModel::load(default_robot_path());
  const int camera = model.require_link("CAMERA_L_OPTICAL");
  auto azimuth_at_end_of_steps = [&](double max_rad, double asked) {
    PatternOptions o;
    o.view_gaze_max_rad = max_rad;
    const PatternGenerator g(model, o);
    WalkPlan plan;
    plan.stand_before_s = 0.8;
    plan.stand_after_s = 0.5;
    for (int i = 1; i <= 2; ++i) {
      StepSpec s;
      s.foot = i % 2 ? Foot::kRight : Foot::kLeft;
      s.to = Eigen::Vector3d(0.1 * i, i % 2 ? -0.095 : 0.095, 0);
      s.upper_body["HEAD_Y"] = asked;
      plan.steps.push_back(s);
    }
    const Pattern p = g.generate(plan);
    std::vector<double> out;
    for (const double t : {0.0, 0.8 + 0.8, p.samples.back().t}) {
      const PatternSample& s = p.samples[static_cast<std::size_t>(std::lround(t / p.dt))];
      const RobotState at(model, s.posture);
      const Eigen::Vector3d axis = at.link_pose(camera).linear().col(2);
      out.push_back(std::atan2(axis.y(), axis.x()));
    }
    return out;
  };
  // At the start along the path; at the first step's end (1.6 s) and after, turned 0.25 rad.
  const std::vector<double> turned = azimuth_at_end_of_steps(0.3, 0.25);
  EXPECT_NEAR(turned[0], 0.0, 1e-6);
  EXPECT_NEAR(turned[1], 0.25, 1e-6);
  EXPECT_NEAR(turned[2], 0.25, 1e-6);
  // Asked beyond the maximum: held at it.
  EXPECT_NEAR(azimuth_at_end_of_steps(0.3, -0.5)[2], -0.3, 1e-6);
  // No gaze allowed (the default): along the path.
  EXPECT_NEAR(azimuth_at_end_of_steps(0.0, 0.25)[2], 0.0, 1e-6);
  PatternOptions bad;
  bad.view_gaze_max_rad = 1.2;
  EXPECT_THROW(PatternGenerator(model, bad), InputError);
  // While turned, the nod goes deeper in proportion to the turn: all of view_gaze_nod_rad at the
  // full turn, half of it at half; not at all where the head does not nod.
  PatternOptions o;
  o.view_gaze_max_rad = 0.3;
  o.view_nod_rad = 0.12;
  o.view_gaze_nod_rad = 0.1;
  const PatternGenerator g(model, o);
  const int head_y = model.require_joint("HEAD_Y"), head_p = model.require_joint("HEAD_P");
  auto pitch = [&](double gaze, double nod) {
    Eigen::VectorXd q = model.zero_posture().q;
    q[head_y] = gaze;
    g.apply_view_control(&q, 1.2, nod);
    return q[head_p];
  };
  EXPECT_NEAR(pitch(0, 1) - pitch(0, 0), 0.12, 1e-12);
  EXPECT_NEAR(pitch(0.3, 1) - pitch(0, 1), 0.1, 1e-12);
  EXPECT_NEAR(pitch(-0.15, 1) - pitch(0, 1), 0.05, 1e-12);
  EXPECT_NEAR(pitch(0.3, 0) - pitch(0, 0), 0.0, 1e-12);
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

// The height bins against points sampled densely inside every collision box (an independent
// count): each bin at least as high as any sampled point in it (the pieces' corners bound them),
// at most 0.08 m higher (a piece a quarter of a box's edge, tilted, over a bin it only touches);
// the highest bin the silhouette's height, the bins spanning its extent along the path.
TEST(PatternTest, HeightBinsBoundTheCollisionGeometryAlongThePath) {
  RobotModel r = RobotModel::load(GRIDWALK_ROBOT_URDF);
  PatternGenerator g(r);
  std::map<std::string, double> bent = {{"CHEST_P", 0.85}};
  for (const Posture& posture : {g.standard_posture(), g.balanced_posture(0.6, bent)}) {
    const RobotState state(r, posture);
    const double bin = 0.04;
    const std::map<int, double> bins = height_bins(state, 0.0, bin);
    ASSERT_FALSE(bins.empty());
    std::map<int, double> sampled;
    constexpr int kSamples = 12;
    for (const LinkBox& b : r.collision_boxes()) {
      const Eigen::Isometry3d X = state.link_pose(b.link) * b.X_LG;
      for (int i = 0; i <= kSamples; ++i)
        for (int j = 0; j <= kSamples; ++j)
          for (int k = 0; k <= kSamples; ++k) {
            const Eigen::Vector3d u = Eigen::Vector3d(i, j, k) / kSamples;
            const Eigen::Vector3d p =
                X * ((u - Eigen::Vector3d::Constant(0.5)).cwiseProduct(b.size));
            const int q = static_cast<int>(std::floor(p.x() / bin));
            auto [it, added] = sampled.emplace(q, p.z());
            if (!added) it->second = std::max(it->second, p.z());
          }
    }
    const Silhouette s = silhouette(state, 0.0);
    const double root_x = posture.X_WB.translation().x();
    double highest = 0;
    for (const auto& [q, z] : sampled) {
      ASSERT_TRUE(bins.count(q)) << "bin " << q;
      EXPECT_GE(bins.at(q), z - 1e-9) << "bin " << q;
      EXPECT_LE(bins.at(q), z + 0.08) << "bin " << q;
    }
    for (const auto& kv : bins) highest = std::max(highest, kv.second);
    EXPECT_NEAR(highest, s.height, 1e-9);
    EXPECT_LE(bins.begin()->first * bin, root_x + s.back + 1e-9);
    EXPECT_GE((bins.rbegin()->first + 1) * bin, root_x + s.front - 1e-9);
    EXPECT_GT(bins.begin()->first * bin, root_x + s.back - bin - 1e-9);
    std::printf("bins %d to %d: highest %.3f m, first %.3f m, last %.3f m\n", bins.begin()->first,
                bins.rbegin()->first, highest, bins.begin()->second, bins.rbegin()->second);
  }
  EXPECT_THROW(height_bins(RobotState(r, g.standard_posture()), 0.0, 0.0), InputError);
  EXPECT_THROW(height_bins(RobotState(r, g.standard_posture()), 0.0, 0.04, 0), InputError);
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

// The online generator's continuation: regenerating from the start of a step with the same steps
// ahead reproduces the pattern (the mass point, the controller's memory, an arm motion under way,
// a height change ahead), and a pattern spliced with other steps stays continuous.
TEST(PatternTest, ContinuationFromAStepReproducesThePattern) {
  RobotModel r = RobotModel::load(GRIDWALK_ROBOT_URDF);
  PatternGenerator g(r);
  for (const char* file : {"arms_walk.yaml", "duck_walk.yaml"}) {
    const WalkPlan plan = load_walk_plan(walk(file));
    const Pattern full = g.generate(plan);
    for (int step : {1, 3}) {
      std::size_t k = 0;
      while (full.samples[k].step != step) ++k;
      WalkPlan rest = plan;
      rest.stand_before_s = 0;
      rest.steps.erase(rest.steps.begin(), rest.steps.begin() + step);
      const Continuation from{&full, k};
      const Pattern cont = g.generate(rest, &from);
      ASSERT_EQ(cont.first_index, k) << file;
      ASSERT_EQ(cont.samples.size(), full.samples.size() - k) << file;
      double dq = 0, dx = 0, dc = 0;
      for (std::size_t i = 0; i < cont.samples.size(); ++i) {
        const PatternSample& a = full.samples[k + i];
        const PatternSample& b = cont.samples[i];
        EXPECT_DOUBLE_EQ(a.t, b.t);
        dq = std::max(dq, (a.posture.q - b.posture.q).cwiseAbs().maxCoeff());
        dx = std::max(dx, (a.posture.X_WB.translation() - b.posture.X_WB.translation()).norm());
        dc = std::max(dc, std::max((a.com_plan.x - b.com_plan.x).norm(),
                                   (a.com_plan.y - b.com_plan.y).norm()));
      }
      std::printf("%s from step %d: max differences q %.2e rad, waist %.2e m, CoM %.2e\n", file,
                  step, dq, dx, dc);
      EXPECT_LT(dq, 1e-9) << file << " step " << step;
      EXPECT_LT(dx, 1e-9) << file << " step " << step;
      EXPECT_LT(dc, 1e-9) << file << " step " << step;
    }
  }
  // Other steps ahead: shorter steps from step 2 on. The waist stays continuous at the splice
  // (its change over one sample no larger than the largest one of the original walk).
  const WalkPlan plan = load_walk_plan(walk("flat_walk.yaml"));
  Pattern p = g.generate(plan);
  std::size_t k = 0;
  while (p.samples[k].step != 2) ++k;
  WalkPlan rest = plan;
  rest.stand_before_s = 0;
  rest.steps.erase(rest.steps.begin(), rest.steps.begin() + 2);
  for (StepSpec& s : rest.steps) s.to.x() = p.samples[k].X_WLsole.translation().x() + 0.1;
  const Continuation from{&p, k};
  const Pattern cont = g.generate(rest, &from);
  double max_change = 0;
  for (std::size_t i = 1; i < p.samples.size(); ++i)
    max_change = std::max(max_change, (p.samples[i].posture.X_WB.translation() -
                                       p.samples[i - 1].posture.X_WB.translation())
                                          .norm());
  splice(&p, cont);
  ASSERT_EQ(p.samples.size(), k + cont.samples.size());
  double worst = 0;
  for (std::size_t i = k - 5; i < k + 5; ++i) {
    worst = std::max(worst, (p.samples[i + 1].posture.X_WB.translation() -
                             p.samples[i].posture.X_WB.translation())
                                .norm());
    EXPECT_NEAR(p.samples[i + 1].t - p.samples[i].t, p.dt, 1e-12);
  }
  EXPECT_LE(worst, max_change);
  // It ends where the new steps said.
  EXPECT_NEAR(p.samples.back().X_WLsole.translation().x(),
              p.samples[k].X_WLsole.translation().x() + 0.1, 1e-9);
  // Not from a single-support sample.
  std::size_t ss = 0;
  while (p.samples[ss].support == Support::kDouble) ++ss;
  const Continuation bad{&p, ss};
  EXPECT_THROW(g.generate(rest, &bad), InputError);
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
