#include "gridwalk/sim/physics.hpp"

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <Eigen/Eigenvalues>

#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/loco/simbody_robot.hpp"

namespace gridwalk::sim {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

void SensorOptions::validate() const {
  FieldErrors e;
  auto non_negative = [&](const char* name, double v) {
    if (!(v >= 0) || !std::isfinite(v)) e.add(name, format_number(v), ">= 0");
  };
  non_negative("sensors gyro-noise-density", gyro_noise_density);
  non_negative("sensors gyro-random-walk", gyro_random_walk);
  non_negative("sensors gyro-bias-initial", gyro_bias_initial);
  non_negative("sensors accel-noise-density", accel_noise_density);
  non_negative("sensors accel-random-walk", accel_random_walk);
  non_negative("sensors accel-bias-initial", accel_bias_initial);
  non_negative("sensors encoder-resolution", encoder_resolution_rad);
  non_negative("sensors force-noise", force_noise_n);
  e.throw_if_any("bad sensor options");
}

void PhysicsOptions::validate() const {
  sensors.validate();
  FieldErrors e;
  if (scheme != "fixed-step" && scheme != "simbody")
    e.add("scheme", scheme, "fixed-step or simbody");
  if (!(fixed_step_s >= 1e-5 && fixed_step_s <= 2e-3))
    e.add("step", format_number(fixed_step_s), "1e-5 to 0.002 s");
  else if (std::abs(std::remainder(record_dt_s, fixed_step_s)) > 1e-9 * record_dt_s)
    e.add("step", format_number(fixed_step_s),
          "a divisor of the record interval " + format_number(record_dt_s) + " s");
  if (!(accuracy > 0 && accuracy < 1)) e.add("accuracy", format_number(accuracy), "0 to 1");
  if (integrator != "semi-explicit-euler2" && integrator != "runge-kutta-merson" &&
      integrator != "cpodes") {
    e.add("integrator", integrator, "semi-explicit-euler2, runge-kutta-merson or cpodes");
  }
  if (!(max_step_s > 0 && max_step_s <= 0.01))
    e.add("max-step", format_number(max_step_s), "0 to 0.01 s");
  if (!(record_dt_s >= max_step_s && record_dt_s <= 0.1))
    e.add("record-dt", format_number(record_dt_s), "max step to 0.1 s");
  if (!(posture_dt_s >= 0 && posture_dt_s <= 10) ||
      (posture_dt_s > 0 &&
       (posture_dt_s < record_dt_s || std::abs(std::remainder(posture_dt_s, record_dt_s)) > 1e-9)))
    e.add("posture-dt", format_number(posture_dt_s), "0 or a multiple of record-dt up to 10 s");
  if (!(mass_scale > 0.1 && mass_scale < 10))
    e.add("mass-scale", format_number(mass_scale), "0.1 to 10");
  if (!(contact_stiffness > 0)) e.add("contact-stiffness", format_number(contact_stiffness), "> 0");
  if (!(contact_dissipation >= 0))
    e.add("contact-dissipation", format_number(contact_dissipation), ">= 0");
  if (!(static_friction >= dynamic_friction && dynamic_friction > 0) ||
      !std::isfinite(static_friction)) {
    e.add("friction", format_number(static_friction) + "/" + format_number(dynamic_friction),
          "static >= dynamic > 0, finite");
  }
  if (!(transition_velocity > 0))
    e.add("transition-velocity", format_number(transition_velocity), "> 0");
  if (!(kp_leg > 0 && kd_leg >= 0 && kp_body > 0 && kd_body >= 0))
    e.add("gains", "non-positive", "kp > 0, kd >= 0");
  if (!(servo_bandwidth_max > 0))
    e.add("servo-bandwidth", format_number(servo_bandwidth_max), "> 0");
  if (!(servo_time_constant_min_s > 0))
    e.add("servo-time-constant", format_number(servo_time_constant_min_s), "> 0");
  if (!(extra_stand_s >= 0)) e.add("extra-stand", format_number(extra_stand_s), ">= 0");
  if (!(friction_stiffness > 0) || !std::isfinite(friction_stiffness))
    e.add("friction-stiffness", format_number(friction_stiffness), "> 0 N/m");
  if (!(friction_damping >= 0) || !std::isfinite(friction_damping))
    e.add("friction-damping", format_number(friction_damping), ">= 0 N s/m");
  if (!(load_threshold_n >= 0)) e.add("load-threshold", format_number(load_threshold_n), ">= 0 N");
  if (!(stance_load_fraction >= 0 && stance_load_fraction < 1))
    e.add("stance-load-fraction", format_number(stance_load_fraction), "0 to 1");
  if (!(floor_touch_m >= 0 && floor_touch_m < 0.1))
    e.add("floor-touch", format_number(floor_touch_m), "0 to 0.1 m");
  if (!(fall_tilt_deg > 0 && fall_tilt_deg < 90))
    e.add("fall-tilt", format_number(fall_tilt_deg), "0 to 90 deg");
  if (!(fall_height_fraction > 0 && fall_height_fraction < 1))
    e.add("fall-height-fraction", format_number(fall_height_fraction), "0 to 1");
  if (!(gravity > 0 && gravity < 100)) e.add("gravity", format_number(gravity), "0 to 100 m/s^2");
  e.throw_if_any("bad physics options");
}

namespace {
class Servo;
class SoleContact;
}  // namespace

struct WalkSimulator::Impl {
  PhysicsOptions o;
  Scene scene;
  std::vector<Box> solids;
  loco::RobotDescription d;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  // The simbody scheme's contact (absent in the fixed-step scheme).
  std::unique_ptr<SimTK::ContactTrackerSubsystem> tracker;
  std::unique_ptr<SimTK::CompliantContactSubsystem> contact;
  loco::SimbodyRobot robot;
  int root = 0, left_foot = -1, right_foot = -1;
  // The stabilizer's joints: per foot the ankle pitch and roll, with the sign of their axis.
  int left_ankle_p = -1, left_ankle_r = -1, right_ankle_p = -1, right_ankle_r = -1;
  double left_sign_p = 1, left_sign_r = 1, right_sign_p = 1, right_sign_r = 1;
  // The sole bricks: in their foot link (centre and axes), half sizes; the sole frames at their
  // bottom faces.
  SimTK::Transform X_FB[2];
  SimTK::Vec3 half[2];
  Eigen::Isometry3d X_FS[2];
  std::vector<bool> is_leg;
  std::vector<double> kp, kd;  // per joint, set at the start of a run
  loco::SoleShape sole;
  const loco::Pattern* pattern = nullptr;
  std::vector<std::unique_ptr<fcl::CollisionGeometryd>> scene_shapes;
  std::vector<std::unique_ptr<fcl::Boxd>> link_shapes;  // one per collision box, made once
  SimTK::Force::Custom servo;
  int base_q_index = 0;               // the free base's quaternion in q
  std::vector<int> joint_q, joint_u;  // every joint's q and u index
  Servo* servo_impl = nullptr;
  SoleContact* sole_contact = nullptr;  // the fixed-step scheme's contact

