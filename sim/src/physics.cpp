#include "gridwalk/sim/physics.hpp"

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <map>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/simbody_robot.hpp"

namespace gridwalk::sim {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

void PhysicsOptions::validate() const {
  FieldErrors e;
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
  if (!(static_friction >= dynamic_friction && dynamic_friction >= 0)) {
    e.add("friction", format_number(static_friction) + "/" + format_number(dynamic_friction),
          "static >= dynamic >= 0");
  }
  if (!(transition_velocity > 0))
    e.add("transition-velocity", format_number(transition_velocity), "> 0");
  if (!(kp_leg > 0 && kd_leg >= 0 && kp_body > 0 && kd_body >= 0))
    e.add("gains", "non-positive", "kp > 0, kd >= 0");
  if (!(extra_stand_s >= 0)) e.add("extra-stand", format_number(extra_stand_s), ">= 0");
  e.throw_if_any("bad physics options");
}

struct WalkSimulator::Impl {
  PhysicsOptions o;
  Scene scene;
  std::vector<Box> solids;
  loco::RobotDescription d;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  SimTK::ContactTrackerSubsystem tracker{system};
  SimTK::CompliantContactSubsystem contact{system, tracker};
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
  SimTK::Transform X_foot_sole_left, X_foot_sole_right;  // sole frame in the foot link
  const loco::Pattern* pattern = nullptr;
  std::vector<std::unique_ptr<fcl::CollisionGeometryd>> scene_shapes;
  SimTK::Force::Custom servo;

  // A run under way (start() to finish()).
  struct Run {
    std::unique_ptr<SimTK::Integrator> integrator;
    std::unique_ptr<SimTK::TimeStepper> stepper;
    WalkResult r;
    Eigen::Vector2d stance_start[2] = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
    bool in_stance[2] = {false, false};
    std::vector<bool> scene_link_seen;
    double wall0 = 0, wall_spent = 0;
    int next_record = 0;
    long measured = 0;
    std::vector<long> saturated;
    SimTK::Vector_<SimTK::SpatialVec> body_forces;
    SimTK::Vector_<SimTK::Vec3> particle_forces;
    SimTK::Vector mobility_forces;
    bool done = false;  // fell, or the integration failed
  };
  std::unique_ptr<Run> run;
  // Measures the integrator's current state; returns false when the robot fell.
  bool measure(bool record);

  // The reference at time t: joint positions and rates, the planned root yaw, the support.
  void reference(double t, Eigen::VectorXd* q, Eigen::VectorXd* qd, double* yaw,
                 loco::Support* support) const {
    const std::vector<loco::PatternSample>& s = pattern->samples;
    const double dt = pattern->dt;
    const double f = std::max(0.0, t / dt);
    std::size_t k = static_cast<std::size_t>(std::floor(f));
    if (k + 1 >= s.size()) {
      *q = s.back().posture.q;
      *qd = Eigen::VectorXd::Zero(q->size());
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

namespace {

// PD servos on every joint, with the stabilizer on the stance ankles.
class Servo : public SimTK::Force::Custom::Implementation {
 public:
  explicit Servo(const WalkSimulator::Impl* m) : m_(m) {}
  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>&,
                 SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector& mobility) const override {
    const WalkSimulator::Impl& m = *m_;
    Eigen::VectorXd q, qd;
    double yaw;
    loco::Support support;
    m.reference(s.getTime(), &q, &qd, &yaw, &support);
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
        if (m.left_ankle_p >= 0) q[m.left_ankle_p] += m.left_sign_p * dp;
        if (m.left_ankle_r >= 0) q[m.left_ankle_r] += m.left_sign_r * dr;
      }
      if (support != loco::Support::kLeft) {
        if (m.right_ankle_p >= 0) q[m.right_ankle_p] += m.right_sign_p * dp;
        if (m.right_ankle_r >= 0) q[m.right_ankle_r] += m.right_sign_r * dr;
      }
    }
    for (std::size_t j = 0; j < m.robot.joint.size(); ++j) {
      const SimTK::MobilizedBody& mb = m.robot.joint[j];
      double tau = m.kp[j] * (q[j] - mb.getOneQ(s, 0)) + m.kd[j] * (qd[j] - mb.getOneU(s, 0));
      const double limit = m.d.joints[j].effort;
      if (limit > 0) tau = std::clamp(tau, -limit, limit);
      mb.applyOneMobilityForce(s, 0, tau, mobility);
    }
  }
  SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }

