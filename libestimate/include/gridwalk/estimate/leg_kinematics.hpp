#pragma once
/// @file
/// The soles' poses in the root link's frame from the encoders, through a robot model.

#include <Eigen/Core>

#include "gridwalk/estimate/leg_imu_ekf.hpp"
#include "gridwalk/loco/leg_ik.hpp"
#include "gridwalk/loco/pattern_generator.hpp"
#include "gridwalk/loco/robot_model.hpp"

namespace gridwalk::estimate {

class LegKinematics {
 public:
  /// The legs as the pattern generator reads them (LLEG_ and RLEG_ joints, their SOLE frames).
  /// @throws InputError naming what the model lacks.
  explicit LegKinematics(const loco::RobotModel& model);
  /// Any robot's legs (loco::RobotConfig's): six joints each and the sole frame.
  LegKinematics(const loco::RobotModel& model, const loco::LegJoints& left,
                const loco::LegJoints& right);
  /// Both soles in the root frame for the joint angles q (the model's joint order).
  /// @throws InputError when q has the wrong size. Not for two threads at once (copies are).
  SolesInBase soles(const Eigen::VectorXd& q) const;

 private:
  mutable loco::RobotState state_;  //!< scratch: the posture of the last soles()
  loco::LegGeometry legs_[2];
};

}  // namespace gridwalk::estimate