  // A run under way (start() to finish()).
  struct Run {
    // The simbody scheme:
    std::unique_ptr<SimTK::Integrator> integrator;
    std::unique_ptr<SimTK::TimeStepper> stepper;
    // The fixed-step scheme: the state, its step count, the record interval in steps.
    SimTK::State state;
    long step = 0;
    long steps_per_record = 1;
    SimTK::Vector u, qdot;
    WalkResult r;
    Eigen::Vector2d stance_start[2] = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
    bool in_stance[2] = {false, false};
    std::vector<bool> scene_link_seen;
    double wall_spent = 0;
    int next_record = 0;
    long measured = 0, evaluations = 0;
    std::vector<long> saturated;
    // The sensors' noise and their biases now.
    std::mt19937_64 noise;
    Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero(), accel_bias = Eigen::Vector3d::Zero();
    SimTK::Vector_<SimTK::SpatialVec> body_forces;
    SimTK::Vector_<SimTK::Vec3> particle_forces;
    SimTK::Vector mobility_forces;
    bool done = false;  // fell, or the integration failed
  };
  std::unique_ptr<Run> run;

  bool fixed() const { return o.scheme == "fixed-step"; }
  /// @throws InputError when the soles' contact cannot hold the robot standing on one of them
  /// (at the state's posture) from tipping over its edge.
  void check_sole_stiffness(const SimTK::State& state) const;
  const SimTK::State& state() const { return fixed() ? run->state : run->integrator->getState(); }

  // The measurements of a state, in parts; measure() returns false when the robot fell.
  bool measure(const SimTK::State& s, bool record);
  void measure_attitude(const SimTK::State& s, TraceRow* row, double* tilt) const;
  void measure_loads(const SimTK::State& s, TraceRow* row, Eigen::Vector3d* force,
                     Eigen::Vector3d* moment) const;
  void measure_cop(const Eigen::Isometry3d soles[2], const Eigen::Vector3d& force,
                   const Eigen::Vector3d& moment, TraceRow* row);
  void measure_slip(const SimTK::State& s, const Eigen::Isometry3d soles[2], TraceRow* row);
  void measure_touches(const SimTK::State& s, bool record, TraceRow* row);
  void measure_saturation(const SimTK::State& s);
  // The sensors and the truth (with options().sensors.enabled), at a trace row.
  void measure_sensors(const SimTK::State& s, const TraceRow& row,
                       const Eigen::Isometry3d soles[2]);
  std::string fall_verdict(const TraceRow& row, double tilt) const;

  // The constructor's parts: the feet, the legs' joints and the ankles the stabilizer turns;
  // the sole bricks; the soles' contact with the floor.
  void find_legs(const std::string& urdf_path);
  void set_soles(const std::string& urdf_path);
  void add_floor_contact();
  // start()'s parts: the servo gains at the first posture; the run's integrator or fixed-step
  // state.
  void set_servo_gains(const SimTK::State& state);
  void start_integration(const SimTK::State& state);

  // The fixed-step scheme: forces at the current state, then one semi-explicit Euler step.
  void realize_forces();
  void euler_step();

