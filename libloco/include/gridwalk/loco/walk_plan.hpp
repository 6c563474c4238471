#pragma once
/// @file
/// The step information the pattern generator takes (paper IV-A): per step the waist height z_c,
/// the next foot pose, the single and double support durations and the upper-body posture.

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

namespace gridwalk::loco {

enum class Foot { kLeft, kRight };

struct StepSpec {
  Foot foot = Foot::kRight;                      //!< the foot that moves
  Eigen::Vector3d to = Eigen::Vector3d::Zero();  //!< its sole's x, y [m] and yaw [rad] in the world
  double waist_height =
      0;  //!< z_c, the height of the mass point, reached at the end of the step [m]
  double single_support_s = 0.7;
  double double_support_s = 0.1;
  std::map<std::string, double> upper_body;  //!< joint targets reached over the step [rad]
};

/// A timed upper-body motion: from the joints' values at `start_s` to `joints` over `duration_s`.
struct UpperBodyMotion {
  double start_s = 0, duration_s = 1;
  std::map<std::string, double> joints;
};

struct WalkPlan {
  Eigen::Vector3d left_start{0, 0.095, 0}, right_start{0, -0.095, 0};  //!< x, y, yaw of the soles
  double waist_height = -1;  //!< initial z_c [m]; < 0: the robot's standard walking posture
  std::map<std::string, double> posture;  //!< initial upper-body joints (over the standard posture)
  double stand_before_s = 1.6;            //!< standing before the first step (one preview horizon)
  double stand_after_s = 2.0;
  double step_height = 0.05;  //!< swing foot clearance [m]
  bool view_control = true;   //!< neck pitch from eq. 8 - 10
  std::vector<StepSpec> steps;
  std::vector<UpperBodyMotion> motions;
};

/// Parses a step file (YAML; format in the README). @throws InputError naming `source`, the step
/// and the field: missing fields, negative durations, unknown keys.
WalkPlan parse_walk_plan(const std::string& yaml_text, const std::string& source);
WalkPlan load_walk_plan(const std::string& path);

}  // namespace gridwalk::loco
