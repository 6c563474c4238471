#include "gridwalk/estimate/leg_kinematics.hpp"

#include "gridwalk/core/error.hpp"

namespace gridwalk::estimate {
namespace {

loco::LegGeometry leg_of(const loco::RobotModel& model, const loco::LegJoints& leg,
                         const std::string& what) {
  std::string sole = leg.sole_link;
  if (sole.empty()) sole = model.joints()[model.require_joint(leg.joints[5])].child_link;
  return loco::read_leg(model, leg.joints, sole, leg.X_LinkSole, what);
}

}  // namespace

LegKinematics::LegKinematics(const loco::RobotModel& model)
    : state_(model), legs_{loco::read_leg(model, "LLEG_"), loco::read_leg(model, "RLEG_")} {}

LegKinematics::LegKinematics(const loco::RobotModel& model, const loco::LegJoints& left,
                             const loco::LegJoints& right)
    : state_(model), legs_{leg_of(model, left, "left leg"), leg_of(model, right, "right leg")} {}

SolesInBase LegKinematics::soles(const Eigen::VectorXd& q) const {
  if (q.size() != state_.model().num_joints())
    throw InputError("leg kinematics: " + std::to_string(q.size()) + " joint angles for a " +
                     std::to_string(state_.model().num_joints()) + "-joint model");
  loco::Posture p = state_.model().zero_posture();
  p.X_WB = Eigen::Isometry3d::Identity();
  p.q = q;
  state_.set_posture(p);  // the root at the origin: link poses are in its frame
  return {state_.link_pose(legs_[0].sole_link) * legs_[0].X_LinkSole,
          state_.link_pose(legs_[1].sole_link) * legs_[1].X_LinkSole};
}

}  // namespace gridwalk::estimate