  // The reference at time t: joint positions and rates, the planned root yaw, the support.
  void reference(double t, Eigen::VectorXd* q, Eigen::VectorXd* qd, double* yaw,
                 loco::Support* support) const {
    const std::vector<loco::PatternSample>& s = pattern->samples;
    const double dt = pattern->dt;
    const double f = std::max(0.0, t / dt);
    std::size_t k = static_cast<std::size_t>(std::floor(f));
    if (k + 1 >= s.size()) {
      *q = s.back().posture.q;
      qd->setZero(q->size());
      k = s.size() - 1;
    } else {
      const double a = f - static_cast<double>(k);
      *q = s[k].posture.q + a * (s[k + 1].posture.q - s[k].posture.q);
      *qd = (s[k + 1].posture.q - s[k].posture.q) / dt;
    }
    const Eigen::Matrix3d R = s[k].posture.X_WB.linear();
    *yaw = std::atan2(R(1, 0), R(0, 0));
    *support = s[k].support;
  }
};

namespace detail {
namespace {

Eigen::MatrixXd servo_step_matrix(const Eigen::MatrixXd& Minv, double h,
                                  const std::vector<double>& kp, const std::vector<double>& kd) {
  const Eigen::Index n = Minv.rows();
  Eigen::MatrixXd A(n, n), B(n, n);  // h M^-1 Kp, h M^-1 Kd
  for (Eigen::Index c = 0; c < n; ++c) {
    A.col(c) = h * kp[static_cast<std::size_t>(c)] * Minv.col(c);
    B.col(c) = h * kd[static_cast<std::size_t>(c)] * Minv.col(c);
  }
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd T(2 * n, 2 * n);  // (x, u) -> (x+, u+)
  T.topLeftCorner(n, n) = I - h * A;
  T.topRightCorner(n, n) = h * (I - B);
  T.bottomLeftCorner(n, n) = -A;
  T.bottomRightCorner(n, n) = I - B;
  return T;
}

}  // namespace

double servo_step_radius(const Eigen::MatrixXd& Minv, double h, const std::vector<double>& kp,
                         const std::vector<double>& kd) {
  const Eigen::EigenSolver<Eigen::MatrixXd> es(servo_step_matrix(Minv, h, kp, kd), false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

int stabilize_servo_gains(const Eigen::MatrixXd& Minv, double h, std::vector<double>* kp,
                          std::vector<double>* kd) {
  const Eigen::Index n = Minv.rows();
  for (int round = 0; round < 50; ++round) {
    const Eigen::EigenSolver<Eigen::MatrixXd> es(servo_step_matrix(Minv, h, *kp, *kd), true);
    Eigen::Index worst;
    const double radius = es.eigenvalues().cwiseAbs().maxCoeff(&worst);
    if (radius <= 1 + 1e-9) return round;
    // The mode's joint rates: the joints it moves by at least a third of the most.
    const Eigen::VectorXd moved = es.eigenvectors().col(worst).tail(n).cwiseAbs();
    const double most = moved.maxCoeff();
    for (Eigen::Index j = 0; j < n; ++j) {
      if (moved[j] < most / 3) continue;
      (*kp)[static_cast<std::size_t>(j)] *= 0.8;
      (*kd)[static_cast<std::size_t>(j)] *= 0.8;
    }
  }
  return 50;
}

}  // namespace detail

namespace {

// PD servos on every joint, with the stabilizer on the stance ankles. The torques of the last
// evaluation and which of them sat at the effort limit are kept for the measurements.
class Servo : public SimTK::Force::Custom::Implementation {
 public:
  explicit Servo(const WalkSimulator::Impl* m) : m_(m) {}
  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>&,
                 SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector& mobility) const override {
    const WalkSimulator::Impl& m = *m_;
    double yaw;
    loco::Support support;
    m.reference(s.getTime(), &q_, &qd_, &yaw, &support);  // into buffers kept between calls
    if (m.o.stabilizer) {
      // Tilt of the root in the planned heading frame, and its rate.
      const SimTK::Rotation R = m.robot.base.getBodyRotation(s);
      const SimTK::Rotation Ryaw(yaw, SimTK::ZAxis);
      const SimTK::Mat33 E = (~Ryaw * R).asMat33();
      const double roll = std::atan2(E(2, 1), E(2, 2)), pitch = std::atan2(-E(2, 0), E(2, 2));
      const SimTK::Vec3 w = ~Ryaw * m.robot.base.getBodyAngularVelocity(s);
      const double dp = m.o.stabilizer_gain * pitch + m.o.stabilizer_damping * w[1];
      const double dr = m.o.stabilizer_gain * roll + m.o.stabilizer_damping * w[0];
      if (support != loco::Support::kRight) {
        if (m.left_ankle_p >= 0) q_[m.left_ankle_p] += m.left_sign_p * dp;
        if (m.left_ankle_r >= 0) q_[m.left_ankle_r] += m.left_sign_r * dr;
      }
      if (support != loco::Support::kLeft) {
        if (m.right_ankle_p >= 0) q_[m.right_ankle_p] += m.right_sign_p * dp;
        if (m.right_ankle_r >= 0) q_[m.right_ankle_r] += m.right_sign_r * dr;
      }
    }
    saturated_.resize(m.robot.joint.size());
    const double* q = s.getQ().getContiguousScalarData();
    const double* u = s.getU().getContiguousScalarData();
    double* out = mobility.updContiguousScalarData();
    for (std::size_t j = 0; j < m.robot.joint.size(); ++j) {
      double tau = m.kp[j] * (q_[j] - q[m.joint_q[j]]) + m.kd[j] * (qd_[j] - u[m.joint_u[j]]);
      const double limit = m.d.joints[j].effort;
      saturated_[j] = limit > 0 && std::abs(tau) >= limit;
      if (limit > 0) tau = std::clamp(tau, -limit, limit);
      out[m.joint_u[j]] += tau;  // as applyOneMobilityForce (one mobility a joint)
    }
  }
  SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }
  /// Per joint: at its effort limit in the last evaluation.
  const std::vector<char>& saturated() const { return saturated_; }

 private:
  const WalkSimulator::Impl* m_;
  mutable Eigen::VectorXd q_, qd_;
  mutable std::vector<char> saturated_;
};

// The fixed-step scheme's sole contact: at each corner of the sole bricks below the floor, a
// normal force k d (1 + c d') (d the penetration, d' its rate; never pulling) and a tangential
// spring-damper to the corner's anchor, set where it touched down; where the spring would pass
// mu_s times the normal force the corner slides: its anchor follows to mu_d times the normal
// force. Evaluated once a step (at the step's start), the anchors move only here, and the update
// is idempotent: a second evaluation of the same state gives the same forces.
class SoleContact : public SimTK::Force::Custom::Implementation {
 public:
  SoleContact(const WalkSimulator::Impl* m, const SimTK::MobilizedBody feet[2])
      : m_(m), k_(0.5 * m->o.contact_stiffness) {
    for (int f = 0; f < 2; ++f) {
      feet_[f] = feet[f];
      for (int c = 0; c < 8; ++c) {
        const SimTK::Vec3 h = m->half[f];
        // In the body that carries the foot link (the foot may ride on another's body).
        corner_[f][c] =
            m->robot.link_offset[f == 0 ? m->left_foot : m->right_foot] * m->X_FB[f] *
            SimTK::Vec3((c & 1) ? h[0] : -h[0], (c & 2) ? h[1] : -h[1], (c & 4) ? h[2] : -h[2]);
      }
    }
    reset();
  }
  void reset() const {
    for (int f = 0; f < 2; ++f)
      for (int c = 0; c < 8; ++c) anchored_[f][c] = false;
  }
  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector&) const override {
    const PhysicsOptions& o = m_->o;
    force_.setZero();
    moment_.setZero();
    for (int f = 0; f < 2; ++f) {
      normal_[f] = 0;
      // The foot's pose and spatial velocity once (each cache read costs), the corners from them.
      const SimTK::Transform& X = feet_[f].getBodyTransform(s);
      const SimTK::SpatialVec& V = feet_[f].getBodyVelocity(s);
      for (int c = 0; c < 8; ++c) {
        const SimTK::Vec3 r = X.R() * corner_[f][c];
        const SimTK::Vec3 p = X.p() + r;
        const double depth = -p[2];
        if (depth <= 0) {
          anchored_[f][c] = false;
          continue;
        }
        const SimTK::Vec3 v = V[1] + V[0] % r;
        const double fn = std::max(0.0, k_ * depth * (1 + o.contact_dissipation * -v[2]));
        const Eigen::Vector2d xy(p[0], p[1]);
        if (!anchored_[f][c]) {
          anchor_[f][c] = xy;
          anchored_[f][c] = true;
        }
        Eigen::Vector2d e = xy - anchor_[f][c];
        Eigen::Vector2d ft;
        const double spring = o.friction_stiffness * e.norm();
        if (spring > o.static_friction * fn && spring > 0) {
          // Sliding: the anchor follows, the force is kinetic friction against the stretch.
          const Eigen::Vector2d dir = e / e.norm();
          anchor_[f][c] = xy - (o.dynamic_friction * fn / o.friction_stiffness) * dir;
          ft = -o.dynamic_friction * fn * dir;
        } else {
          ft = -o.friction_stiffness * e - o.friction_damping * Eigen::Vector2d(v[0], v[1]);
          const double cap = o.static_friction * fn;
          if (ft.norm() > cap) ft *= cap / ft.norm();
        }
        const SimTK::Vec3 F(ft.x(), ft.y(), fn);
        feet_[f].applyForceToBodyPoint(s, corner_[f][c], F, body_forces);
        normal_[f] += fn;
        const Eigen::Vector3d pe(p[0], p[1], p[2]), Fe(F[0], F[1], F[2]);
        force_ += Fe;
        moment_ += pe.cross(Fe);
      }
    }
  }
  SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }
  // What the last evaluation applied: per foot the normal force, in all the force and its moment
  // about the world origin.
  double normal(int foot) const { return normal_[foot]; }
  const Eigen::Vector3d& force() const { return force_; }
  const Eigen::Vector3d& moment() const { return moment_; }

 private:
  const WalkSimulator::Impl* m_;
  // The floor and the sole of the same material in series, as Simbody combines two surfaces.
  double k_;
  SimTK::MobilizedBody feet_[2];
  SimTK::Vec3 corner_[2][8];
  mutable bool anchored_[2][8];
  mutable Eigen::Vector2d anchor_[2][8];
  mutable double normal_[2] = {0, 0};
  mutable Eigen::Vector3d force_ = Eigen::Vector3d::Zero(), moment_ = Eigen::Vector3d::Zero();
};

fcl::Transform3d fcl_transform(const Eigen::Isometry3d& X) {
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.linear() = X.linear();
  T.translation() = X.translation();
  return T;
}

}  // namespace

WalkSimulator::WalkSimulator(const loco::RobotModel& model, const Scene& scene,
                             const PhysicsOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  options.validate();
  m.o = options;
  m.scene = scene;
  m.solids = scene.solids();
  const std::string& urdf_path = model.source();
  m.robot = loco::add_urdf_robot(model.urdf_xml(), urdf_path, m.matter, &m.d, options.mass_scale);
  m.find_legs(urdf_path);
  m.set_soles(urdf_path);
  m.add_floor_contact();
  SimTK::Force::Gravity(m.forces, m.matter, SimTK::UnitVec3(0, 0, -1), options.gravity);
  auto* servo = new Servo(&m);
  m.servo_impl = servo;
  m.servo = SimTK::Force::Custom(m.forces, servo);
  for (const Box& b : m.solids) {
    const Eigen::Vector3d size = b.max - b.min;
    m.scene_shapes.push_back(std::make_unique<fcl::Boxd>(size.x(), size.y(), size.z()));
  }
  for (const loco::LinkBox& b : m.d.boxes)
    m.link_shapes.push_back(std::make_unique<fcl::Boxd>(b.size.x(), b.size.y(), b.size.z()));
}

