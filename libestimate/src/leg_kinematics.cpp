#include "gridwalk/estimate/leg_kinematics.hpp"

#include "gridwalk/core/error.hpp"

namespace gridwalk::estimate {

LegKinematics::LegKinematics(loco::RobotModel& model)
    : model_(model), legs_{loco::read_leg(model, "LLEG_"), loco::read_leg(model, "RLEG_")} {}

SolesInBase LegKinematics::soles(const Eigen::VectorXd& q) const {
  if (q.size() != model_.num_joints())
    throw InputError("leg kinematics: " + std::to_string(q.size()) + " joint angles for a " +
                     std::to_string(model_.num_joints()) + "-joint model");
  loco::Posture p = model_.zero_posture();
  p.X_WB = Eigen::Isometry3d::Identity();
  p.q = q;
  model_.set_posture(p);  // the root at the origin: link poses are in its frame
  return {model_.link_pose(legs_[0].sole_link), model_.link_pose(legs_[1].sole_link)};
}

}  // namespace gridwalk::estimate
