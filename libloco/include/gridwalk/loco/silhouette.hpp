#pragma once
/// @file
/// The robot's silhouette across and above its path: what the step planner fits into the
/// movable space.

#include <map>

#include "gridwalk/loco/robot_model.hpp"

namespace gridwalk::loco {

struct Silhouette {
  double width = 0;   //!< extent across the heading (along the heading's left axis) [m]
  double height = 0;  //!< highest point above the floor z = 0 [m]
  double left = 0,
         right = 0;  //!< extents left (+) and right (-) of the heading line through the root [m]
  double front = 0, back = 0;  //!< extents ahead of and behind the root along the heading [m]
};

/// The bounding extents of every collision box of the model at `posture`, in the frame of the
/// heading `yaw` (rotation about the world z axis) through the root link's origin.
Silhouette silhouette(const RobotModel& model, const Posture& posture, double yaw);
/// The same at the state's posture (no kinematics computed again).
Silhouette silhouette(const RobotState& state, double yaw);

/// The robot's height along the heading `yaw`: bins `bin_m` long, bin k holding what lies from
/// k * bin_m to (k + 1) * bin_m ahead of the world frame's origin; each the highest point above
/// the floor of the collision geometry over the bin, every box cut into `pieces` along each of
/// its axes (a piece counts in every bin its extent along the heading touches). Bins nothing
/// reaches are absent.
/// @throws InputError when bin_m is not positive or pieces < 1.
std::map<int, double> height_bins(const RobotState& state, double yaw, double bin_m,
                                  int pieces = 4);

}  // namespace gridwalk::loco