void WalkSimulator::Impl::find_legs(const std::string& urdf_path) {
  auto joint = [&](const std::string& name) {
    auto it = d.joint_of.find(name);
    if (it == d.joint_of.end()) throw InputError("robot " + urdf_path + " has no joint " + name);
    return it->second;
  };
  auto link = [&](const std::string& name) {
    auto it = d.link_of.find(name);
    if (it == d.link_of.end()) throw InputError("robot " + urdf_path + " has no link " + name);
    return it->second;
  };
  root = link(d.root);
  left_foot = link(!o.left_foot.empty() ? o.left_foot : d.joints[joint("LLEG_ANKLE_R")].child_link);
  right_foot =
      link(!o.right_foot.empty() ? o.right_foot : d.joints[joint("RLEG_ANKLE_R")].child_link);
  // The legs: the joints on the chains from the feet up to the root; the ankles: the joints
  // nearest to each foot that turn about its y (pitch) and x (roll) axes.
  is_leg.assign(d.joints.size(), false);
  std::map<std::string, int> joint_of_child;
  for (std::size_t j = 0; j < d.joints.size(); ++j)
    joint_of_child[d.joints[j].child_link] = static_cast<int>(j);
  for (int side = 0; side < 2; ++side) {
    std::string l = d.links[side == 0 ? left_foot : right_foot];
    int& pitch = side == 0 ? left_ankle_p : right_ankle_p;
    int& roll = side == 0 ? left_ankle_r : right_ankle_r;
    double& sp = side == 0 ? left_sign_p : right_sign_p;
    double& sr = side == 0 ? left_sign_r : right_sign_r;
    for (int depth = 0; joint_of_child.count(l); ++depth) {
      const int j = joint_of_child[l];
      is_leg[j] = true;
      const Eigen::Vector3d& a = d.joints[j].axis;
      if (depth < 3 && pitch < 0 && std::abs(a.y()) > 0.99) pitch = j, sp = a.y() > 0 ? 1 : -1;
      if (depth < 3 && roll < 0 && std::abs(a.x()) > 0.99) roll = j, sr = a.x() > 0 ? 1 : -1;
      l = d.joints[j].parent_link;
    }
  }
  if (o.stabilizer &&
      (left_ankle_p < 0 || left_ankle_r < 0 || right_ankle_p < 0 || right_ankle_r < 0)) {
    throw InputError("robot " + urdf_path +
                     ": no ankle pitch and roll joints next to the feet for the stabilizer");
  }
}

// Brick soles: given ones, or the collision boxes of the feet (the lowest one of each).
void WalkSimulator::Impl::set_soles(const std::string& urdf_path) {
  for (int side = 0; side < 2; ++side) {
    const int foot = side == 0 ? left_foot : right_foot;
    if (o.sole_half_size.minCoeff() > 0) {
      const Eigen::Vector3d& c = side == 0 ? o.left_sole_center : o.right_sole_center;
      X_FB[side] = SimTK::Transform(SimTK::Vec3(c.x(), c.y(), c.z()));
      half[side] =
          SimTK::Vec3(o.sole_half_size.x(), o.sole_half_size.y(), o.sole_half_size.z());
    } else {
      bool found = false;
      double lowest = std::numeric_limits<double>::infinity();
      for (const loco::LinkBox& b : d.boxes) {
        if (b.link != foot || b.X_LG.translation().z() >= lowest) continue;
        lowest = b.X_LG.translation().z();
        X_FB[side] = loco::to_simtk(b.X_LG);
        half[side] = SimTK::Vec3(0.5 * b.size.x(), 0.5 * b.size.y(), 0.5 * b.size.z());
        found = true;
      }
      if (!found) {
        throw InputError(
            "robot " + urdf_path + ": foot " + d.links[foot] +
            " has no collision box for its sole (give the sole bricks in the options)");
      }
    }
    X_FS[side] = loco::to_eigen(X_FB[side] * SimTK::Transform(SimTK::Vec3(0, 0, -half[side][2])));
  }
}

void WalkSimulator::Impl::add_floor_contact() {
  if (fixed()) {
    const SimTK::MobilizedBody feet[2] = {robot.link[left_foot], robot.link[right_foot]};
    auto* c = new SoleContact(this, feet);
    sole_contact = c;
    SimTK::Force::Custom(forces, c);
    return;
  }
  // The floor: a half-space (Simbody's occupies x > 0 of its frame: turn x to -z).
  tracker = std::make_unique<SimTK::ContactTrackerSubsystem>(system);
  contact = std::make_unique<SimTK::CompliantContactSubsystem>(system, *tracker);
  const SimTK::ContactMaterial material(o.contact_stiffness, o.contact_dissipation,
                                        o.static_friction, o.dynamic_friction);
  contact->setTransitionVelocity(o.transition_velocity);
  contact->adoptForceGenerator(new SimTK::ContactForceGenerator::BrickHalfSpacePenalty());
  matter.Ground().updBody().addContactSurface(
      SimTK::Transform(SimTK::Rotation(SimTK::Pi / 2, SimTK::YAxis)),
      SimTK::ContactSurface(SimTK::ContactGeometry::HalfSpace(), material));
  for (int side = 0; side < 2; ++side) {
    const int foot = side == 0 ? left_foot : right_foot;
    robot.link[foot].updBody().addContactSurface(
        robot.link_offset[foot] * X_FB[side],
        SimTK::ContactSurface(SimTK::ContactGeometry::Brick(half[side]), material));
  }
}

WalkSimulator::~WalkSimulator() = default;

void WalkSimulator::Impl::measure_attitude(const SimTK::State& s, TraceRow* row,
                                           double* tilt) const {
  const SimTK::Transform X_root = robot.base.getBodyTransform(s);
  row->base = Eigen::Vector3d(X_root.p()[0], X_root.p()[1], X_root.p()[2]);
  const SimTK::Mat33 R = X_root.R().asMat33();
  row->trunk_roll_deg = std::atan2(R(2, 1), R(2, 2)) * kRadToDeg;
  row->trunk_pitch_deg = std::atan2(-R(2, 0), std::hypot(R(2, 1), R(2, 2))) * kRadToDeg;
  *tilt = std::acos(std::clamp(R(2, 2), -1.0, 1.0)) * kRadToDeg;
}

void WalkSimulator::Impl::measure_loads(const SimTK::State& s, TraceRow* row,
                                        Eigen::Vector3d* force, Eigen::Vector3d* moment) const {
  if (fixed()) {  // what the sole contact applied at this state
    row->normal_force_left = sole_contact->normal(0);
    row->normal_force_right = sole_contact->normal(1);
    *force = sole_contact->force();
    *moment = sole_contact->moment();
    return;
  }
  force->setZero();
  moment->setZero();
  const int n = contact->getNumContactForces(s);
  const SimTK::ContactSnapshot& active = tracker->getActiveContacts(s);
  for (int i = 0; i < n; ++i) {
    const SimTK::ContactForce& cf = contact->getContactForce(s, i);
    const SimTK::Contact& c = active.getContactById(cf.getContactId());
    const SimTK::MobilizedBodyIndex b1 =
        tracker->getMobilizedBody(c.getSurface1()).getMobilizedBodyIndex();
    const SimTK::MobilizedBodyIndex b2 =
        tracker->getMobilizedBody(c.getSurface2()).getMobilizedBodyIndex();
    // The force on the robot's body (the other one is Ground).
    const bool robot_is_2 = b1 == SimTK::GroundIndex;
    const SimTK::MobilizedBodyIndex body = robot_is_2 ? b2 : b1;
    const SimTK::SpatialVec F2 = cf.getForceOnSurface2();
    const double sign = robot_is_2 ? 1.0 : -1.0;
    const SimTK::Vec3 f = sign * F2[1], mo = sign * F2[0];
    const SimTK::Vec3 p = cf.getContactPoint();
    const SimTK::Vec3 m0 = mo + p % f;
    *moment += Eigen::Vector3d(m0[0], m0[1], m0[2]);
    *force += Eigen::Vector3d(f[0], f[1], f[2]);
    if (body == robot.link[left_foot].getMobilizedBodyIndex()) row->normal_force_left += f[2];
    if (body == robot.link[right_foot].getMobilizedBodyIndex()) row->normal_force_right += f[2];
  }
}

