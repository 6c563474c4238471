#include "gridwalk/loco/leg_ik.hpp"

#include <cmath>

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

LegGeometry read_leg(RobotModel& model, const std::string& prefix) {
  static const char* kNames[6] = {"HIP_Y", "HIP_R", "HIP_P", "KNEE", "ANKLE_P", "ANKLE_R"};
  static const Eigen::Vector3d kAxes[6] = {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                                           Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitY(),
                                           Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX()};
  LegGeometry leg;
  for (int i = 0; i < 6; ++i) {
    leg.names[i] = prefix + kNames[i];
    leg.joints[i] = model.require_joint(leg.names[i]);
  }
  leg.sole_link = model.link_index(prefix + "SOLE");
  const int foot = model.link_index(model.joints()[leg.joints[5]].child_link);
  if (leg.sole_link < 0) leg.sole_link = foot;
  // Measure the geometry at the zero posture with Simbody's kinematics.
  Posture p = model.zero_posture();
  for (int j : leg.joints) p.q[j] = 0;
  model.set_posture(p);
  const int root = model.link_index(model.root_link());
  const Eigen::Isometry3d X_WR = model.link_pose(root);
  Eigen::Vector3d origin[6];
  for (int i = 0; i < 6; ++i) {
    const Eigen::Isometry3d X =
        model.link_pose(model.link_index(model.joints()[leg.joints[i]].child_link));
    origin[i] = X.translation();
  }
  auto fail = [&](const std::string& what) {
    throw InputError("robot " + model.source() + ": leg " + prefix +
                     " does not fit the analytic leg IK: " + what);
  };
  // Joint axes: move each joint a little and see which way the next point turns.
  for (int i = 0; i < 6; ++i) {
    Posture q = p;
    q.q[leg.joints[i]] = 1e-3;
    model.set_posture(q);
    const Eigen::Isometry3d X1 =
        model.link_pose(model.link_index(model.joints()[leg.joints[i]].child_link));
    model.set_posture(p);
    const Eigen::Isometry3d X0 =
        model.link_pose(model.link_index(model.joints()[leg.joints[i]].child_link));
    const Eigen::AngleAxisd d(X0.linear().transpose() * X1.linear());
    const Eigen::Vector3d axis = X0.linear() * d.axis() * (d.angle() > 0 ? 1.0 : -1.0);
    if ((axis - kAxes[i]).norm() > 1e-6) {
      fail(leg.names[i] + " turns about (" + format_number(axis.x()) + ", " +
           format_number(axis.y()) + ", " + format_number(axis.z()) +
           ") at the zero posture (expected the " +
           (i == 0               ? "z"
            : (i == 1 || i == 5) ? "x"
                                 : "y") +
           " axis)");
    }
  }
  model.set_posture(p);
  if ((origin[1] - origin[0]).norm() > 1e-6 || (origin[2] - origin[0]).norm() > 1e-6)
    fail("the hip axes do not intersect");
  if ((origin[5] - origin[4]).norm() > 1e-6) fail("the ankle axes do not intersect");
  const Eigen::Vector3d thigh = origin[3] - origin[2], shank = origin[4] - origin[3];
  if (std::hypot(thigh.x(), thigh.y()) > 1e-6 || thigh.z() >= 0)
    fail("the knee is not straight below the hip");
  if (std::hypot(shank.x(), shank.y()) > 1e-6 || shank.z() >= 0)
    fail("the ankle is not straight below the knee");
  leg.thigh = -thigh.z();
  leg.shank = -shank.z();
  leg.hip_in_root = X_WR.inverse() * origin[0];
  const Eigen::Isometry3d X_WFoot = model.link_pose(foot);
  const Eigen::Isometry3d X_WSole = model.link_pose(leg.sole_link);
  if ((X_WFoot.linear() - X_WR.linear()).norm() > 1e-9 ||
      (X_WSole.linear() - X_WR.linear()).norm() > 1e-9) {
    fail("the foot and sole frames are not aligned with the root at the zero posture");
  }
  leg.sole_in_ankle = X_WFoot.inverse() * X_WSole.translation();
  return leg;
}

bool solve_leg(const LegGeometry& leg, const RobotModel& model, const Eigen::Isometry3d& X_WRoot,
               const Eigen::Isometry3d& X_WSole, std::array<double, 6>* out, std::string* why) {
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
  for (int i = 0; i < 6; ++i) {
    const JointInfo& j = model.joints()[leg.joints[i]];
    const double v = (*out)[i];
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

}  // namespace gridwalk::loco
