#include "gridwalk/loco/leg_ik.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include "gridwalk/core/error.hpp"

namespace gridwalk::loco {
namespace {

Eigen::Matrix3d rot_x(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
}
Eigen::Matrix3d rot_y(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
}

}  // namespace

LegGeometry read_leg(const RobotModel& model, const std::string& prefix) {
  static const char* kNames[6] = {"HIP_Y", "HIP_R", "HIP_P", "KNEE", "ANKLE_P", "ANKLE_R"};
  std::array<std::string, 6> names;
  for (int i = 0; i < 6; ++i) names[static_cast<std::size_t>(i)] = prefix + kNames[i];
  for (const std::string& n : names) model.require_joint(n);
  std::string sole = prefix + "SOLE";
  if (model.link_index(sole) < 0) sole = model.joints()[model.require_joint(names[5])].child_link;
  LegGeometry leg = read_leg(model, names, sole, Eigen::Isometry3d::Identity(), "leg " + prefix);
  if (!leg.analytic)
    throw InputError("robot " + model.source() + ": leg " + prefix +
                     " does not fit the analytic leg IK: " + leg.not_analytic);
  return leg;
}

LegGeometry read_leg(const RobotModel& model, const std::array<std::string, 6>& joints,
                     const std::string& sole_link, const Eigen::Isometry3d& X_LinkSole,
                     const std::string& what) {
  static const Eigen::Vector3d kAxes[6] = {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                                           Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitY(),
                                           Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX()};
  const std::string where = "robot " + model.source() + ": " + what;
  LegGeometry leg;
  for (int i = 0; i < 6; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    leg.names[k] = joints[k];
    leg.joints[k] = model.joint_index(joints[k]);
    if (leg.joints[k] < 0) throw InputError(where + ": no joint " + joints[k] + " in the robot");
    for (int j = 0; j < i; ++j)
      if (leg.joints[static_cast<std::size_t>(j)] == leg.joints[k])
        throw InputError(where + ": joint " + joints[k] + " is named twice");
  }
  leg.sole_link = model.link_index(sole_link);
  if (leg.sole_link < 0) throw InputError(where + ": no link " + sole_link + " for the sole");
  leg.X_LinkSole = X_LinkSole;
  const int foot = model.link_index(model.joints()[leg.joints[5]].child_link);
  // Measure the geometry at the zero posture with Simbody's kinematics.
  Posture p = model.zero_posture();
  for (int j : leg.joints) p.q[j] = 0;
  RobotState state(model, p);
  const int root = model.link_index(model.root_link());
  const Eigen::Isometry3d X_WR = state.link_pose(root);
  Eigen::Vector3d origin[6];
  int child[7];
  for (int i = 0; i < 6; ++i) {
    child[i] = model.link_index(model.joints()[leg.joints[static_cast<std::size_t>(i)]].child_link);
    origin[i] = state.link_pose(child[i]).translation();
  }
  child[6] = leg.sole_link;
  // One chain from the root to the sole, in this order: each joint moves the next one's link and
  // the sole, and not the link of the one before.
  auto moves = [&](int joint, int link) {
    const Eigen::Isometry3d X0 = state.link_pose(link);
    Posture q = p;
    q.q[joint] = 1e-3;
    state.set_posture(q);
    const Eigen::Isometry3d X1 = state.link_pose(link);
    state.set_posture(p);
    return (X1.translation() - X0.translation()).norm() + (X1.linear() - X0.linear()).norm() > 1e-9;
  };
  for (int i = 0; i < 6; ++i) {
    const int j = leg.joints[static_cast<std::size_t>(i)];
    if (!moves(j, leg.sole_link))
      throw InputError(where + ": joint " + joints[static_cast<std::size_t>(i)] +
                       " does not move the sole link " + sole_link);
    if (i < 5 && !moves(j, child[i + 1]))
      throw InputError(where + ": joint " + joints[static_cast<std::size_t>(i)] +
                       " does not come before " + joints[static_cast<std::size_t>(i + 1)] +
                       " on the chain to the sole (the joints go from the root to the foot)");
  }
  leg.hip_in_root = X_WR.inverse() * origin[0];
  leg.thigh = (origin[3] - origin[2]).norm();
  leg.shank = (origin[4] - origin[3]).norm();
  // The numerical solution's start: the knee bent.
  const JointInfo& knee = model.joints()[leg.joints[3]];
  const double bend = knee.upper >= 0.3 ? 0.3 : (knee.lower <= -0.3 ? -0.3 : 0.0);
  leg.seed = {0, 0, 0, bend, 0, 0};
  // The analytic solution's structure (HRP-2's).
  auto not_analytic = [&](const std::string& why) {
    leg.analytic = false;
    leg.not_analytic = why;
    return leg;
  };
  // Joint axes: move each joint a little and see which way its link turns.
  for (int i = 0; i < 6; ++i) {
    Posture q = p;
    q.q[leg.joints[static_cast<std::size_t>(i)]] = 1e-3;
    state.set_posture(q);
    const Eigen::Isometry3d X1 = state.link_pose(child[i]);
    state.set_posture(p);
    const Eigen::Isometry3d X0 = state.link_pose(child[i]);
    const Eigen::AngleAxisd d(X0.linear().transpose() * X1.linear());
    const Eigen::Vector3d axis = X0.linear() * d.axis() * (d.angle() > 0 ? 1.0 : -1.0);
    if ((axis - kAxes[i]).norm() > 1e-6) {
      return not_analytic(joints[static_cast<std::size_t>(i)] + " turns about (" +
                          format_number(axis.x()) + ", " + format_number(axis.y()) + ", " +
                          format_number(axis.z()) + ") at the zero posture (expected the " +
                          (i == 0               ? "z"
                           : (i == 1 || i == 5) ? "x"
                                                : "y") +
                          " axis)");
    }
  }
  if ((origin[1] - origin[0]).norm() > 1e-6 || (origin[2] - origin[0]).norm() > 1e-6)
    return not_analytic("the hip axes do not intersect");
  if ((origin[5] - origin[4]).norm() > 1e-6) return not_analytic("the ankle axes do not intersect");
  const Eigen::Vector3d thigh = origin[3] - origin[2], shank = origin[4] - origin[3];
  if (std::hypot(thigh.x(), thigh.y()) > 1e-6 || thigh.z() >= 0)
    return not_analytic("the knee is not straight below the hip");
  if (std::hypot(shank.x(), shank.y()) > 1e-6 || shank.z() >= 0)
    return not_analytic("the ankle is not straight below the knee");
  leg.thigh = -thigh.z();
  leg.shank = -shank.z();
  const Eigen::Isometry3d X_WFoot = state.link_pose(foot);
  const Eigen::Isometry3d X_WSole = state.link_pose(leg.sole_link) * X_LinkSole;
  if ((X_WFoot.linear() - X_WR.linear()).norm() > 1e-9 ||
      (X_WSole.linear() - X_WR.linear()).norm() > 1e-9) {
    return not_analytic(
        "the foot and sole frames are not aligned with the root at the zero posture");
  }
  leg.sole_in_ankle = X_WFoot.inverse() * X_WSole.translation();
  return leg;
}

bool solve_leg(const LegGeometry& leg, RobotState& work, const Eigen::Isometry3d& X_WRoot,
               const Eigen::Isometry3d& X_WSole, std::array<double, 6>* q, std::string* why) {
  return leg.analytic ? solve_leg_analytic(leg, work.model(), X_WRoot, X_WSole, q, why)
                      : solve_leg_numerical(leg, work, X_WRoot, X_WSole, q, why);
}

namespace {

// Whether q is within the leg's limits; why names the first joint that is not.
bool within_limits(const LegGeometry& leg, const RobotModel& model, const std::array<double, 6>& q,
                   std::string* why) {
  for (int i = 0; i < 6; ++i) {
    const JointInfo& j = model.joints()[leg.joints[static_cast<std::size_t>(i)]];
    const double v = q[static_cast<std::size_t>(i)];
    if (v < j.lower - 1e-9 || v > j.upper + 1e-9) {
      if (why) {
        const bool low = v < j.lower;
        *why = j.name + " = " + format_number(v) + " rad is " +
               (low ? "below its lower" : "above its upper") + " limit " +
               format_number(low ? j.lower : j.upper) + " by " +
               format_number(low ? j.lower - v : v - j.upper) + " rad";
      }
      return false;
    }
  }
  return true;
}

Eigen::Vector3d log_rotation(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

}  // namespace

bool solve_leg_numerical(const LegGeometry& leg, RobotState& work, const Eigen::Isometry3d& X_WRoot,
                         const Eigen::Isometry3d& X_WSole, std::array<double, 6>* out,
                         std::string* why, const NumericalIkOptions& o) {
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  const RobotModel& model = work.model();
  Posture P = model.zero_posture();
  P.X_WB = X_WRoot;
  auto pose_at = [&](const std::array<double, 6>& v) {
    for (int i = 0; i < 6; ++i)
      P.q[leg.joints[static_cast<std::size_t>(i)]] = v[static_cast<std::size_t>(i)];
    work.set_posture(P);
    return Eigen::Isometry3d(work.link_pose(leg.sole_link) * leg.X_LinkSole);
  };
  auto error_of = [&](const Eigen::Isometry3d& X) {
    Vector6 e;
    e.head<3>() = X_WSole.translation() - X.translation();
    e.tail<3>() = log_rotation(X_WSole.linear() * X.linear().transpose());
    return e;
  };
  // The sole frame's Jacobian (world: linear, angular) over the leg's joints from Simbody's
  // station Jacobians: at the sole's origin, and at points one metre along its x and y (their
  // differences are w x u and w x v, which give w).
  auto jacobian = [&]() {
    const Eigen::Isometry3d X_WL = work.link_pose(leg.sole_link);
    const Eigen::Vector3d p0 = leg.X_LinkSole.translation();
    const Eigen::Vector3d ex = leg.X_LinkSole.linear().col(0), ey = leg.X_LinkSole.linear().col(1);
    const Eigen::MatrixXd J0 = work.point_jacobian(leg.sole_link, p0);
    const Eigen::MatrixXd Jx = work.point_jacobian(leg.sole_link, p0 + ex) - J0;
    const Eigen::MatrixXd Jy = work.point_jacobian(leg.sole_link, p0 + ey) - J0;
    const Eigen::Vector3d u = X_WL.linear() * ex, v = X_WL.linear() * ey, n = u.cross(v);
    Eigen::Matrix<double, 6, 6> J;
    for (int i = 0; i < 6; ++i) {
      const int c = 6 + leg.joints[static_cast<std::size_t>(i)];
      const Eigen::Vector3d d1 = Jx.col(c), d2 = Jy.col(c);
      J.block<3, 1>(0, i) = J0.col(c);
      J.block<3, 1>(3, i) = d2.dot(n) * u - d1.dot(n) * v + d1.dot(v) * n;
    }
    return J;
  };
  // Each step's angles wrapped into (-pi, pi] and, when `clamp`, into the joints' limits.
  auto settle = [&](std::array<double, 6>* v, bool clamp) {
    for (int i = 0; i < 6; ++i) {
      double& a = (*v)[static_cast<std::size_t>(i)];
      a = std::remainder(a, 2 * M_PI);
      if (clamp) {
        const JointInfo& j = model.joints()[leg.joints[static_cast<std::size_t>(i)]];
        a = std::clamp(a, j.lower, j.upper);
      }
    }
  };
  auto done = [&](const Vector6& e) {
    return e.head<3>().norm() < o.tolerance_m && e.tail<3>().norm() < o.tolerance_rad;
  };
  // Levenberg-Marquardt from x: true when it reaches the pose.
  auto descend = [&](std::array<double, 6>* x, bool clamp, Vector6* e_out) {
    Vector6 e = error_of(pose_at(*x));
    double cost = e.squaredNorm(), lambda = o.damping;
    for (int it = 0; it < o.max_iterations && !done(e); ++it) {
      const Eigen::Matrix<double, 6, 6> J = jacobian();
      const Vector6 dq = J.transpose() * (J * J.transpose() +
                                          lambda * lambda * Eigen::Matrix<double, 6, 6>::Identity())
                                             .ldlt()
                                             .solve(e);
      std::array<double, 6> y = *x;
      for (int i = 0; i < 6; ++i) y[static_cast<std::size_t>(i)] += dq(i);
      settle(&y, clamp);
      const Vector6 e_new = error_of(pose_at(y));
      if (e_new.squaredNorm() < cost) {
        *x = y;
        e = e_new;
        cost = e.squaredNorm();
        lambda = std::max(lambda / 4, 1e-9);
      } else {
        lambda *= 4;
        if (lambda > 1e6) break;  // no way down from here
        pose_at(*x);              // the Jacobian at x again
      }
    }
    *e_out = e;
    return done(e);
  };
  // Within the limits first; where that does not reach the pose, without them: a pose that is
  // reached then needs a joint beyond its limits (named as the closed form names it).
  // From the leg's seed, then (where the limits stop the descent short) from the knee at a
  // quarter, half and three quarters of its range, and the hip's first joint turned either way.
  std::vector<std::array<double, 6>> seeds = {leg.seed};
  const JointInfo& knee = model.joints()[leg.joints[3]];
  const JointInfo& hip = model.joints()[leg.joints[0]];
  for (const double f : {0.25, 0.5, 0.75}) {
    std::array<double, 6> k = leg.seed;
    const double lo = std::max(knee.lower, -M_PI), hi = std::min(knee.upper, M_PI);
    k[3] = lo + f * (hi - lo);
    seeds.push_back(k);
    for (const double turn : {-0.5, 0.5}) {
      std::array<double, 6> t = k;
      t[0] = std::clamp(turn, hip.lower, hip.upper);
      seeds.push_back(t);
    }
  }
  std::array<double, 6> x = leg.seed;
  Vector6 e;
  double best = std::numeric_limits<double>::infinity();
  for (const std::array<double, 6>& start : seeds) {
    std::array<double, 6> y = start;
    settle(&y, true);
    Vector6 ey;
    if (descend(&y, true, &ey)) {
      *out = y;
      return true;
    }
    if (ey.squaredNorm() < best) {
      best = ey.squaredNorm();
      x = y;
      e = ey;
    }
  }
  std::array<double, 6> free = x;
  Vector6 e_free;
  const bool reached = descend(&free, false, &e_free);
  *out = reached ? free : x;
  if (!reached) {
    if (why)
      *why =
          "the sole is out of reach: " + format_number(std::round(e.head<3>().norm() * 1e4) / 10) +
          " mm and " + format_number(std::round(e.tail<3>().norm() * 180 / M_PI * 1e3) / 1e3) +
          " deg from it at the nearest (numerical IK)";
    return false;
  }
  return within_limits(leg, model, free, why);
}

bool solve_leg_analytic(const LegGeometry& leg, const RobotModel& model,
                        const Eigen::Isometry3d& X_WRoot, const Eigen::Isometry3d& X_WSole,
                        std::array<double, 6>* out, std::string* why) {
  if (!leg.analytic) throw InputError("leg " + leg.names[0] + "...: " + leg.not_analytic);
  const double A = leg.thigh, B = leg.shank;
  const Eigen::Matrix3d R1 = X_WRoot.linear(), R7 = X_WSole.linear();
  const Eigen::Vector3d p1 = X_WRoot.translation();
  const Eigen::Vector3d p7 = X_WSole * (-leg.sole_in_ankle);  // the ankle point
  // The hip seen from the ankle, in the foot frame.
  const Eigen::Vector3d r = R7.transpose() * (p1 + R1 * leg.hip_in_root - p7);
  const double C = r.norm();
  bool ok = true;
  if (C > A + B) {
    if (why)
      *why = "the sole is out of reach by " + format_number(std::round((C - A - B) * 1e4) / 10) +
             " mm (hip to ankle " + format_number(C) + " m, leg " + format_number(A + B) + " m)";
    ok = false;
  } else if (C < std::abs(A - B) + 1e-9) {
    if (why) *why = "the sole is too close to the hip (" + format_number(C) + " m)";
    ok = false;
  }
  const double c5 = std::clamp((C * C - A * A - B * B) / (2 * A * B), -1.0, 1.0);
  const double q5 = std::acos(c5);  // knee, bent forward
  const double q6a = std::asin(std::clamp(A / std::max(C, 1e-9) * std::sin(M_PI - q5), -1.0, 1.0));
  double q7 = std::atan2(r.y(), r.z());  // ankle roll
  if (q7 > M_PI / 2)
    q7 -= M_PI;
  else if (q7 < -M_PI / 2)
    q7 += M_PI;
  const double q6 = -std::atan2(r.x(), (r.z() >= 0 ? 1.0 : -1.0) * std::hypot(r.y(), r.z())) -
                    q6a;  // ankle pitch
  const Eigen::Matrix3d R = R1.transpose() * R7 * rot_x(-q7) * rot_y(-q6 - q5);
  const double q2 = std::atan2(-R(0, 1), R(1, 1));  // hip yaw
  const double cz = std::cos(q2), sz = std::sin(q2);
  const double q3 = std::atan2(R(2, 1), -R(0, 1) * sz + R(1, 1) * cz);  // hip roll
  const double q4 = std::atan2(-R(2, 0), R(2, 2));                      // hip pitch
  *out = {q2, q3, q4, q5, q6, q7};
  if (!ok) return false;
  return within_limits(leg, model, *out, why);
}

}  // namespace gridwalk::loco