void WalkSimulator::Impl::measure_cop(const Eigen::Isometry3d soles[2],
                                      const Eigen::Vector3d& force, const Eigen::Vector3d& moment,
                                      TraceRow* row) {
  std::vector<Eigen::Isometry3d> loaded;
  if (row->normal_force_left > o.load_threshold_n) loaded.push_back(soles[0]);
  if (row->normal_force_right > o.load_threshold_n) loaded.push_back(soles[1]);
  if (force.z() > o.load_threshold_n && !loaded.empty()) {
    row->cop = Eigen::Vector2d(-moment.y() / force.z(), moment.x() / force.z());
    row->cop_margin_m = loco::support_margin(loaded, sole, row->cop);
    run->r.min_cop_margin_m = std::min(run->r.min_cop_margin_m, row->cop_margin_m);
  }
}

void WalkSimulator::Impl::measure_slip(const SimTK::State& s, const Eigen::Isometry3d soles[2],
                                       TraceRow* row) {
  // A sole in its planned stance that carries load (over stance_load_fraction of the weight) is
  // anchored where it first did; its slip is how far it has moved since.
  loco::Support support = loco::Support::kDouble;
  const std::vector<loco::PatternSample>& ps = pattern->samples;
  const std::size_t k =
      std::min(ps.size() - 1,
               static_cast<std::size_t>(std::floor(std::max(0.0, s.getTime() / pattern->dt))));
  support = ps[k].support;
  const double loads[2] = {row->normal_force_left, row->normal_force_right};
  const double weight = matter.calcSystemMass(s) * o.gravity;
  Run& u = *run;
  for (int f = 0; f < 2; ++f) {
    const bool planned =
        f == 0 ? support != loco::Support::kRight : support != loco::Support::kLeft;
    const bool stance = planned && loads[f] > o.stance_load_fraction * weight;
    const Eigen::Vector2d xy = soles[f].translation().head<2>();
    if (stance && !u.in_stance[f]) u.stance_start[f] = xy;
    u.in_stance[f] = stance;
    if (stance) row->slip_m = std::max(row->slip_m, (xy - u.stance_start[f]).norm());
  }
}

void WalkSimulator::Impl::measure_touches(const SimTK::State& s, bool record, TraceRow* row) {
  // Bodies other than the feet on the floor; links touching scene bodies; the clearance to them
  // (every record).
  WalkResult& r = run->r;
  for (std::size_t bi = 0; bi < d.boxes.size(); ++bi) {
    const loco::LinkBox& b = d.boxes[bi];
    const Eigen::Isometry3d X = loco::to_eigen(robot.link_transform(s, b.link)) * b.X_LG;
    if (b.link != left_foot && b.link != right_foot) {
      // The lowest corner: the centre less the box's half extent along world z.
      const double reach =
          0.5 * (std::abs(X.linear()(2, 0)) * b.size.x() + std::abs(X.linear()(2, 1)) * b.size.y() +
                 std::abs(X.linear()(2, 2)) * b.size.z());
      if (X.translation().z() - reach < o.floor_touch_m) row->floor_contact_other = true;
    }
    if (solids.empty()) continue;
    const fcl::Boxd& shape = *link_shapes[bi];
    const double radius = 0.5 * b.size.norm();
    for (std::size_t i = 0; i < solids.size(); ++i) {
      const Box& sb = solids[i];
      const Eigen::Vector3d c = X.translation();
      const double apart = (c - c.cwiseMax(sb.min).cwiseMin(sb.max)).norm() - radius;
      const Eigen::Isometry3d X_box(Eigen::Translation3d(0.5 * (sb.min + sb.max)));
      if (record && apart < r.min_clearance_m) {  // the clearance, every record
        fcl::DistanceRequestd request;
        fcl::DistanceResultd result;
        fcl::distance(&shape, fcl_transform(X), scene_shapes[i].get(), fcl_transform(X_box),
                      request, result);
        const double dist = std::max(0.0, result.min_distance);
        if (dist < r.min_clearance_m) {
          r.min_clearance_m = dist;
          r.min_clearance_link = d.links[b.link];
          r.min_clearance_t_s = s.getTime();
        }
      }
      if (apart > 0) continue;  // far apart
      fcl::CollisionRequestd request;
      fcl::CollisionResultd result;
      fcl::collide(&shape, fcl_transform(X), scene_shapes[i].get(), fcl_transform(X_box), request,
                   result);
      if (result.isCollision()) {
        row->scene_contact = true;
        if (!run->scene_link_seen[b.link]) {
          run->scene_link_seen[b.link] = true;
          r.scene_contact_links.push_back(d.links[b.link]);
        }
      }
    }
  }
}

void WalkSimulator::Impl::measure_saturation(const SimTK::State& s) {
  // Joints whose servo torque sits at the URDF's effort limit: the fixed-step scheme's servo
  // evaluated this state; the simbody scheme's integrator may have evaluated others since.
  Run& u = *run;
  if (fixed()) {
    const std::vector<char>& sat = servo_impl->saturated();
    for (std::size_t j = 0; j < sat.size(); ++j) u.saturated[j] += sat[j];
    return;
  }
  servo.calcForceContribution(s, u.body_forces, u.particle_forces, u.mobility_forces);
  for (std::size_t j = 0; j < robot.joint.size(); ++j) {
    const double limit = d.joints[j].effort;
    const double tau = u.mobility_forces[robot.joint[j].getFirstUIndex(s)];
    if (limit > 0 && std::abs(tau) >= limit * (1 - 1e-9)) ++u.saturated[j];
  }
}

std::string WalkSimulator::Impl::fall_verdict(const TraceRow& row, double tilt) const {
  if (tilt > o.fall_tilt_deg)
    return "trunk tilt " + format_number(std::round(tilt * 10) / 10) + " deg > " +
           format_number(o.fall_tilt_deg) + " deg";
  if (row.base.z() < o.fall_height_fraction * run->r.standing_height_m)
    return "base height " + format_number(std::round(row.base.z() * 1000) / 1000) + " m < " +
           format_number(100 * o.fall_height_fraction) + " % of standing";
  if (row.floor_contact_other) return "a body other than the soles touched the floor";
  return "";
}