 private:
  const WalkSimulator::Impl* m_;
};

fcl::Transform3d fcl_transform(const Eigen::Isometry3d& X) {
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.linear() = X.linear();
  T.translation() = X.translation();
  return T;
}

}  // namespace

WalkSimulator::WalkSimulator(const std::string& urdf_path, const Scene& scene,
                             const PhysicsOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  options.validate();
  m.o = options;
  m.scene = scene;
  m.solids = scene.solids();
  m.robot =
      loco::add_urdf_robot(read_file(urdf_path), urdf_path, m.matter, &m.d, options.mass_scale);
  auto joint = [&](const std::string& name) {
    auto it = m.d.joint_of.find(name);
    if (it == m.d.joint_of.end()) throw InputError("robot " + urdf_path + " has no joint " + name);
    return it->second;
  };
  auto link = [&](const std::string& name) {
    auto it = m.d.link_of.find(name);
    if (it == m.d.link_of.end()) throw InputError("robot " + urdf_path + " has no link " + name);
    return it->second;
  };
  m.root = link(m.d.root);
  m.left_foot = link(!options.left_foot.empty() ? options.left_foot
                                                : m.d.joints[joint("LLEG_ANKLE_R")].child_link);
  m.right_foot = link(!options.right_foot.empty() ? options.right_foot
                                                  : m.d.joints[joint("RLEG_ANKLE_R")].child_link);
  // The legs: the joints on the chains from the feet up to the root; the ankles: the joints
  // nearest to each foot that turn about its y (pitch) and x (roll) axes.
  m.is_leg.assign(m.d.joints.size(), false);
  std::map<std::string, int> joint_of_child;
  for (std::size_t j = 0; j < m.d.joints.size(); ++j)
    joint_of_child[m.d.joints[j].child_link] = static_cast<int>(j);
  for (int side = 0; side < 2; ++side) {
    std::string l = m.d.links[side == 0 ? m.left_foot : m.right_foot];
    int& pitch = side == 0 ? m.left_ankle_p : m.right_ankle_p;
    int& roll = side == 0 ? m.left_ankle_r : m.right_ankle_r;
    double& sp = side == 0 ? m.left_sign_p : m.right_sign_p;
    double& sr = side == 0 ? m.left_sign_r : m.right_sign_r;
    for (int depth = 0; joint_of_child.count(l); ++depth) {
      const int j = joint_of_child[l];
      m.is_leg[j] = true;
      const Eigen::Vector3d& a = m.d.joints[j].axis;
      if (depth < 3 && pitch < 0 && std::abs(a.y()) > 0.99) pitch = j, sp = a.y() > 0 ? 1 : -1;
      if (depth < 3 && roll < 0 && std::abs(a.x()) > 0.99) roll = j, sr = a.x() > 0 ? 1 : -1;
      l = m.d.joints[j].parent_link;
    }
  }
  if (options.stabilizer &&
      (m.left_ankle_p < 0 || m.left_ankle_r < 0 || m.right_ankle_p < 0 || m.right_ankle_r < 0)) {
    throw InputError("robot " + urdf_path +
                     ": no ankle pitch and roll joints next to the feet for the stabilizer");
  }

  // The floor: a half-space (Simbody's occupies x > 0 of its frame: turn x to -z).
  const SimTK::ContactMaterial material(options.contact_stiffness, options.contact_dissipation,
                                        options.static_friction, options.dynamic_friction);
  m.contact.setTransitionVelocity(options.transition_velocity);
  m.contact.adoptForceGenerator(new SimTK::ContactForceGenerator::BrickHalfSpacePenalty());
  m.matter.Ground().updBody().addContactSurface(
      SimTK::Transform(SimTK::Rotation(SimTK::Pi / 2, SimTK::YAxis)),
      SimTK::ContactSurface(SimTK::ContactGeometry::HalfSpace(), material));
  // Brick soles: given ones, or the collision boxes of the feet (the lowest one of each).
  for (int side = 0; side < 2; ++side) {
    const int foot = side == 0 ? m.left_foot : m.right_foot;
    if (options.sole_half_size.minCoeff() > 0) {
      const Eigen::Vector3d& c = side == 0 ? options.left_sole_center : options.right_sole_center;
      m.X_FB[side] = SimTK::Transform(SimTK::Vec3(c.x(), c.y(), c.z()));
      m.half[side] = SimTK::Vec3(options.sole_half_size.x(), options.sole_half_size.y(),
                                 options.sole_half_size.z());
    } else {
      bool found = false;
      double lowest = std::numeric_limits<double>::infinity();
      for (const loco::LinkBox& b : m.d.boxes) {
        if (b.link != foot || b.X_LG.translation().z() >= lowest) continue;
        lowest = b.X_LG.translation().z();
        m.X_FB[side] = loco::to_simtk(b.X_LG);
        m.half[side] = SimTK::Vec3(0.5 * b.size.x(), 0.5 * b.size.y(), 0.5 * b.size.z());
        found = true;
      }
      if (!found) {
        throw InputError(
            "robot " + urdf_path + ": foot " + m.d.links[foot] +
            " has no collision box for its sole (give the sole bricks in the options)");
      }
    }
    m.robot.link[foot].updBody().addContactSurface(
        m.X_FB[side], SimTK::ContactSurface(SimTK::ContactGeometry::Brick(m.half[side]), material));
    m.X_FS[side] =
        loco::to_eigen(m.X_FB[side] * SimTK::Transform(SimTK::Vec3(0, 0, -m.half[side][2])));
  }
  SimTK::Force::Gravity(m.forces, m.matter, SimTK::UnitVec3(0, 0, -1), 9.81);
  m.servo = SimTK::Force::Custom(m.forces, new Servo(&m));
  for (const Box& b : m.solids) {
    const Eigen::Vector3d size = b.max - b.min;
    m.scene_shapes.push_back(std::make_unique<fcl::Boxd>(size.x(), size.y(), size.z()));
  }
}

