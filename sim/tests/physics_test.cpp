// The generated walks in Simbody physics (issue: sim part 1). Each case prints its figures.
#include "gridwalk/sim/physics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/silhouette.hpp"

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
  model.set_posture(p);
  const double sole_z =
      (model.link_pose(model.require_link("R_ANKLE_P_S")) * Eigen::Vector3d(0.030, -0.001, -0.108))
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

}  // namespace
}  // namespace gridwalk::sim