bool WalkSimulator::Impl::measure(const SimTK::State& s, bool record) {
  Run& u = *run;
  WalkResult& r = u.r;
  ++u.measured;
  if (!fixed()) system.realize(s, SimTK::Stage::Dynamics);  // the fixed scheme is at Acceleration
  TraceRow row;
  row.t = s.getTime();
  double tilt = 0;
  measure_attitude(s, &row, &tilt);
  if (fixed() && !record) {
    // Between records (the fixed scheme's small steps) only what decides a fall of the trunk.
    r.max_trunk_tilt_deg = std::max(r.max_trunk_tilt_deg, tilt);
    r.min_base_height_m = std::min(r.min_base_height_m, row.base.z());
    r.sim_time_s = row.t;
    const std::string why = fall_verdict(row, tilt);
    if (why.empty()) return true;
    r.fell = true;
    r.fall_reason = why;
    r.fall_time_s = row.t;
    r.trace.push_back(row);
    return false;
  }
  Eigen::Vector3d force, moment;
  measure_loads(s, &row, &force, &moment);
  const Eigen::Isometry3d soles[2] = {
      loco::to_eigen(robot.link_transform(s, left_foot)) * X_FS[0],
      loco::to_eigen(robot.link_transform(s, right_foot)) * X_FS[1]};
  measure_cop(soles, force, moment, &row);
  measure_slip(s, soles, &row);
  measure_touches(s, record, &row);
  measure_saturation(s);
  r.scene_contacts += row.scene_contact ? 1 : 0;
  r.other_body_on_floor = r.other_body_on_floor || row.floor_contact_other;
  r.max_trunk_tilt_deg = std::max(r.max_trunk_tilt_deg, tilt);
  r.max_trunk_roll_deg = std::max(r.max_trunk_roll_deg, std::abs(row.trunk_roll_deg));
  r.max_trunk_pitch_deg = std::max(r.max_trunk_pitch_deg, std::abs(row.trunk_pitch_deg));
  r.max_slip_m = std::max(r.max_slip_m, row.slip_m);
  r.min_base_height_m = std::min(r.min_base_height_m, row.base.z());
  if (record) {
    if (o.sensors.enabled) measure_sensors(s, row, soles);
    r.trace.push_back(row);
    if (o.posture_dt_s > 0) {
      const int every = static_cast<int>(std::lround(o.posture_dt_s / o.record_dt_s));
      if (u.next_record % every == 0) {
        PostureSample p;
        p.t = row.t;
        p.boxes.reserve(d.boxes.size());
        for (const loco::LinkBox& b : d.boxes)
          p.boxes.push_back(loco::to_eigen(robot.link_transform(s, b.link)) * b.X_LG);
        r.postures.push_back(std::move(p));
      }
    }
    ++u.next_record;
  }
  r.sim_time_s = row.t;
  const std::string why = fall_verdict(row, tilt);
  if (!why.empty()) {
    r.fell = true;
    r.fall_reason = why;
    r.fall_time_s = row.t;
    if (!record) r.trace.push_back(row);
    return false;
  }
  return true;
}

void WalkSimulator::Impl::measure_sensors(const SimTK::State& s, const TraceRow& row,
                                          const Eigen::Isometry3d soles[2]) {
  Run& u = *run;
  const SensorOptions& so = o.sensors;
  if (!fixed()) system.realize(s, SimTK::Stage::Acceleration);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto draw = [&]() { return Eigen::Vector3d(normal(u.noise), normal(u.noise), normal(u.noise)); };
  const double dt = o.record_dt_s;
  if (u.r.sensors.empty()) {  // the turn-on biases
    u.gyro_bias = so.gyro_bias_initial * draw();
    u.accel_bias = so.accel_bias_initial * draw();
  } else {  // their random walk since the last sample
    u.gyro_bias += so.gyro_random_walk * std::sqrt(dt) * draw();
    u.accel_bias += so.accel_random_walk * std::sqrt(dt) * draw();
  }
  const SimTK::MobilizedBody& body = robot.link[static_cast<std::size_t>(root)];
  const SimTK::Vec3 station = robot.link_offset[static_cast<std::size_t>(root)].p();
  BaseTruth t;
  t.t = row.t;
  t.X_WB = loco::to_eigen(robot.link_transform(s, static_cast<std::size_t>(root)));
  const SimTK::Vec3 v = body.findStationVelocityInGround(s, station);
  const SimTK::Vec3 a = body.findStationAccelerationInGround(s, station);
  const SimTK::Vec3 w = body.getBodyAngularVelocity(s);
  const Eigen::Matrix3d R_BW = t.X_WB.linear().transpose();
  t.v_WB = Eigen::Vector3d(v[0], v[1], v[2]);
  t.a_WB = Eigen::Vector3d(a[0], a[1], a[2]);
  t.omega_B = R_BW * Eigen::Vector3d(w[0], w[1], w[2]);
  t.gyro_bias = u.gyro_bias;
  t.accel_bias = u.accel_bias;
  t.X_WS[0] = soles[0];
  t.X_WS[1] = soles[1];
  // The IMU reads the means over its sample interval (as its decimation filter gives them): the
  // angle turned and the velocity gained since the last sample, over the interval.
  Eigen::Vector3d omega_mean = t.omega_B,
                  f_mean = R_BW * (t.a_WB + Eigen::Vector3d(0, 0, o.gravity));
  if (!u.r.truth.empty()) {
    const BaseTruth& p = u.r.truth.back();
    const double h = t.t - p.t;
    const Eigen::AngleAxisd turn(p.X_WB.linear().transpose() * t.X_WB.linear());
    // The turn is about the same axis in the frames at both ends.
    omega_mean = turn.angle() * turn.axis() / h;
    // Specific force in the frame halfway through the turn.
    const Eigen::Matrix3d R_mid =
        p.X_WB.linear() * Eigen::AngleAxisd(0.5 * turn.angle(), turn.axis()).toRotationMatrix();
    f_mean = R_mid.transpose() * ((t.v_WB - p.v_WB) / h + Eigen::Vector3d(0, 0, o.gravity));
  }
  t.omega_mean_B = omega_mean;
  t.specific_force_mean_B = f_mean;
  SensorSample m;
  m.t = row.t;
  const double rate = 1.0 / dt;
  m.gyro = omega_mean + u.gyro_bias + so.gyro_noise_density * std::sqrt(rate) * draw();
  m.accel = f_mean + u.accel_bias + so.accel_noise_density * std::sqrt(rate) * draw();
  m.joints.resize(static_cast<Eigen::Index>(robot.joint.size()));
  const double* q = s.getQ().getContiguousScalarData();
  for (std::size_t j = 0; j < robot.joint.size(); ++j) {
    const double qj = q[joint_q[j]];
    m.joints[static_cast<Eigen::Index>(j)] =
        so.encoder_resolution_rad > 0
            ? std::round(qj / so.encoder_resolution_rad) * so.encoder_resolution_rad
            : qj;
  }
  m.force_left_n = row.normal_force_left + so.force_noise_n * normal(u.noise);
  m.force_right_n = row.normal_force_right + so.force_noise_n * normal(u.noise);
  u.r.sensors.push_back(std::move(m));
  u.r.truth.push_back(t);
}

void WalkSimulator::Impl::realize_forces() {
  system.realize(run->state, SimTK::Stage::Acceleration);
  ++run->evaluations;
}

