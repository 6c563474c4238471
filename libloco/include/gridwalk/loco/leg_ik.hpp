#pragma once
/// @file
/// Inverse kinematics of a 6-joint leg. Analytic where the leg is built as HRP-2's: hip yaw,
/// roll, pitch (axes intersecting at the hip), knee pitch, ankle pitch and roll (intersecting at
/// the ankle) (Kajita et al., "Introduction to Humanoid Robotics", 2.5); numerical otherwise
/// (damped least squares on Simbody's Jacobians), for any six joints from the root to the sole.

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
  /// The sole frame in the sole link's frame (identity where the link is the sole).
  Eigen::Isometry3d X_LinkSole = Eigen::Isometry3d::Identity();
  /// Whether the analytic solution applies; otherwise solve_leg is numerical, and
  /// not_analytic says why (the hip's or ankle's axes, their order, ...).
  bool analytic = true;
  std::string not_analytic;
  /// Where the numerical solution starts: the joints at zero, the knee bent.
  std::array<double, 6> seed{};
};

/// Options of the numerical solution.
struct NumericalIkOptions {
  int max_iterations = 100;
  double tolerance_m = 1e-6, tolerance_rad = 1e-6;  //!< converged below both
  double damping = 1e-3;  //!< Levenberg-Marquardt's lambda to start with [m]
};

/// Reads a leg whose joints are named <prefix>HIP_Y, HIP_R, HIP_P, KNEE, ANKLE_P, ANKLE_R and
/// whose sole frame is <prefix>SOLE (e.g. prefix "LLEG_"), built as the analytic IK needs.
/// @throws InputError naming the missing joint or the part of the structure that does not fit.
LegGeometry read_leg(const RobotModel& model, const std::string& prefix);

/// Reads any leg: six joints from the root to the foot, in that order (the fourth the knee),
/// and the sole frame: X_LinkSole in sole_link. Analytic where the structure allows it.
/// @throws InputError naming `what` and the joint or link that is missing or not on one chain.
LegGeometry read_leg(const RobotModel& model, const std::array<std::string, 6>& joints,
                     const std::string& sole_link, const Eigen::Isometry3d& X_LinkSole,
                     const std::string& what);

/// The six joint angles for a root (waist) pose and a sole pose, both in the world frame.
/// Returns false, with `why` naming the problem (out of reach by how much, or which joint leaves
/// its limits and by how much), when there is no solution within the limits; q is then the
/// unclamped solution (or the nearest stretched one when out of reach). Numerical where the leg
/// is not analytic, in `work` (its posture is changed; the analytic solution only reads its
/// model).
bool solve_leg(const LegGeometry& leg, RobotState& work, const Eigen::Isometry3d& X_WRoot,
               const Eigen::Isometry3d& X_WSole, std::array<double, 6>* q, std::string* why);
/// The closed form (the leg must be analytic).
bool solve_leg_analytic(const LegGeometry& leg, const RobotModel& model,
                        const Eigen::Isometry3d& X_WRoot, const Eigen::Isometry3d& X_WSole,
                        std::array<double, 6>* q, std::string* why);
/// Damped least squares from leg.seed, limits checked at the end as the closed form does; the
/// kinematics computed in `work` (its posture is changed).
bool solve_leg_numerical(const LegGeometry& leg, RobotState& work, const Eigen::Isometry3d& X_WRoot,
                         const Eigen::Isometry3d& X_WSole, std::array<double, 6>* q,
                         std::string* why,
                         const NumericalIkOptions& options = NumericalIkOptions());

}  // namespace gridwalk::loco