WalkSimulator::~WalkSimulator() = default;

bool WalkSimulator::Impl::measure(bool record) {
  Impl& m = *this;
  Run& u = *run;
  WalkResult& r = u.r;
  auto& stance_start = u.stance_start;
  auto& in_stance = u.in_stance;
  auto& scene_link_seen = u.scene_link_seen;
  auto& saturated = u.saturated;
  auto& body_forces = u.body_forces;
  auto& particle_forces = u.particle_forces;
  auto& mobility_forces = u.mobility_forces;
  const SimTK::State& s = u.integrator->getState();
  const double t = s.getTime();
  ++u.measured;
  m.system.realize(s, SimTK::Stage::Dynamics);
  TraceRow row;
  row.t = t;
  const SimTK::Transform X_root = m.robot.base.getBodyTransform(s);
  row.base = Eigen::Vector3d(X_root.p()[0], X_root.p()[1], X_root.p()[2]);
  const SimTK::Mat33 R = X_root.R().asMat33();
  row.trunk_roll_deg = std::atan2(R(2, 1), R(2, 2)) * kRadToDeg;
  row.trunk_pitch_deg = std::atan2(-R(2, 0), std::hypot(R(2, 1), R(2, 2))) * kRadToDeg;
  const double tilt = std::acos(std::clamp(R(2, 2), -1.0, 1.0)) * kRadToDeg;

  // Contact forces on the soles: normal loads and the CoP.
  Eigen::Vector3d moment = Eigen::Vector3d::Zero(), force = Eigen::Vector3d::Zero();
  const int n = m.contact.getNumContactForces(s);
  const SimTK::ContactSnapshot& active = m.tracker.getActiveContacts(s);
  for (int i = 0; i < n; ++i) {
    const SimTK::ContactForce& cf = m.contact.getContactForce(s, i);
    const SimTK::Contact& c = active.getContactById(cf.getContactId());
    const SimTK::MobilizedBodyIndex b1 =
        m.tracker.getMobilizedBody(c.getSurface1()).getMobilizedBodyIndex();
    const SimTK::MobilizedBodyIndex b2 =
        m.tracker.getMobilizedBody(c.getSurface2()).getMobilizedBodyIndex();
    // The force on the robot's body (the other one is Ground).
    const bool robot_is_2 = b1 == SimTK::GroundIndex;
    const SimTK::MobilizedBodyIndex body = robot_is_2 ? b2 : b1;
    const SimTK::SpatialVec F2 = cf.getForceOnSurface2();
    const double sign = robot_is_2 ? 1.0 : -1.0;
    const SimTK::Vec3 f = sign * F2[1], mo = sign * F2[0];
    const SimTK::Vec3 p = cf.getContactPoint();
    const SimTK::Vec3 m0 = mo + p % f;
    moment += Eigen::Vector3d(m0[0], m0[1], m0[2]);
    force += Eigen::Vector3d(f[0], f[1], f[2]);
    if (body == m.robot.link[m.left_foot].getMobilizedBodyIndex()) row.normal_force_left += f[2];
    if (body == m.robot.link[m.right_foot].getMobilizedBodyIndex()) row.normal_force_right += f[2];
  }
  std::vector<Eigen::Isometry3d> loaded;
  const Eigen::Isometry3d X_l =
      loco::to_eigen(m.robot.link[m.left_foot].getBodyTransform(s)) * m.X_FS[0];
  const Eigen::Isometry3d X_r =
      loco::to_eigen(m.robot.link[m.right_foot].getBodyTransform(s)) * m.X_FS[1];
  if (row.normal_force_left > 10) loaded.push_back(X_l);
  if (row.normal_force_right > 10) loaded.push_back(X_r);
  if (force.z() > 10 && !loaded.empty()) {
    row.cop = Eigen::Vector2d(-moment.y() / force.z(), moment.x() / force.z());
    row.cop_margin_m = loco::support_margin(loaded, m.sole, row.cop);
    r.min_cop_margin_m = std::min(r.min_cop_margin_m, row.cop_margin_m);
  }

  // Slip of the stance soles: a sole in its planned stance that carries load (over 10 % of
  // the weight) is anchored where it first did; its slip is how far it has moved since.
  Eigen::VectorXd q_ref, qd_ref;
  double yaw;
  loco::Support support;
  m.reference(t, &q_ref, &qd_ref, &yaw, &support);
  const Eigen::Isometry3d* soles[2] = {&X_l, &X_r};
  const double loads[2] = {row.normal_force_left, row.normal_force_right};
  const double weight = m.matter.calcSystemMass(s) * 9.81;
  for (int f = 0; f < 2; ++f) {
    const bool planned =
        f == 0 ? support != loco::Support::kRight : support != loco::Support::kLeft;
    const bool stance = planned && loads[f] > 0.1 * weight;
    const Eigen::Vector2d xy = soles[f]->translation().head<2>();
    if (stance && !in_stance[f]) stance_start[f] = xy;
    in_stance[f] = stance;
    if (stance) row.slip_m = std::max(row.slip_m, (xy - stance_start[f]).norm());
  }

  // Bodies other than the feet on the floor; links touching scene bodies.
  for (const loco::LinkBox& b : m.d.boxes) {
    const Eigen::Isometry3d X = loco::to_eigen(m.robot.link[b.link].getBodyTransform(s)) * b.X_LG;
    if (b.link != m.left_foot && b.link != m.right_foot) {
      double lowest = std::numeric_limits<double>::infinity();
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d p = X * Eigen::Vector3d(((c & 1) ? 0.5 : -0.5) * b.size.x(),
                                                      ((c & 2) ? 0.5 : -0.5) * b.size.y(),
                                                      ((c & 4) ? 0.5 : -0.5) * b.size.z());
        lowest = std::min(lowest, p.z());
      }
      if (lowest < 0.003) row.floor_contact_other = true;
    }
    if (!m.solids.empty()) {
      const fcl::Boxd shape(b.size.x(), b.size.y(), b.size.z());
      const double radius = 0.5 * b.size.norm();
      for (std::size_t i = 0; i < m.solids.size(); ++i) {
        const Box& sb = m.solids[i];
        const Eigen::Vector3d c = X.translation();
        const double apart = (c - c.cwiseMax(sb.min).cwiseMin(sb.max)).norm() - radius;
        const Eigen::Isometry3d X_box(Eigen::Translation3d(0.5 * (sb.min + sb.max)));
        if (record && apart < r.min_clearance_m) {  // the clearance, every record
          fcl::DistanceRequestd request;
          fcl::DistanceResultd result;
          fcl::distance(&shape, fcl_transform(X), m.scene_shapes[i].get(), fcl_transform(X_box),
                        request, result);
          const double dist = std::max(0.0, result.min_distance);
          if (dist < r.min_clearance_m) {
            r.min_clearance_m = dist;
            r.min_clearance_link = m.d.links[b.link];
            r.min_clearance_t_s = s.getTime();
          }
        }
        if (apart > 0) continue;  // far apart
        fcl::CollisionRequestd request;
        fcl::CollisionResultd result;
        fcl::collide(&shape, fcl_transform(X), m.scene_shapes[i].get(), fcl_transform(X_box),
                     request, result);
        if (result.isCollision()) {
          row.scene_contact = true;
          if (!scene_link_seen[b.link]) {
            scene_link_seen[b.link] = true;
            r.scene_contact_links.push_back(m.d.links[b.link]);
          }
        }
      }
    }
  }
  // Joints whose servo torque sits at the URDF's effort limit.
  m.servo.calcForceContribution(s, body_forces, particle_forces, mobility_forces);
  for (std::size_t j = 0; j < m.robot.joint.size(); ++j) {
    const double limit = m.d.joints[j].effort;
    const double tau = mobility_forces[m.robot.joint[j].getFirstUIndex(s)];
    if (limit > 0 && std::abs(tau) >= limit * (1 - 1e-9)) ++saturated[j];
  }
  r.scene_contacts += row.scene_contact ? 1 : 0;
  r.other_body_on_floor = r.other_body_on_floor || row.floor_contact_other;
  r.max_trunk_tilt_deg = std::max(r.max_trunk_tilt_deg, tilt);
  r.max_trunk_roll_deg = std::max(r.max_trunk_roll_deg, std::abs(row.trunk_roll_deg));
  r.max_trunk_pitch_deg = std::max(r.max_trunk_pitch_deg, std::abs(row.trunk_pitch_deg));
  r.max_slip_m = std::max(r.max_slip_m, row.slip_m);
  r.min_base_height_m = std::min(r.min_base_height_m, row.base.z());
  if (record) {
    r.trace.push_back(row);
    if (m.o.posture_dt_s > 0) {
      const int every = static_cast<int>(std::lround(m.o.posture_dt_s / m.o.record_dt_s));
      if (u.next_record % every == 0) {
        PostureSample p;
        p.t = t;
        p.boxes.reserve(m.d.boxes.size());
        for (const loco::LinkBox& b : m.d.boxes)
          p.boxes.push_back(loco::to_eigen(m.robot.link[b.link].getBodyTransform(s)) * b.X_LG);
        r.postures.push_back(std::move(p));
      }
    }
    ++u.next_record;
  }
  r.sim_time_s = t;
  // The fall verdict: tilt over 20 deg, base under 60 % of its standing height, a body other
  // than the soles on the floor.
  std::string why;
  if (tilt > 20)
    why = "trunk tilt " + format_number(std::round(tilt * 10) / 10) + " deg > 20 deg";
  else if (row.base.z() < 0.6 * r.standing_height_m)
    why = "base height " + format_number(std::round(row.base.z() * 1000) / 1000) +
          " m < 60 % of standing";
  else if (row.floor_contact_other)
    why = "a body other than the soles touched the floor";
  if (!why.empty()) {
    r.fell = true;
    r.fall_reason = why;
    r.fall_time_s = t;
    if (!record) r.trace.push_back(row);
    return false;
  }
  return true;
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

  // Servo gains: the group's, capped by each joint's own inertia I (the mass matrix's diagonal at
  // the first posture: its outboard links about its axis): kp <= I w^2 with w = 1000 rad/s and
  // kd <= I / 1 ms, so that light wrists and hands do not force microsecond steps.
  {
    m.system.realize(state, SimTK::Stage::Position);
    SimTK::Matrix M;
    m.matter.calcM(state, M);
    const double tau_min = 0.001, omega_max = 1000.0;
    m.kp.resize(m.robot.joint.size());
    m.kd.resize(m.robot.joint.size());
    for (std::size_t j = 0; j < m.robot.joint.size(); ++j) {
      const int u = m.robot.joint[j].getFirstUIndex(state);
      const double inertia = M(u, u);
      const bool leg = m.is_leg[j];
      m.kp[j] = std::min(leg ? m.o.kp_leg : m.o.kp_body, inertia * omega_max * omega_max);
      m.kd[j] = std::min(leg ? m.o.kd_leg : m.o.kd_body, inertia / tau_min);
    }
  }
  m.run = std::make_unique<Impl::Run>();
  Impl::Run& u = *m.run;
  std::unique_ptr<SimTK::Integrator>& integ = u.integrator;
  if (m.o.integrator == "runge-kutta-merson")
    integ = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(m.system);
  else if (m.o.integrator == "cpodes")
    integ = std::make_unique<SimTK::CPodesIntegrator>(m.system);
  else
    integ = std::make_unique<SimTK::SemiExplicitEuler2Integrator>(m.system);
  SimTK::Integrator& integrator = *integ;
  integrator.setAccuracy(m.o.accuracy);
  integrator.setMaximumStepSize(m.o.max_step_s);
  integrator.setReturnEveryInternalStep(true);
  u.stepper = std::make_unique<SimTK::TimeStepper>(m.system, integrator);
  u.stepper->setReportAllSignificantStates(true);  // return after each internal step
  u.stepper->initialize(state);

  WalkResult& r = u.r;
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
  // Measured after every internal integration step (see setReturnEveryInternalStep above); a
  // trace row every record_dt_s.
  const double w0 = wall_seconds();
  if (!m.measure(true)) u.done = true;
  u.wall_spent += wall_seconds() - w0;
}