void WalkSimulator::Impl::euler_step() {
  // u1 = u0 + h udot(q0, u0); q1 = q0 + h N(q0) u1 (the forces were realized at the step's start).
  // On the states' own arrays: no temporaries a step.
  Run& u = *run;
  SimTK::State& s = u.state;
  const double h = o.fixed_step_s;
  const int nu = s.getNU(), nq = s.getNQ();
  const double* udot = s.getUDot().getContiguousScalarData();
  const double* u0 = s.getU().getContiguousScalarData();
  u.u.resize(nu);
  double* u1 = u.u.updContiguousScalarData();
  for (int i = 0; i < nu; ++i) u1[i] = u0[i] + h * udot[i];
  double* U = s.updU().updContiguousScalarData();  // (invalidates Velocity, not Position)
  for (int i = 0; i < nu; ++i) U[i] = u1[i];
  matter.multiplyByN(s, false, u.u, u.qdot);  // Position is still realized: q has not changed
  const double* qdot = u.qdot.getContiguousScalarData();
  double* q = s.updQ().updContiguousScalarData();
  for (int i = 0; i < nq; ++i) q[i] += h * qdot[i];
  // The free base's quaternion back to unit length (by hand: Simbody's normalizeQuaternions()
  // realizes Position kinematics to do it, a second realization a step).
  const int q0 = base_q_index;
  const double n = std::sqrt(q[q0] * q[q0] + q[q0 + 1] * q[q0 + 1] + q[q0 + 2] * q[q0 + 2] +
                             q[q0 + 3] * q[q0 + 3]);
  for (int i = 0; i < 4; ++i) q[q0 + i] /= n;
  ++u.step;
  s.updTime() = static_cast<double>(u.step) * h;  // no drift of the clock
}

// Servo gains: the group's, capped by each joint's effective inertia I at the first posture
// (1 / (M^-1)_jj: what a torque at the joint accelerates, its outboard links against the rest
// of the free-floating robot, smaller than the mass matrix's diagonal): kp <= I w^2 and
// kd <= I / tau (servo_bandwidth_max, servo_time_constant_min_s), so that light fingers,
// hands and feet do not force microsecond steps: the fixed step h sees h w and h / tau under 1.
void WalkSimulator::Impl::set_servo_gains(const SimTK::State& state) {
  SimTK::Matrix M;
  matter.calcM(state, M);
  Eigen::MatrixXd Me(M.nrow(), M.ncol());
  for (int r = 0; r < M.nrow(); ++r)
    for (int c = 0; c < M.ncol(); ++c) Me(r, c) = M(r, c);
  const Eigen::MatrixXd M_inv = Me.ldlt().solve(Eigen::MatrixXd::Identity(Me.rows(), Me.cols()));
  const Eigen::VectorXd M_inv_diag = M_inv.diagonal();
  const double tau_min = o.servo_time_constant_min_s, omega_max = o.servo_bandwidth_max;
  kp.resize(robot.joint.size());
  kd.resize(robot.joint.size());
  for (std::size_t j = 0; j < robot.joint.size(); ++j) {
    const int u = robot.joint[j].getFirstUIndex(state);
    const double inertia = 1.0 / M_inv_diag[u];
    const bool leg = is_leg[j];
    kp[j] = std::min(leg ? o.kp_leg : o.kp_body, inertia * omega_max * omega_max);
    kd[j] = std::min(leg ? o.kd_leg : o.kd_body, inertia / tau_min);
  }
  // Stable together too, at the fixed step: light joints in a chain (JVRC-1's wrists and
  // fingers) coupled through the mass matrix chattered, every other step at the effort limit.
  const std::size_t n = robot.joint.size();
  Eigen::MatrixXd M_inv_joints(n, n);
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = 0; b < n; ++b)
      M_inv_joints(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) =
          M_inv(static_cast<int>(robot.joint[a].getFirstUIndex(state)),
                static_cast<int>(robot.joint[b].getFirstUIndex(state)));
  detail::stabilize_servo_gains(M_inv_joints, o.fixed_step_s, &kp, &kd);
}

void WalkSimulator::Impl::start_integration(const SimTK::State& state) {
  Run& u = *run;
  if (fixed()) {
    u.state = state;
    u.steps_per_record = std::lround(o.record_dt_s / o.fixed_step_s);
  } else {
    std::unique_ptr<SimTK::Integrator>& integ = u.integrator;
    if (o.integrator == "runge-kutta-merson")
      integ = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(system);
    else if (o.integrator == "cpodes")
      integ = std::make_unique<SimTK::CPodesIntegrator>(system);
    else
      integ = std::make_unique<SimTK::SemiExplicitEuler2Integrator>(system);
    SimTK::Integrator& integrator = *integ;
    integrator.setAccuracy(o.accuracy);
    integrator.setMaximumStepSize(o.max_step_s);
    integrator.setReturnEveryInternalStep(true);
    u.stepper = std::make_unique<SimTK::TimeStepper>(system, integrator);
    u.stepper->setReportAllSignificantStates(true);  // return after each internal step
    u.stepper->initialize(state);
  }
}

// Standing on one sole, its four bottom corners' springs (each half the material's stiffness k)
// resist the sole's tipping about each of its axes with 4 (k / 2) h^2 (h the brick's half width
// or length); the robot's weight tips it with m g z (z the mass centre's height). Where the
// springs are the weaker the robot rocks over the sole's edge whatever the ankles do: JVRC-1's
// 0.08 m wide soles at 1e5 N/m hold 320 of the 510 N m/rad, and it fell stepping sideways.
void WalkSimulator::Impl::check_sole_stiffness(const SimTK::State& state) const {
  const double k = o.contact_stiffness, mass = matter.calcSystemMass(state);
  const double z = matter.calcSystemMassCenterLocationInGround(state)[2];
  const double tip = mass * o.gravity * z;
  for (int f = 0; f < 2; ++f) {
    const double h = std::min(half[f][0], half[f][1]);
    const double hold = 4 * 0.5 * k * h * h;
    if (hold >= tip) continue;
    throw InputError(
        "physics: the soles' contact (stiffness " + format_number(k) + " N/m, the " +
        (f == 0 ? "left" : "right") + " sole's brick " + format_number(2 * h) +
        " m across) holds the robot on one sole with " + format_number(std::round(hold)) +
        " N m/rad, less than the " + format_number(std::round(tip)) +
        " N m/rad its weight tips it with (" + format_number(std::round(mass * 10) / 10) +
        " kg, the mass centre " + format_number(std::round(z * 1000) / 1000) +
        " m up): it would rock over the sole's edge; give the soles a stiffness of at least " +
        format_number(std::ceil(tip / (2 * h * h) / 1e4) * 1e4) +
        " N/m (the robot configuration's soles.stiffness)");
  }
}

void WalkSimulator::check_soles(const loco::Posture& posture) const {
  const Impl& m = *impl_;
  SimTK::State state = m.system.realizeTopology();
  m.robot.base.setQToFitTransform(state, loco::to_simtk(posture.X_WB));
  for (std::size_t j = 0; j < m.robot.joint.size(); ++j)
    m.robot.joint[j].setOneQ(state, 0, posture.q[j]);
  m.system.realize(state, SimTK::Stage::Position);
  m.check_sole_stiffness(state);
}

