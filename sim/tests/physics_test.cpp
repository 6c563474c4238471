// The generated walks in Simbody physics (issue: sim part 1). Each case prints its figures.
#include "gridwalk/sim/physics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/silhouette.hpp"
#include "gridwalk/loco/step_planner.hpp"

namespace gridwalk::sim {
namespace {

std::string walk(const std::string& name) {
  return std::string(GRIDWALK_SOURCE_DIR) + "/datasets/walks/" + name;
}

struct Simulated {
  loco::Pattern pattern;
  WalkResult result;
};

Simulated simulate(const std::string& file, bool compensation, PhysicsOptions o,
                   const Scene& scene = Scene()) {
  loco::RobotModel model = loco::RobotModel::load(loco::default_robot_path());
  loco::PatternOptions po;
  po.com_compensation = compensation;
  loco::PatternGenerator g(model, po);
  Simulated r;
  r.pattern = g.generate(loco::load_walk_plan(walk(file)));
  WalkSimulator sim(model, scene, o);
  r.result = sim.run(r.pattern);
  return r;
}

void print(const char* what, const WalkResult& r) {
  std::printf(
      "%s: fell %s%s%s, max tilt %.2f deg (roll %.2f, pitch %.2f), slip %.1f mm, CoP margin %.1f "
      "mm, "
      "sim %.2f s in %.2f s (real-time factor %.2f)\n",
      what, r.fell ? "yes at " : "no", r.fell ? std::to_string(r.fall_time_s).c_str() : "",
      r.fell ? (" (" + r.fall_reason + ")").c_str() : "", r.max_trunk_tilt_deg,
      r.max_trunk_roll_deg, r.max_trunk_pitch_deg, 1e3 * r.max_slip_m, 1e3 * r.min_cop_margin_m,
      r.sim_time_s, r.wall_time_s, r.sim_time_s / r.wall_time_s);
}

// Largest |roll| and |pitch| of the trunk in a time window [deg].
std::pair<double, double> inclination(const WalkResult& r, double t0, double t1) {
  double roll = 0, pitch = 0;
  for (const TraceRow& t : r.trace) {
    if (t.t < t0 || t.t > t1) continue;
    roll = std::max(roll, std::abs(t.trunk_roll_deg));
    pitch = std::max(pitch, std::abs(t.trunk_pitch_deg));
  }
  return {roll, pitch};
}

// The soles' friction coefficient (--friction): walking needs a tangential force of about a
// tenth of the normal one (the CoM's acceleration over g), so at 0.05 the stance sole slides
// and at 0.4 it holds as at the default 1.0.
TEST(PhysicsTest, FrictionCoefficientSetsTheSlip) {
  double slip[2] = {0, 0};
  const double mu[2] = {0.4, 0.05};
  for (int k = 0; k < 2; ++k) {
    PhysicsOptions o;
    o.set_friction(mu[k]);
    EXPECT_DOUBLE_EQ(o.dynamic_friction, 0.8 * mu[k]);
    const Simulated s = simulate("flat_walk.yaml", true, o);
    print(k == 0 ? "flat walk, friction 0.4" : "flat walk, friction 0.05", s.result);
    EXPECT_FALSE(s.result.fell) << s.result.fall_reason;
    slip[k] = s.result.max_slip_m;
  }
  EXPECT_LT(slip[0], 0.005);
  EXPECT_GT(slip[1], 0.02);
}

// The sensors (issue: the closed loop on the robot's own estimate), two ways each: the truth
// they are made from against the motion itself (the angular velocity against the change of the
// root's orientation, the velocity and acceleration against finite differences of the
// position), and the readings against the truth with the noise model's statistics.
TEST(SensorTest, ImuEncodersAndForcesMatchTheMotionAndTheNoiseModel) {
  PhysicsOptions o;
  o.sensors.enabled = true;
  const Simulated w = simulate("flat_walk.yaml", true, o);
  ASSERT_FALSE(w.result.fell);
  const std::vector<SensorSample>& m = w.result.sensors;
  const std::vector<BaseTruth>& t = w.result.truth;
  ASSERT_EQ(m.size(), w.result.trace.size());
  ASSERT_EQ(t.size(), m.size());
  const double dt = o.record_dt_s;
  double rot_err = 0, vel_err = 0, acc_err = 0, v_max = 0, w_max = 0;
  for (std::size_t k = 1; k + 1 < t.size(); ++k) {
    // Orientation: R(k+1) = R(k-1) exp(omega(k) 2 dt) to second order.
    const Eigen::Matrix3d R0 = t[k - 1].X_WB.linear(), R2 = t[k + 1].X_WB.linear();
    const Eigen::AngleAxisd d(R0.transpose() * R2);
    const Eigen::Vector3d omega_fd = d.angle() * d.axis() / (2 * dt);
    const Eigen::Vector3d omega_mid =
        t[k - 1].X_WB.linear().transpose() * (t[k].X_WB.linear() * t[k].omega_B);
    rot_err = std::max(rot_err, (omega_fd - omega_mid).norm());
    const Eigen::Vector3d v_fd =
        (t[k + 1].X_WB.translation() - t[k - 1].X_WB.translation()) / (2 * dt);
    vel_err = std::max(vel_err, (v_fd - t[k].v_WB).norm());
    v_max = std::max(v_max, t[k].v_WB.norm());
    w_max = std::max(w_max, t[k].omega_B.norm());
  }
  // Dead reckoning on the ideal IMU's means from the first true state: back to the true pose at
  // the end of the walk (the means are of the motion itself, not of 5 ms samples of it).
  Eigen::Matrix3d R = t[0].X_WB.linear();
  Eigen::Vector3d v = t[0].v_WB, p = t[0].X_WB.translation();
  for (std::size_t k = 1; k < t.size(); ++k) {
    const double h = t[k].t - t[k - 1].t;
    const Eigen::Vector3d turn = t[k].omega_mean_B * h;
    const Eigen::Matrix3d half =
        turn.norm() > 0 ? Eigen::AngleAxisd(0.5 * turn.norm(), turn.normalized()).toRotationMatrix()
                        : Eigen::Matrix3d::Identity();
    const Eigen::Vector3d v_next =
        v + h * (R * half * t[k].specific_force_mean_B - Eigen::Vector3d(0, 0, o.gravity));
    p += 0.5 * h * (v + v_next);
    v = v_next;
    R = R * half * half;
  }
  const double p_err = (p - t.back().X_WB.translation()).norm();
  const double r_err = Eigen::AngleAxisd(R.transpose() * t.back().X_WB.linear()).angle();
  acc_err = (v - t.back().v_WB).norm();
  std::printf(
      "truth vs finite differences: angular velocity %.4f rad/s (largest %.3f), velocity %.4f "
      "m/s (largest %.3f); ideal IMU dead reckoning over %.1f s, %.2f m: %.4f m, %.4f deg, "
      "%.4f m/s\n",
      rot_err, w_max, vel_err, v_max, t.back().t, t.back().X_WB.translation().x(), p_err,
      r_err * 180 / M_PI, acc_err);
  EXPECT_GT(v_max, 0.2);  // it walked
  EXPECT_LT(rot_err, 0.02 + 0.05 * w_max);
  EXPECT_LT(vel_err, 0.01 + 0.05 * v_max);
  EXPECT_LT(p_err, 0.01);
  EXPECT_LT(r_err, 1e-3);
  EXPECT_LT(acc_err, 1e-3);
  // Readings less truth less bias: zero-mean white noise of the stated density.
  const double rate = 1.0 / dt;
  Eigen::Vector3d g_sum = Eigen::Vector3d::Zero(), a_sum = Eigen::Vector3d::Zero();
  double g_sq = 0, a_sq = 0;
  double quant_err = 0, weight_err = 0;
  int standing = 0;
  const double weight = loco::RobotModel::load(loco::default_robot_path()).mass() * o.gravity;
  for (std::size_t k = 0; k < m.size(); ++k) {
    const Eigen::Vector3d g = m[k].gyro - t[k].omega_mean_B - t[k].gyro_bias;
    const Eigen::Vector3d a = m[k].accel - t[k].specific_force_mean_B - t[k].accel_bias;
    g_sum += g;
    a_sum += a;
    g_sq += g.squaredNorm();
    a_sq += a.squaredNorm();
    for (Eigen::Index j = 0; j < m[k].joints.size(); ++j) {
      const double c = m[k].joints[j] / o.sensors.encoder_resolution_rad;
      quant_err = std::max(quant_err, std::abs(c - std::round(c)));
    }
    if (m[k].t > 0.5 && m[k].t < 1.5) {  // standing before the first step (at 1.6 s)
      weight_err += std::abs(m[k].force_left_n + m[k].force_right_n - weight);
      ++standing;
    }
  }
  const double n = static_cast<double>(m.size());
  const double g_sigma = std::sqrt(g_sq / (3 * n)), a_sigma = std::sqrt(a_sq / (3 * n));
  std::printf(
      "gyro noise %.3e rad/s (model %.3e), accel noise %.3e m/s^2 (model %.3e), "
      "standing load error %.2f N\n",
      g_sigma, o.sensors.gyro_noise_density * std::sqrt(rate), a_sigma,
      o.sensors.accel_noise_density * std::sqrt(rate), weight_err / standing);
  EXPECT_NEAR(g_sigma / (o.sensors.gyro_noise_density * std::sqrt(rate)), 1.0, 0.05);
  EXPECT_NEAR(a_sigma / (o.sensors.accel_noise_density * std::sqrt(rate)), 1.0, 0.05);
  EXPECT_LT((g_sum / n).norm(), 5 * g_sigma / std::sqrt(n));
  EXPECT_LT((a_sum / n).norm(), 5 * a_sigma / std::sqrt(n));
  EXPECT_LT(quant_err, 1e-6);  // whole counts of the encoder
  ASSERT_GT(standing, 100);
  EXPECT_LT(weight_err / standing, 3.0);  // the force sensors' noise is 2 N each
  // The bias walks as its density says: the spread of its increments.
  double db_sq = 0;
  for (std::size_t k = 1; k < t.size(); ++k)
    db_sq += (t[k].gyro_bias - t[k - 1].gyro_bias).squaredNorm();
  EXPECT_NEAR(std::sqrt(db_sq / (3 * (n - 1))) / (o.sensors.gyro_random_walk * std::sqrt(dt)), 1.0,
              0.05);
  // Same seed, same readings; another seed, others.
  const Simulated again = simulate("flat_walk.yaml", true, o);
  EXPECT_EQ(again.result.sensors[500].gyro, m[500].gyro);
  o.sensors.seed = 2;
  const Simulated other = simulate("flat_walk.yaml", true, o);
  EXPECT_NE(other.result.sensors[500].gyro, m[500].gyro);
}

TEST(SensorTest, BadOptionsAreNamed) {
  PhysicsOptions o;
  o.sensors.gyro_noise_density = -1;
  o.sensors.force_noise_n = std::nan("");
  try {
    o.validate();
    FAIL() << "accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("gyro-noise-density = -1"), std::string::npos) << what;
    EXPECT_NE(what.find("force-noise"), std::string::npos) << what;
  }
}

TEST(PhysicsTest, ThreeMetreWalkThenStanding) {
  const Simulated on = simulate("flat_3m_walk.yaml", true, PhysicsOptions());
  print("3 m walk + 3 s standing, stabilizer on", on.result);
  EXPECT_FALSE(on.result.fell) << on.result.fall_reason;
  EXPECT_LT(on.result.max_trunk_tilt_deg, 5.0);
  EXPECT_LT(on.result.max_slip_m, 0.005);
  EXPECT_EQ(on.result.scene_contacts, 0);
  EXPECT_TRUE(on.result.saturated_joints.empty());  // no servo at its effort limit
  EXPECT_NEAR(on.result.sim_time_s, on.pattern.samples.back().t, 1e-9);
  EXPECT_NEAR(on.result.trace.back().base.x(), 3.0, 0.1);  // it went where the steps said
  PhysicsOptions off;
  off.stabilizer = false;
  const Simulated no = simulate("flat_3m_walk.yaml", true, off);
  print("3 m walk + 3 s standing, stabilizer off", no.result);
}

TEST(PhysicsTest, DuckingUnder1Point2Metres) {
  loco::RobotModel model = loco::RobotModel::load(loco::default_robot_path());
  const Simulated r = simulate("duck_deep_walk.yaml", true, PhysicsOptions());
  // The robot's height along the pattern: under 1.2 m for at least two steps' time.
  double below = 0, lowest = 1e9;
  for (std::size_t k = 0; k < r.pattern.samples.size(); k += 4) {
    const loco::PatternSample& s = r.pattern.samples[k];
    const double h = loco::silhouette(model, s.posture, 0.0).height;
    lowest = std::min(lowest, h);
    if (h < 1.2) below += 4 * r.pattern.dt;
  }
  std::printf("deep duck: lowest height %.3f m, under 1.2 m for %.2f s\n", lowest, below);
  print("deep duck, stabilizer on", r.result);
  EXPECT_GE(below, 2 * 0.95);
  EXPECT_FALSE(r.result.fell) << r.result.fall_reason;
}

TEST(PhysicsTest, Fig9ArmsWithAndWithoutCompensation) {
  // The paper's case with the stabilizer off: walk 3 m; from 3 s, the right arm forward and the
  // left arm leftward over 5 s.
  PhysicsOptions off;
  off.stabilizer = false;
  const Simulated with = simulate("arms_walk.yaml", true, off);
  const Simulated without = simulate("arms_walk.yaml", false, off);
  print("Fig. 9 with compensation, stabilizer off", with.result);
  print("Fig. 9 without compensation, stabilizer off", without.result);
  const auto iw = inclination(with.result, 3.0, 8.0), io = inclination(without.result, 3.0, 8.0);
  std::printf(
      "inclination while the arms move (3-8 s): roll %.2f / %.2f deg, pitch %.2f / %.2f deg (with "
      "/ without)\n",
      iw.first, io.first, iw.second, io.second);
  for (double t = 0; t <= 15; t += 1.0) {
    const auto a = inclination(with.result, t - 0.5, t + 0.5),
               b = inclination(without.result, t - 0.5, t + 0.5);
    std::printf("  t %4.1f s: roll %5.2f / %5.2f deg, pitch %5.2f / %5.2f deg\n", t, a.first,
                b.first, a.second, b.second);
  }
  // Compensation suppresses the inclination and keeps the robot up longer (or for good).
  EXPECT_LT(std::max(iw.first, iw.second), std::max(io.first, io.second));
  const double up_with = with.result.fell ? with.result.fall_time_s : 1e9;
  const double up_without = without.result.fell ? without.result.fall_time_s : 1e9;
  EXPECT_GT(up_with, up_without);
  EXPECT_GT(up_with, 8.0 + 2.0);  // standing well past the end of the arm motion
}

TEST(PhysicsTest, VerdictsHoldForTighterAccuracyAndHeavierOrLighterLinks) {
  for (const auto& [name, accuracy, mass] :
       {std::tuple<const char*, double, double>{"accuracy 1e-4", 1e-4, 1.0},
        {"masses +10 %", 1e-3, 1.1},
        {"masses -10 %", 1e-3, 0.9}}) {
    PhysicsOptions o;
    o.accuracy = accuracy;
    o.mass_scale = mass;
    const Simulated r = simulate("flat_3m_walk.yaml", true, o);
    print(name, r.result);
    EXPECT_FALSE(r.result.fell) << name << ": " << r.result.fall_reason;
    EXPECT_LT(r.result.max_trunk_tilt_deg, 5.0) << name;
    EXPECT_LT(r.result.max_slip_m, 0.005) << name;
    // The Fig. 9 verdict, stabilizer off: compensation keeps the robot up longer and leans less
    // while the arms move. (Whether the compensated robot stays up to the end is not robust:
    // with 10 % lighter links it falls at 9.3 s, still after the uncompensated one.)
    o.stabilizer = false;
    const Simulated with = simulate("arms_walk.yaml", true, o);
    const Simulated without = simulate("arms_walk.yaml", false, o);
    print((std::string(name) + ", Fig. 9 with compensation").c_str(), with.result);
    print((std::string(name) + ", Fig. 9 without compensation").c_str(), without.result);
    const double up_with = with.result.fell ? with.result.fall_time_s : 1e9;
    const double up_without = without.result.fell ? without.result.fall_time_s : 1e9;
    EXPECT_GT(up_with, up_without) << name;
    const auto iw = inclination(with.result, 3.0, 8.0), io = inclination(without.result, 3.0, 8.0);
    EXPECT_LT(std::max(iw.first, iw.second), std::max(io.first, io.second)) << name;
  }
}

TEST(PhysicsTest, TouchesOfSceneBodiesAreCounted) {
  Scene scene;
  scene.boxes.push_back({Eigen::Vector3d(0.55, -0.3, 0.9),
                         Eigen::Vector3d(0.75, 0.3, 1.0)});  // a bar across the chest
  PhysicsOptions o;
  const Simulated r = simulate("flat_walk.yaml", true, o, scene);
  print("walk into a bar", r.result);
  EXPECT_GT(r.result.scene_contacts, 0);
  EXPECT_FALSE(r.result.scene_contact_links.empty());
  const loco::RobotModel model = loco::RobotModel::load(loco::default_robot_path());
  PhysicsOptions bad;
  bad.accuracy = 0;
  EXPECT_THROW(WalkSimulator(model, Scene(), bad), InputError);
  bad = PhysicsOptions();
  bad.fixed_step_s = 0.0003;  // does not divide the 5 ms records
  EXPECT_THROW(WalkSimulator(model, Scene(), bad), InputError);
}

// The clearance to a box beside the path, two ways: FCL on the simulated links every 5 ms, and
// the planned postures' silhouettes (their left extent) while the robot is alongside the box.
TEST(PhysicsTest, ClearanceToABoxBesideThePath) {
  Scene scene;
  const Box box{Eigen::Vector3d(0.3, 0.55, 0.0), Eigen::Vector3d(0.9, 0.8, 1.6)};
  scene.boxes.push_back(box);
  const Simulated r = simulate("flat_walk.yaml", true, PhysicsOptions(), scene);
  print("walk beside a box", r.result);
  loco::RobotModel model = loco::RobotModel::load(loco::default_robot_path());
  double planned = 1e9;
  for (const loco::PatternSample& s : r.pattern.samples) {
    const loco::Silhouette sil = loco::silhouette(model, s.posture, 0.0);
    const Eigen::Vector3d base = s.posture.X_WB.translation();
    if (base.x() + sil.front < box.min.x() || base.x() + sil.back > box.max.x()) continue;
    planned = std::min(planned, box.min.y() - (base.y() + sil.left));
  }
  std::printf("clearance to the box: simulated %.4f m, planned silhouettes %.4f m\n",
              r.result.min_clearance_m, planned);
  EXPECT_EQ(r.result.scene_contacts, 0);
  EXPECT_GT(planned, 0.05);
  EXPECT_NEAR(r.result.min_clearance_m, planned, 0.015);
}

// The smallest CoP margin over the samples from t0 on with a sole loaded.
double settled_cop_margin(const WalkResult& r, double t0) {
  double m = 1;
  for (const TraceRow& t : r.trace)
    if (t.t >= t0 && t.normal_force_left + t.normal_force_right > 10)
      m = std::min(m, t.cop_margin_m);
  return m;
}

TEST(PhysicsTest, Jvrc1StandsInHalfSitting) {
  const std::string path = std::string(GRIDWALK_SHARED_DIR) + "/datasets/jvrc1/urdf/jvrc1.urdf";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not found (../shared is absent)";
  loco::RobotModel model = loco::RobotModel::load(path);
  // Half-sitting (REFERENCES.md) with the soles (JVRC-1's contact surfaces: +-0.10 x +-0.04 m
  // around (0.030, -+0.001, -0.108) in the ankle frame) on the floor.
  loco::Posture p = model.zero_posture();
  for (const auto& [name, v] : std::map<std::string, double>{{"R_HIP_P", -0.38},
                                                             {"L_HIP_P", -0.38},
                                                             {"R_KNEE", 0.72},
                                                             {"L_KNEE", 0.72},
                                                             {"R_ANKLE_P", -0.33},
                                                             {"L_ANKLE_P", -0.33},
                                                             {"WAIST_P", 0.13}}) {
    p.q[model.require_joint(name)] = v;
  }
  const loco::RobotState at(model, p);
  const double sole_z =
      (at.link_pose(model.require_link("R_ANKLE_P_S")) * Eigen::Vector3d(0.030, -0.001, -0.108))
          .z();
  p.X_WB.translation().z() -= sole_z;
  loco::Pattern standing;
  for (int k = 0; k <= 400; ++k) {  // 2 s
    loco::PatternSample s;
    s.t = k * standing.dt;
    s.posture = p;
    standing.samples.push_back(s);
  }
  PhysicsOptions o;
  o.left_foot = "L_ANKLE_P_S";
  o.right_foot = "R_ANKLE_P_S";
  o.left_sole_center = Eigen::Vector3d(0.030, 0.001, -0.098);
  o.right_sole_center = Eigen::Vector3d(0.030, -0.001, -0.098);
  o.sole_half_size = Eigen::Vector3d(0.10, 0.04, 0.01);
  o.contact_stiffness = 1e6;  // datasets/robots/jvrc1.yaml's soles.stiffness
  WalkSimulator sim(model, Scene(), o);
  const WalkResult r = sim.run(standing);
  print("JVRC-1 standing in half-sitting, stabilizer on", r);
  EXPECT_FALSE(r.fell) << r.fall_reason;
  EXPECT_LT(r.max_trunk_tilt_deg, 2.0);
  EXPECT_LT(r.max_slip_m, 0.002);
  // It stands on its soles: the measured load is its weight.
  const TraceRow& last = r.trace.back();
  // Once settled (the last second), the CoP stays well inside the soles.
  double settled_margin = 1;
  for (const TraceRow& t : r.trace)
    if (t.t >= 1.0) settled_margin = std::min(settled_margin, t.cop_margin_m);
  std::printf("JVRC-1 settled CoP margin %.1f mm\n", 1e3 * settled_margin);
  EXPECT_GT(settled_margin, 0.02);
  EXPECT_NEAR(last.normal_force_left + last.normal_force_right, model.mass() * 9.81,
              0.02 * model.mass() * 9.81);
}

// JVRC-1 through its configuration (datasets/robots/jvrc1.yaml): the generator's numerical
// legs, the physics' feet, gains and sole bricks from it. Its flat walk (the mass point at
// 0.82 m) walks 2 m without falling; at the project robot's 0.73 m the knees pass the URDF's
// 100 N m and it falls in the second step.
// The fixed step's servo iteration (semi-explicit Euler of m x'' = -kp x - kd x'): for one joint
// the roots of z^2 - (2 - a - b) z + (1 - a) = 0, a = h kd / m, b = h^2 kp / m, in closed form
// against the eigenvalues. Three light joints, each stable alone at the caps (h kd / m = 0.83),
// are unstable coupled as a hand's fingers are; their gains are lowered until the step is
// stable, and uncoupled joints are left as they are.
TEST(ServoGainsTest, CoupledLightJointsAreLoweredUntilTheFixedStepIsStable) {
  const double h = 1.0 / 2400, m = 4e-4;
  const double kd = 0.83 * m / h, kp = m * 1000.0 * 1000.0;
  const double a = h * kd / m, b = h * h * kp / m;
  const double p = 2 - a - b, q = 1 - a, disc = p * p - 4 * q;
  const double closed = disc >= 0 ? std::max(std::abs(0.5 * (p + std::sqrt(disc))),
                                             std::abs(0.5 * (p - std::sqrt(disc))))
                                  : std::sqrt(q);
  const Eigen::MatrixXd one = Eigen::MatrixXd::Constant(1, 1, 1 / m);
  EXPECT_NEAR(detail::servo_step_radius(one, h, {kp}, {kd}), closed, 1e-12);
  EXPECT_LT(closed, 1.0);
  // Coupled: M^-1 with the same diagonal and off-diagonal terms 0.9 of it.
  Eigen::MatrixXd Minv = Eigen::MatrixXd::Constant(3, 3, 0.9 / m);
  Minv.diagonal().setConstant(1 / m);
  std::vector<double> kps = {kp, kp, kp}, kds = {kd, kd, kd};
  const double before = detail::servo_step_radius(Minv, h, kps, kds);
  EXPECT_GT(before, 1.1);
  const int rounds = detail::stabilize_servo_gains(Minv, h, &kps, &kds);
  const double after = detail::servo_step_radius(Minv, h, kps, kds);
  std::printf("  coupled: radius %.3f -> %.6f in %d rounds, kd %.3f -> %.3f\n", before, after,
              rounds, kd, kds[0]);
  EXPECT_GT(rounds, 0);
  EXPECT_LE(after, 1 + 1e-9);
  for (int j = 0; j < 3; ++j) {  // lowered by 0.8 a round
    EXPECT_NEAR(kds[static_cast<std::size_t>(j)], kd * std::pow(0.8, rounds), 1e-9 * kd);
    EXPECT_NEAR(kps[static_cast<std::size_t>(j)], kp * std::pow(0.8, rounds), 1e-9 * kp);
  }
  // Uncoupled: stable, unchanged.
  Eigen::MatrixXd diag = Eigen::MatrixXd::Zero(2, 2);
  diag.diagonal().setConstant(1 / m);
  std::vector<double> kp2 = {kp, kp}, kd2 = {kd, kd};
  EXPECT_EQ(detail::stabilize_servo_gains(diag, h, &kp2, &kd2), 0);
  EXPECT_EQ(kd2[0], kd);
  EXPECT_EQ(kp2[1], kp);
}

TEST(PhysicsTest, Jvrc1WalksThroughItsConfiguration) {
  // The configuration's built-in servo gains are the physics' defaults.
  const loco::RobotConfig d = loco::RobotConfig::defaults();
  const PhysicsOptions p0;
  EXPECT_EQ(d.kp_leg, p0.kp_leg);
  EXPECT_EQ(d.kd_leg, p0.kd_leg);
  EXPECT_EQ(d.kp_body, p0.kp_body);
  EXPECT_EQ(d.kd_body, p0.kd_body);
  EXPECT_EQ(d.stabilizer_gain, p0.stabilizer_gain);
  EXPECT_EQ(d.stabilizer_damping, p0.stabilizer_damping);
  const std::string path = std::string(GRIDWALK_SHARED_DIR) + "/datasets/jvrc1/urdf/jvrc1.urdf";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not found (../shared is absent)";
  loco::RobotModel model = loco::RobotModel::load(path);
  const loco::RobotConfig c =
      loco::RobotConfig::load(std::string(GRIDWALK_SOURCE_DIR) + "/datasets/robots/jvrc1.yaml");
  c.check(model);
  loco::PatternOptions po;
  c.apply(&po, model);  // H of the view control: its height, 1.65 m
  EXPECT_NEAR(po.standard_height_m, 1.65, 1e-12);
  PhysicsOptions o;
  apply_robot_config(c, model, &o);
  EXPECT_EQ(o.left_foot, "L_ANKLE_P_S");
  const std::string walks = std::string(GRIDWALK_SOURCE_DIR) + "/datasets/walks/";
  // Ducking: the duck walk goes as low as the step planner's lowest posture for JVRC-1 (its
  // knees' effort limit bounds it).
  {
    loco::PatternGenerator g(model, po);
    loco::PlannerOptions q;
    c.apply(&q);
    const loco::StepPlanner planner(g, q);
    const loco::WalkPlan duck = loco::load_walk_plan(walks + "jvrc1_duck_walk.yaml");
    double lowest = 1e9;
    for (const loco::StepSpec& st : duck.steps)
      if (st.waist_height > 0) lowest = std::min(lowest, st.waist_height);
    EXPECT_NEAR(lowest, g.standard_waist_height() - planner.waist_drop(), 0.005);
  }
  for (const char* file : {"jvrc1_flat_walk.yaml", "jvrc1_duck_walk.yaml", "flat_walk.yaml"}) {
    loco::PatternGenerator g(model, po);
    const loco::Pattern pattern = g.generate(loco::load_walk_plan(walks + file));
    WalkSimulator sim(model, Scene(), o);
    const WalkResult r = sim.run(pattern);
    print(file, r);
    double knee = 0;
    for (const auto& [name, share] : r.saturated_joints)
      if (name.find("KNEE") != std::string::npos) knee = std::max(knee, share);
    std::printf("  knees at their effort limit %.2f %% of the time\n", 100 * knee);
    // The pattern's support polygon is the physics' contact brick.
    EXPECT_EQ(g.sole().x_min, r.sole.x_min);
    EXPECT_EQ(g.sole().x_max, r.sole.x_max);
    EXPECT_EQ(g.sole().y_min, r.sole.y_min);
    EXPECT_EQ(g.sole().y_max, r.sole.y_max);
    // Every joint holds its pattern: the wrists (a chain of light joints with the fingers) once
    // chattered at the fixed step, their servos at the effort limit every other step, and swung
    // 0.45 rad each way as if unservoed.
    double wrist = 0;
    for (const char* j : {"L_WRIST_R", "R_WRIST_R", "L_WRIST_Y", "R_WRIST_Y", "L_ELBOW_Y"}) {
      const int k = model.require_joint(j);
      for (std::size_t i = 0; i < r.sensors.size(); ++i)
        wrist = std::max(wrist,
                         std::abs(r.sensors[i].joints[k] - pattern.samples.front().posture.q[k]));
    }
    std::printf("  the wrists %.4f rad from their posture at most\n", wrist);
    EXPECT_LT(wrist, 0.01);
    // The CoP's margin once the drop onto the stiff soles has settled (it rocks them heel to toe
    // for about 0.3 s).
    const double margin = settled_cop_margin(r, 0.5);
    std::printf("  CoP margin from 0.5 s on %.1f mm\n", 1e3 * margin);
    if (std::string(file) == "jvrc1_flat_walk.yaml") {
      EXPECT_FALSE(r.fell) << r.fall_reason;
      EXPECT_LT(r.max_trunk_tilt_deg, 2.0);  // 0.6 deg
      EXPECT_LT(r.max_slip_m, 0.005);        // 1.1 mm
      EXPECT_GT(margin, 0.005);              // 9.9 mm
      EXPECT_GT(r.trace.back().base.x(), 1.8);
      EXPECT_LT(knee, 0.005);
    } else if (std::string(file) == "jvrc1_duck_walk.yaml") {
      EXPECT_FALSE(r.fell) << r.fall_reason;
      EXPECT_LT(r.max_trunk_tilt_deg, 2.0);  // 0.6 deg
      EXPECT_LT(r.max_slip_m, 0.005);        // 1.2 mm
      EXPECT_GT(margin, 0.005);              // 10.7 mm
      EXPECT_GT(r.trace.back().base.x(), 1.1);
      EXPECT_LT(knee, 0.005);
    } else {
      EXPECT_TRUE(r.fell);
      EXPECT_GT(knee, 0.01);
    }
  }
}

// Soles too soft for the robot's weight: standing on one, the corners' springs (each half the
// material's stiffness k) hold 4 (k/2) h^2 against the tipping, h the brick's half width, and the
// weight tips it with m g z. JVRC-1's 0.08 m wide soles at the default 1e5 N/m hold 320 N m/rad
// of about 500: the physics names it (exit 2 in the CLI) and the minimum. At 2e5 N/m (640 N m/rad,
// past the check) it still rocks over the soles' edges and falls stepping sideways as the
// planner has it; at its configuration's 1e6 N/m it walks the same steps upright.
TEST(PhysicsTest, SolesTooSoftForTheWeightAreNamedAndRockTheRobotOver) {
  const std::string path = std::string(GRIDWALK_SHARED_DIR) + "/datasets/jvrc1/urdf/jvrc1.urdf";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not found (../shared is absent)";
  loco::RobotModel model = loco::RobotModel::load(path);
  const loco::RobotConfig c =
      loco::RobotConfig::load(std::string(GRIDWALK_SOURCE_DIR) + "/datasets/robots/jvrc1.yaml");
  EXPECT_EQ(c.sole_stiffness_n_per_m, 1e6);
  loco::PatternOptions po;
  c.apply(&po, model);
  loco::PatternGenerator g(model, po);
  const loco::Pattern side = g.generate(loco::load_walk_plan(
      std::string(GRIDWALK_SOURCE_DIR) + "/datasets/walks/jvrc1_side_walk.yaml"));
  // The tipping, from the kinematic model (the physics takes it from Simbody's).
  const loco::RobotState at(model, side.samples.front().posture);
  const double tip = model.mass() * 9.81 * at.com().z();
  EXPECT_NEAR(tip, 502, 5);
  PhysicsOptions o;
  apply_robot_config(c, model, &o);
  EXPECT_EQ(o.contact_stiffness, 1e6);
  o.contact_stiffness = 1e5;
  std::string e;
  try {
    WalkSimulator(model, Scene(), o).run(side);
  } catch (const InputError& x) {
    e = x.what();
  }
  std::printf("  %s\n", e.c_str());
  EXPECT_NE(e.find("stiffness 100000 N/m"), std::string::npos) << e;
  const std::string less = "with 320 N m/rad, less than the ";
  const std::size_t at_tip = e.find(less);
  ASSERT_NE(at_tip, std::string::npos) << e;
  EXPECT_NEAR(std::stod(e.substr(at_tip + less.size())), tip, 1.0) << e;
  EXPECT_NE(e.find("at least 160000 N/m (the robot configuration's soles.stiffness)"),
            std::string::npos)
      << e;
  // The project's robot at the default: its 0.14 m wide soles hold 980 N m/rad, over twice its
  // weight's tipping.
  {
    loco::RobotModel gw = loco::RobotModel::load(std::string(GRIDWALK_SOURCE_DIR) +
                                                 "/datasets/robot/gridwalker.urdf");
    loco::PatternGenerator gg(gw, loco::PatternOptions());
    const loco::RobotState s(gw, gg.standard_posture());
    const double gw_tip = gw.mass() * 9.81 * s.com().z();
    const double hold = 4 * 0.5 * PhysicsOptions().contact_stiffness * 0.07 * 0.07;
    std::printf("  the project's robot: the soles hold %.0f N m/rad, its weight tips it with %.0f\n",
                hold, gw_tip);
    EXPECT_GT(hold, 2 * gw_tip);
  }
  // Past the check but soft: rocks over and falls. The configuration's: upright.
  for (const double k : {2e5, 1e6}) {
    o.contact_stiffness = k;
    const WalkResult r = WalkSimulator(model, Scene(), o).run(side);
    print(k < 1e6 ? "side walk, soles 2e5 N/m" : "side walk, soles 1e6 N/m", r);
    const double margin = settled_cop_margin(r, 0.5);
    if (k < 1e6) {
      EXPECT_TRUE(r.fell);
      EXPECT_LT(r.fall_time_s, 8.0);  // 5.5 s: the fifth step
      continue;
    }
    std::printf("  CoP margin from 0.5 s on %.1f mm, base y at the end %.3f m\n", 1e3 * margin,
                r.trace.back().base.y());
    EXPECT_FALSE(r.fell) << r.fall_reason;
    EXPECT_LT(r.max_trunk_tilt_deg, 2.0);  // 0.6 deg
    EXPECT_LT(r.max_slip_m, 0.005);        // 1.3 mm
    EXPECT_GT(margin, 0.005);              // 9.9 mm
    EXPECT_NEAR(r.trace.back().base.y(), -0.53, 0.03);  // the soles' middle 0.56 m right
  }
}

}  // namespace
}  // namespace gridwalk::sim