bool WalkSimulator::advance_to(double t_stop) {
  Impl& m = *impl_;
  if (!m.run) throw InputError("walk simulation: advance_to() before start()");
  Impl::Run& u = *m.run;
  if (u.done) return false;
  const double w0 = wall_seconds();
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
    const double t = u.integrator->getState().getTime();
    if (!m.measure(std::abs(t - target) < 1e-9)) {
      u.done = true;
      break;
    }
  }
  u.wall_spent += wall_seconds() - w0;
  return !u.done;
}

double WalkSimulator::time() const {
  return impl_->run ? impl_->run->integrator->getState().getTime() : 0.0;
}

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
  const SimTK::State& s = m.run->integrator->getState();
  m.system.realize(s, SimTK::Stage::Position);
  return loco::to_eigen(m.robot.link[static_cast<std::size_t>(link)].getBodyTransform(s));
}

void WalkSimulator::link_bounds(Eigen::Vector3d* min, Eigen::Vector3d* max) const {
  const Impl& m = *impl_;
  if (!m.run) throw InputError("walk simulation: link_bounds() before start()");
  const SimTK::State& s = m.run->integrator->getState();
  m.system.realize(s, SimTK::Stage::Position);
  *min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  *max = -*min;
  for (const loco::LinkBox& b : m.d.boxes) {
    const Eigen::Isometry3d X = loco::to_eigen(m.robot.link[b.link].getBodyTransform(s)) * b.X_LG;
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
  const SimTK::Integrator& integrator = *u.integrator;
  const std::vector<long>& saturated = u.saturated;
  const long measured = u.measured;
  r.wall_time_s = u.wall_spent;
  r.integrator_steps = integrator.getNumStepsTaken();
  r.measured_steps = measured;
  for (std::size_t j = 0; j < saturated.size(); ++j)
    if (saturated[j] > 0)
      r.saturated_joints.emplace_back(m.d.joints[j].name,
                                      static_cast<double>(saturated[j]) / std::max(1L, measured));
  r.force_evaluations = integrator.getNumRealizations();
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

}  // namespace gridwalk::sim