void WalkSimulator::start(const loco::Pattern& pattern) {
  Impl& m = *impl_;
  if (pattern.samples.empty()) throw InputError("empty pattern");
  m.pattern = &pattern;
  SimTK::State state = m.system.realizeTopology();
  // The first posture, soles on the floor.
  const loco::Posture& p0 = pattern.samples.front().posture;
  m.robot.base.setQToFitTransform(state, loco::to_simtk(p0.X_WB));
  for (std::size_t j = 0; j < m.robot.joint.size(); ++j)
    m.robot.joint[j].setOneQ(state, 0, p0.q[j]);
  m.system.realize(state, SimTK::Stage::Position);

  // The soles' contact rectangle in their sole frames.
  m.sole = loco::SoleShape{-m.half[0][0], m.half[0][0], -m.half[0][1], m.half[0][1]};
  m.check_sole_stiffness(state);

  m.set_servo_gains(state);
  m.base_q_index = m.robot.base.getFirstQIndex(state);
  m.joint_q.resize(m.robot.joint.size());
  m.joint_u.resize(m.robot.joint.size());
  for (std::size_t j = 0; j < m.robot.joint.size(); ++j) {
    m.joint_q[j] = m.robot.joint[j].getFirstQIndex(state);
    m.joint_u[j] = m.robot.joint[j].getFirstUIndex(state);
  }
  m.run = std::make_unique<Impl::Run>();
  Impl::Run& u = *m.run;
  if (m.sole_contact) m.sole_contact->reset();
  m.start_integration(state);

  WalkResult& r = u.r;
  r.scheme = m.o.scheme;
  r.standing_height_m = p0.X_WB.translation().z();
  r.sole = m.sole;
  for (const loco::LinkBox& b : m.d.boxes) {
    r.box_links.push_back(m.d.links[b.link]);
    r.box_half_sizes.push_back(0.5 * b.size);
  }
  r.min_base_height_m = r.standing_height_m;
  r.min_cop_margin_m = std::numeric_limits<double>::infinity();
  r.min_clearance_m = std::numeric_limits<double>::infinity();
  u.scene_link_seen.assign(m.d.links.size(), false);
  u.saturated.assign(m.robot.joint.size(), 0);
  u.noise.seed(m.o.sensors.seed);
  // Measured after every integration step; a trace row every record_dt_s.
  const double w0 = wall_seconds();
  if (m.fixed()) m.realize_forces();
  if (!m.measure(m.state(), true)) u.done = true;
  u.wall_spent += wall_seconds() - w0;
}

bool WalkSimulator::advance_to(double t_stop) {
  Impl& m = *impl_;
  if (!m.run) throw InputError("walk simulation: advance_to() before start()");
  Impl::Run& u = *m.run;
  if (u.done) return false;
  const double w0 = wall_seconds();
  if (m.fixed()) {
    const double h = m.o.fixed_step_s;
    while (static_cast<double>(u.step + 1) * h <= t_stop + 1e-9) {
      m.euler_step();
      m.realize_forces();
      if (!std::isfinite(u.state.getU().normRMS())) {
        u.r.fell = true;
        u.r.fall_reason = "the integration diverged (step " + format_number(h) + " s)";
        u.r.fall_time_s = u.state.getTime();
        u.done = true;
        break;
      }
      if (!m.measure(u.state, u.step % u.steps_per_record == 0)) {
        u.done = true;
        break;
      }
    }
  } else {
    while (u.next_record * m.o.record_dt_s <= t_stop + 1e-9) {
      const double target = u.next_record * m.o.record_dt_s;
      try {
        u.stepper->stepTo(target);
      } catch (const std::exception& e) {
        u.r.fell = true;
        u.r.fall_reason = std::string("the integration failed: ") + e.what();
        u.r.fall_time_s = u.integrator->getState().getTime();
        u.done = true;
        break;
      }
      const SimTK::State& s = u.integrator->getState();
      if (!m.measure(s, std::abs(s.getTime() - target) < 1e-9)) {
        u.done = true;
        break;
      }
    }
  }
  u.wall_spent += wall_seconds() - w0;
  return !u.done;
}

double WalkSimulator::time() const { return impl_->run ? impl_->state().getTime() : 0.0; }

const WalkResult& WalkSimulator::result() const {
  if (!impl_->run) throw InputError("walk simulation: result() before start()");
  return impl_->run->r;
}

int WalkSimulator::link_index(const std::string& name) const {
  const auto it = impl_->d.link_of.find(name);
  if (it == impl_->d.link_of.end()) throw InputError("the robot has no link " + name);
  return it->second;
}

Eigen::Isometry3d WalkSimulator::link_pose(int link) const {
  const Impl& m = *impl_;
  if (!m.run) throw InputError("walk simulation: link_pose() before start()");
  const SimTK::State& s = m.state();
  m.system.realize(s, SimTK::Stage::Position);
  return loco::to_eigen(m.robot.link_transform(s, static_cast<std::size_t>(link)));
}

void WalkSimulator::link_bounds(Eigen::Vector3d* min, Eigen::Vector3d* max) const {
  const Impl& m = *impl_;
  if (!m.run) throw InputError("walk simulation: link_bounds() before start()");
  const SimTK::State& s = m.state();
  m.system.realize(s, SimTK::Stage::Position);
  *min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  *max = -*min;
  for (const loco::LinkBox& b : m.d.boxes) {
    const Eigen::Isometry3d X = loco::to_eigen(m.robot.link_transform(s, b.link)) * b.X_LG;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d p = X * Eigen::Vector3d(((c & 1) ? 0.5 : -0.5) * b.size.x(),
                                                    ((c & 2) ? 0.5 : -0.5) * b.size.y(),
                                                    ((c & 4) ? 0.5 : -0.5) * b.size.z());
      *min = min->cwiseMin(p);
      *max = max->cwiseMax(p);
    }
  }
}

WalkResult WalkSimulator::finish() {
  Impl& m = *impl_;
  if (!m.run) throw InputError("walk simulation: finish() before start()");
  Impl::Run& u = *m.run;
  WalkResult r = std::move(u.r);
  r.wall_time_s = u.wall_spent;
  if (m.fixed()) {
    r.integrator_steps = u.step;
    r.force_evaluations = u.evaluations;
  } else {
    r.integrator_steps = u.integrator->getNumStepsTaken();
    r.force_evaluations = u.integrator->getNumRealizations();
  }
  r.measured_steps = u.measured;
  for (std::size_t j = 0; j < u.saturated.size(); ++j)
    if (u.saturated[j] > 0)
      r.saturated_joints.emplace_back(
          m.d.joints[j].name, static_cast<double>(u.saturated[j]) / std::max(1L, u.measured));
  if (!std::isfinite(r.min_cop_margin_m)) r.min_cop_margin_m = 0;
  if (!std::isfinite(r.min_clearance_m)) r.min_clearance_m = -1;
  m.run.reset();
  m.pattern = nullptr;
  return r;
}

WalkResult WalkSimulator::run(const loco::Pattern& pattern) {
  start(pattern);
  advance_to(pattern.samples.back().t + impl_->o.extra_stand_s);
  return finish();
}

void apply_robot_config(const loco::RobotConfig& c, const loco::RobotModel& model,
                        PhysicsOptions* po) {
  po->left_foot = model.joints()[model.require_joint(c.left_leg.joints[5])].child_link;
  po->right_foot = model.joints()[model.require_joint(c.right_leg.joints[5])].child_link;
  po->kp_leg = c.kp_leg;
  po->kd_leg = c.kd_leg;
  po->kp_body = c.kp_body;
  po->kd_body = c.kd_body;
  po->stabilizer_gain = c.stabilizer_gain;
  po->stabilizer_damping = c.stabilizer_damping;
  if (c.sole_stiffness_n_per_m > 0) po->contact_stiffness = c.sole_stiffness_n_per_m;
  if (c.sole_half_size.minCoeff() > 0) {
    // In the feet's links: the sole links here (the configuration's sole offsets).
    const Eigen::Vector3d up(0, 0, c.sole_half_size.z());
    po->sole_half_size = c.sole_half_size;
    po->left_sole_center = c.left_leg.X_LinkSole * up;
    po->right_sole_center = c.right_leg.X_LinkSole * up;
  }
}

}  // namespace gridwalk::sim
