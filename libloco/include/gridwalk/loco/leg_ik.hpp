#pragma once
/// @file
/// Analytic inverse kinematics of a 6-joint leg: hip yaw, roll, pitch (axes intersecting at the
/// hip), knee pitch, ankle pitch and roll (intersecting at the ankle), as HRP-2's (Kajita et al.,
/// "Introduction to Humanoid Robotics", 2.5).

#include <Eigen/Geometry>
#include <array>
#include <string>

#include "gridwalk/loco/robot_model.hpp"

namespace gridwalk::loco {

/// The leg as IK sees it, read from a model and checked against the structure above.
struct LegGeometry {
  std::array<int, 6>
      joints{};  //!< model joint indices: hip yaw, roll, pitch, knee, ankle pitch, roll
  std::array<std::string, 6> names;
  Eigen::Vector3d hip_in_root = Eigen::Vector3d::Zero();  //!< hip point in the root link frame [m]
  double thigh = 0, shank = 0;                            //!< hip to knee, knee to ankle [m]
  Eigen::Vector3d sole_in_ankle =
      Eigen::Vector3d::Zero();  //!< sole frame origin in the ankle (foot) frame [m]
  int sole_link = -1;           //!< the link whose frame is the sole (or the foot)
};

/// Reads a leg whose joints are named <prefix>HIP_Y, HIP_R, HIP_P, KNEE, ANKLE_P, ANKLE_R and
/// whose sole frame is <prefix>SOLE (e.g. prefix "LLEG_").
/// @throws InputError naming the missing joint or the part of the structure that does not fit.
LegGeometry read_leg(RobotModel& model, const std::string& prefix);

/// The six joint angles for a root (waist) pose and a sole pose, both in the world frame.
/// Returns false, with `why` naming the problem (out of reach by how much, or which joint leaves
/// its limits and by how much), when there is no solution within the limits; q is then the
/// unclamped solution (or the nearest stretched one when out of reach).
bool solve_leg(const LegGeometry& leg, const RobotModel& model, const Eigen::Isometry3d& X_WRoot,
               const Eigen::Isometry3d& X_WSole, std::array<double, 6>* q, std::string* why);

}  // namespace gridwalk::loco
