#pragma once
/// @file
/// Step planning from the movable space (paper IV-B): the waist as high as possible; the height
/// of the movable space at the minimum walking width first, then the smallest rate of waist
/// change that fits it, the next waist height and step length from it; then the widest width at
/// that height, and the upper-body posture (trunk twist, arm folding) that fits it.

#include <map>
#include <string>
#include <vector>

#include "gridwalk/loco/movable_space.hpp"
#include "gridwalk/loco/pattern_generator.hpp"
#include "gridwalk/loco/walk_plan.hpp"

namespace gridwalk::loco {

struct PlannerOptions {
  double planning_length_m = 1.0;   //!< the walking planning space: up to this far ahead (paper)
  double clearance_m = 0.04;        //!< kept between the robot and the free space's bounds
  double lateral_sway_m = 0.04;     //!< the upper body's sideways sway while walking, each side
  double step_length_m = 0.25;      //!< a foot's advance past the other at the standard height
  double low_step_length_m = 0.15;  //!< ... at the lowest waist
  double foot_spacing_m = 0.19;     //!< between the soles' centres across the path
  double single_support_s = 0.7, double_support_s = 0.1;
  /// The lowest posture: the mass point this much below the standard one, the trunk bent forward
  /// by the chest pitch (lower levels interpolate).
  double lowest_waist_drop_m = 0.24;
  double lowest_chest_pitch_rad = 0.85;
  std::string chest_pitch_joint = "CHEST_P", chest_yaw_joint = "CHEST_Y";
  /// The narrowest posture: the trunk twisted, the arms folded to these joints.
  double narrow_twist_rad = 1.0;
  std::map<std::string, double> folded_arms = {{"LARM_SHOULDER_R", 0.0},
                                               {"RARM_SHOULDER_R", 0.0},
                                               {"LARM_SHOULDER_P", 0.0},
                                               {"RARM_SHOULDER_P", 0.0}};
  int levels = 20;                   //!< posture levels between the standard and the extremes
  double max_lateral_step_m = 0.08;  //!< sideways shift of the path per step
  double rise_rate = 0.5;            //!< the fastest rise of height or width per metre walked
  double safe_distance_m = 0.15;     //!< a stop leaves this between the robot and what blocks it
  double goal_x_m = 1e9;             //!< the walk ends when the robot reaches this x
  SpaceQuery space;
  /// @throws InputError naming every bad field.
  void validate() const;
};

/// One posture of the family the planner chooses from: a height level (waist down, trunk bent)
/// and a width level (trunk twisted, arms folded).
struct PostureLevel {
  int duck = 0, narrow = 0;
  double waist_height = 0;  //!< z_c
  std::map<std::string, double> upper;
  double width = 0, height = 0;  //!< silhouette [m]
  double front = 0, back = 0;    //!< extents ahead of and behind the mid-soles point [m]
  double left = 0, right = 0;    //!< extents left (+) and right (-) of the mid-soles point [m]
  double step_length = 0;
};

/// The robot where a plan starts: at the start of a step, in double support.
struct PlannerState {
  Eigen::Vector3d left{0, 0.095, 0}, right{0, -0.095, 0};  //!< soles (x, y, yaw)
  Foot next_foot = Foot::kRight;
  int duck = 0, narrow = 0;  //!< the posture level now
};

struct PlannedStep {
  StepSpec spec;
  int duck = 0, narrow = 0;
  double x = 0, y = 0;  //!< the mid-soles point at the end of the step
  double robot_width = 0, robot_height = 0;
  /// The movable space there: the tightest over the robot's extent (height at the robot's
  /// width, width at the robot's height).
  double free_width = 0, free_height = 0;
};

struct StepPlan {
  std::vector<PlannedStep> steps;  //!< ahead, within the planning space
  bool stop = false;               //!< no step can go on: the robot stops standing
  std::string stop_reason;
  bool goal_reached = false;  //!< the steps end at the goal
  /// The movable space along the planning space (for Fig. 13): x, free height at the minimum
  /// width, free width at the planned height.
  std::vector<std::array<double, 3>> profile;
};

class StepPlanner {
 public:
  /// Builds the posture family from the robot (silhouettes of every level).
  /// @throws InputError on bad options or a level the robot cannot stand in.
  StepPlanner(PatternGenerator& generator, const PlannerOptions& options = PlannerOptions());

  /// The steps from `state` on, through the planning space of `space`.
  StepPlan plan(const PlannerState& state, const FreeSpaceGrid& space) const;

  const PostureLevel& level(int duck, int narrow) const;
  int levels() const { return options_.levels; }
  const PlannerOptions& options() const { return options_; }
  /// The largest front and back extents over the family.
  double front() const { return front_; }
  double back() const { return back_; }

 private:
  PlannerOptions options_;
  std::vector<PostureLevel> table_;  // (levels + 1)^2, duck major
  double front_ = 0, back_ = 0;
};

}  // namespace gridwalk::loco
