// The robot's own estimate from its sensors (issue: the closed loop with no ground-truth pose):
// the legs + IMU filter on the simulated robot's sensors, scored against the physics' truth,
// beside the legs alone (each stance sole taken as fixed) and the IMU alone (dead reckoning).
#include "gridwalk/estimate/leg_imu_ekf.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "gridwalk/core/error.hpp"
#include "gridwalk/estimate/leg_kinematics.hpp"
#include "gridwalk/loco/pattern_generator.hpp"
#include "gridwalk/sim/physics.hpp"

namespace gridwalk::estimate {
namespace {

std::string walk_file(const std::string& name) {
  return std::string(GRIDWALK_SOURCE_DIR) + "/datasets/walks/" + name;
}

sim::WalkResult run_physics(const loco::WalkPlan& plan, double friction) {
  loco::RobotModel model = loco::RobotModel::load(loco::default_robot_path());
  loco::PatternGenerator g(model, loco::PatternOptions());
  const loco::Pattern pattern = g.generate(plan);
  sim::PhysicsOptions o;
  o.sensors.enabled = true;
  o.set_friction(friction);
  sim::WalkSimulator s(model, sim::Scene(), o);
  return s.run(pattern);
}

struct Errors {
  double position_rmse = 0, position_final = 0, yaw_max_deg = 0, tilt_max_deg = 0;
};

double yaw_of(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

// Position and heading error of a track of root poses against the truth.
Errors score(const std::vector<Eigen::Isometry3d>& track, const std::vector<sim::BaseTruth>& t) {
  Errors e;
  for (std::size_t k = 0; k < track.size(); ++k) {
    const double d = (track[k].translation() - t[k].X_WB.translation()).norm();
    e.position_rmse += d * d;
    const double yaw =
        std::remainder(yaw_of(track[k].linear()) - yaw_of(t[k].X_WB.linear()), 2 * M_PI);
    e.yaw_max_deg = std::max(e.yaw_max_deg, std::abs(yaw) * 180 / M_PI);
    // Tilt: the angle between the estimated and true vertical in the root frame.
    const Eigen::Vector3d z_est = track[k].linear().transpose().col(2),
                          z_true = t[k].X_WB.linear().transpose().col(2);
    e.tilt_max_deg =
        std::max(e.tilt_max_deg, std::acos(std::clamp(z_est.dot(z_true), -1.0, 1.0)) * 180 / M_PI);
  }
  e.position_rmse = std::sqrt(e.position_rmse / static_cast<double>(track.size()));
  e.position_final = (track.back().translation() - t.back().X_WB.translation()).norm();
  return e;
}

void print(const char* what, const Errors& e) {
  std::printf("  %-28s position RMSE %.4f m, final %.4f m, yaw max %.3f deg, tilt max %.3f deg\n",
              what, e.position_rmse, e.position_final, e.yaw_max_deg, e.tilt_max_deg);
}

// The filter over a run: started at the true first state, then every sensor sample.
std::vector<Eigen::Isometry3d> filter(const sim::WalkResult& w, const EkfOptions& o,
                                      LegImuEkf* out = nullptr) {
  loco::RobotModel model = loco::RobotModel::load(loco::default_robot_path());
  LegKinematics kin(model);
  LegImuEkf ekf(o);
  const auto& m = w.sensors;
  ekf.reset(m[0].t, w.truth[0].X_WB, w.truth[0].v_WB, kin.soles(m[0].joints));
  std::vector<Eigen::Isometry3d> track = {ekf.pose()};
  for (std::size_t k = 1; k < m.size(); ++k) {
    ekf.predict(m[k].t, m[k].gyro, m[k].accel, {m[k].force_left_n, m[k].force_right_n});
    ekf.update_kinematics(kin.soles(m[k].joints));
    track.push_back(ekf.pose());
  }
  if (out) *out = ekf;
  return track;
}

// The legs alone: the more loaded sole stays where it was when it took the load; the root
// hangs from it through the encoders' kinematics.
std::vector<Eigen::Isometry3d> legs_alone(const sim::WalkResult& w) {
  loco::RobotModel model = loco::RobotModel::load(loco::default_robot_path());
  LegKinematics kin(model);
  const auto& m = w.sensors;
  Eigen::Isometry3d X_WB = w.truth[0].X_WB;
  int stance = m[0].force_left_n >= m[0].force_right_n ? 0 : 1;
  SolesInBase s = kin.soles(m[0].joints);
  Eigen::Isometry3d X_WS = X_WB * s[static_cast<std::size_t>(stance)];
  std::vector<Eigen::Isometry3d> track = {X_WB};
  for (std::size_t k = 1; k < m.size(); ++k) {
    s = kin.soles(m[k].joints);
    const int now = m[k].force_left_n >= m[k].force_right_n ? 0 : 1;
    if (now != stance) {  // the new stance sole where the root puts it now
      stance = now;
      X_WS = X_WB * s[static_cast<std::size_t>(stance)];
    }
    X_WB = X_WS * s[static_cast<std::size_t>(stance)].inverse();
    track.push_back(X_WB);
  }
  return track;
}

// The IMU alone: dead reckoning from the true first state (biases unknown: zero).
std::vector<Eigen::Isometry3d> imu_alone(const sim::WalkResult& w, double gravity) {
  const auto& m = w.sensors;
  Eigen::Matrix3d R = w.truth[0].X_WB.linear();
  Eigen::Vector3d v = w.truth[0].v_WB, p = w.truth[0].X_WB.translation();
  std::vector<Eigen::Isometry3d> track;
  Eigen::Isometry3d X = w.truth[0].X_WB;
  track.push_back(X);
  for (std::size_t k = 1; k < m.size(); ++k) {
    const double h = m[k].t - m[k - 1].t;
    const Eigen::Vector3d turn = m[k].gyro * h;
    const Eigen::Matrix3d half =
        Eigen::AngleAxisd(0.5 * turn.norm(), turn.normalized()).toRotationMatrix();
    const Eigen::Vector3d v1 = v + h * (R * half * m[k].accel - Eigen::Vector3d(0, 0, gravity));
    p += 0.5 * h * (v + v1);
    v = v1;
    R = R * half * half;
    X.linear() = R;
    X.translation() = p;
    track.push_back(X);
  }
  return track;
}

// Standing still for 20 s: the filter's estimate stays put, within what the IMU's bias model
// allows, while the IMU alone runs away quadratically with its turn-on bias.
TEST(LegImuEkfTest, AStandingRobotsEstimateDoesNotDrift) {
  loco::WalkPlan plan;
  plan.stand_before_s = 20.0;
  plan.stand_after_s = 0.0;
  const sim::WalkResult w = run_physics(plan, 1.0);
  ASSERT_FALSE(w.fell);
  ASSERT_GT(w.sensors.size(), 3000u);
  const EkfOptions o;
  LegImuEkf ekf(o);
  const Errors fused = score(filter(w, o, &ekf), w.truth);
  const Errors imu = score(imu_alone(w, o.gravity), w.truth);
  std::printf("standing %.1f s:\n", w.sensors.back().t);
  print("legs + IMU", fused);
  print("IMU alone", imu);
  // The gyro's roll and pitch rate biases are observable (the tilt is held by gravity).
  const Eigen::Vector3d bg = w.truth.back().gyro_bias;
  std::printf("  gyro bias true %.2e %.2e %.2e, estimated %.2e %.2e %.2e rad/s\n", bg.x(), bg.y(),
              bg.z(), ekf.gyro_bias().x(), ekf.gyro_bias().y(), ekf.gyro_bias().z());
  EXPECT_LT(fused.position_final, 0.005);
  // Within the bias model: a horizontal accelerometer bias is a tilt to the filter (they are
  // one measurement), the gyro's vertical bias turns the yaw (unobservable but through the
  // soles' baseline, which their stance noise lets give).
  const Eigen::Vector3d ba = w.truth.back().accel_bias;
  const double T = w.sensors.back().t;
  const double tilt_bound = std::atan(ba.head<2>().norm() / o.gravity) * 180 / M_PI + 0.1;
  const double yaw_bound = std::abs(bg.z()) * T * 180 / M_PI + 0.1;
  std::printf("  bounds from the true biases: tilt %.3f deg, yaw %.3f deg\n", tilt_bound,
              yaw_bound);
  EXPECT_LT(fused.tilt_max_deg, tilt_bound);
  EXPECT_LT(fused.yaw_max_deg, yaw_bound);
  EXPECT_GT(imu.position_final, 10 * fused.position_final);
  EXPECT_NEAR(ekf.gyro_bias().x(), bg.x(), 3e-4);
  EXPECT_NEAR(ekf.gyro_bias().y(), bg.y(), 3e-4);
}

// A walk on a slippery floor (friction 0.05: the stance soles slide up to 0.1 m): the filter
// follows the truth closer than the legs alone, which take every slide for a fixed sole (the
// filter lets a loaded sole go where its point moves faster than slip_speed).
TEST(LegImuEkfTest, OnASlipperyWalkTheFusionBeatsTheLegsAlone) {
  for (double mu : {1.0, 0.05}) {
    const sim::WalkResult w = run_physics(loco::load_walk_plan(walk_file("flat_walk.yaml")), mu);
    ASSERT_FALSE(w.fell);
    const EkfOptions o;
    const Errors fused = score(filter(w, o), w.truth);
    const Errors legs = score(legs_alone(w), w.truth);
    const Errors imu = score(imu_alone(w, o.gravity), w.truth);
    std::printf("flat walk %.2f m, friction %.2f, slip %.1f mm:\n",
                w.truth.back().X_WB.translation().x(), mu, 1e3 * w.max_slip_m);
    print("legs + IMU", fused);
    print("legs alone", legs);
    print("IMU alone", imu);
    EXPECT_LT(fused.tilt_max_deg, 0.5);
    if (mu < 0.5) {  // 0.0195 m at the end against 0.087 m; 0.65 deg against 9.3 deg
      EXPECT_LT(fused.position_final, 0.5 * legs.position_final);
      EXPECT_LT(fused.position_rmse, 0.5 * legs.position_rmse);
      EXPECT_LT(fused.yaw_max_deg, 0.25 * legs.yaw_max_deg);
      EXPECT_LT(fused.position_final, 0.03);
    } else {
      EXPECT_LT(fused.position_final, 0.02);  // 0.0126 m
    }
    EXPECT_LT(fused.position_final, imu.position_final);
  }
}

// A pose from vision pulls the estimate by its weight against the filter's own covariance:
// a sharp one all the way, a vague one hardly, an outlier not at all (gated).
TEST(LegImuEkfTest, APoseMeasurementIsWeighedByItsCovariance) {
  loco::WalkPlan plan;
  plan.stand_before_s = 2.0;
  plan.stand_after_s = 0.0;
  const sim::WalkResult w = run_physics(plan, 1.0);
  const EkfOptions o;
  LegImuEkf base(o);
  filter(w, o, &base);
  Eigen::Isometry3d X = base.pose();
  X.translation() += Eigen::Vector3d(0.05, -0.03, 0.0);
  X.linear() = X.linear() * Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double sigma_filter = std::sqrt(base.pose_covariance()(3, 3));
  struct Case {
    double sigma_m, sigma_rad, gate;
    double expect_fraction;  // of the offset taken
  };
  // As sharp as the filter on the position (and nothing on the rotation): half way, as the
  // Kalman gain P / (P + sigma^2) says.
  const Case even{sigma_filter, 10.0, 1e9, 0.5};
  for (const Case c : {Case{1e-5, 1e-5, 1e9, 1.0}, Case{10.0, 10.0, 1e9, 0.0},
                       Case{1e-3, 1e-3, 16.0, 0.0}, even}) {
    LegImuEkf ekf = base;
    Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
    cov.diagonal() << c.sigma_rad * c.sigma_rad, c.sigma_rad * c.sigma_rad,
        c.sigma_rad * c.sigma_rad, c.sigma_m * c.sigma_m, c.sigma_m * c.sigma_m,
        c.sigma_m * c.sigma_m;
    const double nis = ekf.update_pose(X, cov, c.gate);
    const double moved = (ekf.pose().translation() - base.pose().translation()).x() / 0.05;
    const double turned = std::atan2(ekf.pose().linear()(1, 0), ekf.pose().linear()(0, 0)) -
                          std::atan2(base.pose().linear()(1, 0), base.pose().linear()(0, 0));
    std::printf(
        "  pose sigma %.0e m: NIS %.1f, took %.4f of the offset, turned %.5f rad (filter "
        "sigma %.2e m)\n",
        c.sigma_m, nis, moved, turned, sigma_filter);
    if (c.sigma_rad > 1) {
      EXPECT_NEAR(moved, c.expect_fraction, c.sigma_m > 1 ? 2e-3 : 0.05);
      if (c.sigma_m > 1) {
        EXPECT_NEAR(turned, 0.0, 2e-4);
      }
    } else {
      EXPECT_NEAR(moved, c.expect_fraction, 2e-3);
      EXPECT_NEAR(turned, 0.02 * c.expect_fraction, 2e-4);
    }
    if (c.gate < 1e9) {
      EXPECT_LT(nis, 0.0);  // rejected
    } else {
      EXPECT_GT(nis, 0.0);
    }
  }
}

// The fixed-step contact's sole stiffness: four loaded corners, each half the material's.
double sole_stiffness() { return 4 * 0.5 * sim::PhysicsOptions().contact_stiffness; }

// The flat-floor prior with the soles' compliance: a loaded sole sinks by its load over the
// stiffness. Checked two ways: the physics' own soles sit that deep (truth), and the root's
// height estimate loses the bias a rigid prior gives it.
TEST(LegImuEkfTest, LoadedSolesSinkIntoTheFloorByTheirLoad) {
  loco::WalkPlan plan;
  plan.stand_before_s = 2.0;
  plan.stand_after_s = 0.0;
  const sim::WalkResult w = run_physics(plan, 1.0);
  ASSERT_FALSE(w.fell);
  const double k = sole_stiffness();
  // The truth: each sole's depth against its load over k (the soles' frame is their bottom).
  const sim::SensorSample& last = w.sensors.back();
  const sim::BaseTruth& t = w.truth.back();
  const double sink[2] = {last.force_left_n / k, last.force_right_n / k};
  std::printf("  loads %.0f / %.0f N: sink %.2f / %.2f mm, the physics' soles at %.2f / %.2f mm\n",
              last.force_left_n, last.force_right_n, 1e3 * sink[0], 1e3 * sink[1],
              1e3 * t.X_WS[0].translation().z(), 1e3 * t.X_WS[1].translation().z());
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(t.X_WS[i].translation().z(), -sink[i], 3e-4);
  EkfOptions rigid;
  EkfOptions compliant;
  compliant.sole_stiffness_n_per_m = k;
  const double dz_rigid = filter(w, rigid).back().translation().z() - t.X_WB.translation().z();
  const double dz_compliant =
      filter(w, compliant).back().translation().z() - t.X_WB.translation().z();
  std::printf("  root height error: rigid floor %.2f mm, compliant soles %.2f mm\n", 1e3 * dz_rigid,
              1e3 * dz_compliant);
  EXPECT_GT(dz_rigid, 0.6 * 0.5 * (sink[0] + sink[1]));  // the rigid prior lifts the root
  EXPECT_LT(std::abs(dz_compliant), 3e-4);
}

// A motion measured between a cloned instant and now is weighed against the filter's own
// motion since then (its relative covariance), not against its absolute pose: right after the
// clone the filter knows it has not moved and takes nothing; later, a measurement as sharp as
// its relative motion takes half of an offset (P_rel / (P_rel + sigma^2)), and a pose
// measurement of the same sharpness would take more (P_abs > P_rel).
TEST(LegImuEkfTest, AMotionIsWeighedAgainstTheFiltersOwnMotion) {
  loco::WalkPlan plan;
  plan.stand_before_s = 2.0;
  plan.stand_after_s = 0.0;
  const sim::WalkResult w = run_physics(plan, 1.0);
  const EkfOptions o;
  loco::RobotModel model = loco::RobotModel::load(loco::default_robot_path());
  LegKinematics kin(model);
  const auto& m = w.sensors;
  LegImuEkf ekf(o);
  ekf.reset(m[0].t, w.truth[0].X_WB, w.truth[0].v_WB, kin.soles(m[0].joints));
  const std::size_t half = m.size() / 2;
  auto run = [&](std::size_t from, std::size_t to) {
    for (std::size_t k = from; k < to; ++k) {
      ekf.predict(m[k].t, m[k].gyro, m[k].accel, {m[k].force_left_n, m[k].force_right_n});
      ekf.update_kinematics(kin.soles(m[k].joints));
    }
  };
  run(1, half);
  EXPECT_FALSE(ekf.has_clone());
  ekf.clone_pose();
  ASSERT_TRUE(ekf.has_clone());
  const Eigen::Isometry3d X_clone = ekf.pose();
  auto offset_motion = [&](const LegImuEkf& f, double dx) {
    Eigen::Isometry3d M = X_clone.inverse() * f.pose();
    M.translation().x() += dx;
    return M;
  };
  auto cov_of = [](double sigma_m, double sigma_rad) {
    Eigen::Matrix<double, 6, 6> c = Eigen::Matrix<double, 6, 6>::Zero();
    c.diagonal().head<3>().setConstant(sigma_rad * sigma_rad);
    c.diagonal().tail<3>() << sigma_m * sigma_m, 100, 100;  // x only
    return c;
  };
  {  // at once: no relative uncertainty, nothing taken
    LegImuEkf f = ekf;
    f.update_motion(offset_motion(f, 0.005), cov_of(1e-3, 10.0));
    EXPECT_NEAR((f.pose().translation() - X_clone.translation()).x(), 0.0, 1e-6);
    EXPECT_NEAR((f.cloned_pose().translation() - X_clone.translation()).x(), 0.0, 1e-6);
  }
  run(half, m.size());
  // The filter's relative variance of x since the clone (the clone's rows follow the pose's).
  const LegImuEkf::Covariance& P = ekf.covariance();
  const double p_rel = P(0, 0) + P(21, 21) - 2 * P(0, 21), p_abs = P(0, 0);
  std::printf("  x since the clone: sigma %.2e m; absolute sigma %.2e m\n", std::sqrt(p_rel),
              std::sqrt(p_abs));
  ASSERT_GT(p_abs, 1.5 * p_rel);
  const double sigma = std::sqrt(p_rel);
  LegImuEkf f = ekf;
  const double nis = f.update_motion(offset_motion(f, 0.005), cov_of(sigma, 10.0));
  // The motion's change (both ends move: the clone by its correlation with now).
  auto motion_x = [](const LegImuEkf& e) {
    return (e.cloned_pose().inverse() * e.pose()).translation().x();
  };
  const double taken = (motion_x(f) - motion_x(ekf)) / 0.005;
  LegImuEkf g = ekf;
  Eigen::Isometry3d X = ekf.pose();
  X.translation().x() += 0.005;
  g.update_pose(X, cov_of(sigma, 10.0));
  const double taken_pose = (g.pose().translation() - ekf.pose().translation()).x() / 0.005;
  std::printf("  took %.3f of the motion's offset (NIS %.2f), %.3f as a pose\n", taken, nis,
              taken_pose);
  EXPECT_NEAR(taken, 0.5, 0.03);
  EXPECT_NEAR(taken_pose, p_abs / (p_abs + sigma * sigma), 0.03);
  EXPECT_GT(taken_pose, taken + 0.1);
  // Without a clone there is no motion to measure.
  f.drop_clone();
  EXPECT_THROW(f.update_motion(offset_motion(f, 0.0), cov_of(1e-3, 1e-3)), InputError);
}

// Vision's motions between views (here the true root's motion every 0.2 s with 0.3 mm and
// 0.1 mrad of noise, fixed seed: the stereo odometry's between views in the gate runs) on the
// slippery walk: the fused estimate follows the truth far closer than the legs + IMU alone,
// and ends closer than the motions chained on their own.
TEST(LegImuEkfTest, MotionsBetweenViewsBoundTheDrift) {
  const sim::WalkResult w = run_physics(loco::load_walk_plan(walk_file("flat_walk.yaml")), 0.05);
  ASSERT_FALSE(w.fell);
  EkfOptions o;
  o.sole_stiffness_n_per_m = sole_stiffness();
  loco::RobotModel model = loco::RobotModel::load(loco::default_robot_path());
  LegKinematics kin(model);
  const auto& m = w.sensors;
  LegImuEkf ekf(o);
  ekf.reset(m[0].t, w.truth[0].X_WB, w.truth[0].v_WB, kin.soles(m[0].joints));
  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double sm = 3e-4, sr = 1e-4;  // the stereo odometry's increments in the gate runs
  auto noisy = [&](const Eigen::Isometry3d& M) {
    Eigen::Vector3d dr(n01(rng), n01(rng), n01(rng)), dt(n01(rng), n01(rng), n01(rng));
    Eigen::Isometry3d N = M;
    N.linear() = M.linear() * Eigen::AngleAxisd(sr * dr.norm(), dr.normalized()).toRotationMatrix();
    N.translation() += M.linear() * (sm * dt);
    return N;
  };
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
  cov.diagonal() << sr * sr, sr * sr, sr * sr, sm * sm, sm * sm, sm * sm;
  std::vector<Eigen::Isometry3d> track = {ekf.pose()}, chained = {w.truth[0].X_WB};
  std::vector<sim::BaseTruth> at_views = {w.truth[0]};
  Eigen::Isometry3d X_chain = w.truth[0].X_WB, X_true_clone = w.truth[0].X_WB;
  ekf.clone_pose();
  int rejected = 0;
  for (std::size_t k = 1; k < m.size(); ++k) {
    ekf.predict(m[k].t, m[k].gyro, m[k].accel, {m[k].force_left_n, m[k].force_right_n});
    ekf.update_kinematics(kin.soles(m[k].joints));
    if (k % 40 == 0) {  // 0.2 s at 5 ms
      const Eigen::Isometry3d M = noisy(X_true_clone.inverse() * w.truth[k].X_WB);
      X_chain = X_chain * M;
      if (ekf.update_motion(M, cov, 30.0) < 0) ++rejected;
      ekf.clone_pose();
      X_true_clone = w.truth[k].X_WB;
      chained.push_back(X_chain);
      at_views.push_back(w.truth[k]);
    }
    track.push_back(ekf.pose());
  }
  const Errors fused = score(track, w.truth);
  const Errors legs_imu = score(filter(w, o), w.truth);
  const Errors motions = score(chained, at_views);
  std::printf("slippery walk, slip %.1f mm:\n", 1e3 * w.max_slip_m);
  print("legs + IMU + motions", fused);
  print("legs + IMU", legs_imu);
  print("motions chained (at views)", motions);
  EXPECT_EQ(rejected, 0);
  EXPECT_LT(fused.position_rmse, 0.25 * legs_imu.position_rmse);
  EXPECT_LT(fused.yaw_max_deg, 0.25 * legs_imu.yaw_max_deg);
  EXPECT_LT(fused.position_final, motions.position_final);
}

TEST(LegImuEkfTest, BadInputsAreNamed) {
  EkfOptions o;
  o.stance_noise = 0;
  o.gravity = -1;
  try {
    LegImuEkf bad(o);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("stance-noise = 0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("gravity = -1"), std::string::npos) << e.what();
  }
  LegImuEkf ekf;
  EXPECT_THROW(ekf.predict(0.1, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), {300.0, 300.0}),
               InputError);
  SolesInBase s = {Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()};
  ekf.reset(1.0, Eigen::Isometry3d::Identity(), Eigen::Vector3d::Zero(), s);
  try {
    ekf.predict(1.0, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81), {300.0, 300.0});
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("IMU time 1 s is not after 1 s"), std::string::npos)
        << e.what();
  }
  loco::RobotModel model = loco::RobotModel::load(loco::default_robot_path());
  LegKinematics kin(model);
  EXPECT_THROW(kin.soles(Eigen::VectorXd::Zero(3)), InputError);
}

}  // namespace
}  // namespace gridwalk::estimate
