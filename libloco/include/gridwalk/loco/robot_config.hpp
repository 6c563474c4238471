#pragma once
/// @file
/// A humanoid's configuration beside its URDF (`--robot-config FILE`): which joints are each
/// leg's, the soles' frames, the stereo cameras' frames, the trunk and neck joints that bend and
/// twist, the standard walking posture and the folded arms, the lowest posture, the servo gains.
/// The project's robot has one too (datasets/robots/gridwalker.yaml: today's defaults).
///
/// ```yaml
/// legs:
///   left:  {joints: [HIP_Y, HIP_R, HIP_P, KNEE, ANKLE_P, ANKLE_R], sole: LLEG_SOLE,
///           sole_offset: [0, 0, -0.1]}   # the sole frame in the sole link [m] (optional)
///   right: {...}
/// cameras: {left: CAMERA_L_OPTICAL, right: CAMERA_R_OPTICAL,  # optical frames: x right,
///           width: 616, height: 472, vfov_deg: 25.4}           # y down, z forward; or hfov_deg
/// trunk: {pitch: CHEST_P, yaw: CHEST_Y}
/// neck: {pitch: HEAD_P, yaw: HEAD_Y}
/// standard_upper: {LARM_SHOULDER_R: 0.2, ...}   # joint: angle [rad]
/// folded_arms: {LARM_SHOULDER_R: 0.0, ...}
/// lowest: {waist_drop: 0.24, chest_pitch: 0.85}  # [m], [rad]
/// steps: {max_step_out: 0.15}  # a sideways step's sole lands at most this much beyond the
///                              # standard spacing [m] (PlannerOptions::max_step_out_m)
/// soles: {half_size: [0.10, 0.04, 0.01],  # the contact bricks, their bottom face at each sole
///                                          # frame (optional: the feet's collision boxes) [m]
///         stiffness: 1e6}                  # their material's stiffness [N/m] (optional:
///                                          # sim::PhysicsOptions::contact_stiffness, 1e5)
/// servo: {kp_leg: 10000, kd_leg: 100, kp_body: 600, kd_body: 12}
/// stabilizer: {gain: 0.5, damping: 0.05}  # the ankles' feedback of the trunk's tilt
///                                         # [rad/rad] and its rate [rad s/rad]
/// ```

#include <map>
#include <string>

#include "gridwalk/loco/pattern_generator.hpp"
#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/loco/step_planner.hpp"

namespace gridwalk::loco {

struct RobotConfig {
  std::string source;  //!< the file it was read from ("(defaults)" for the built-in one)
  LegJoints left_leg, right_leg;
  std::string camera_left_link, camera_right_link;
  /// The stereo images [px] and their vertical field of view [deg]; 0: the simulation's camera
  /// (sim::CameraModel, 616 x 472, 25.4 deg).
  int camera_width_px = 0, camera_height_px = 0;
  double camera_vfov_deg = 0;
  std::string chest_pitch_joint, chest_yaw_joint;  //!< empty: none
  std::string neck_pitch_joint, neck_yaw_joint;    //!< empty: none
  std::map<std::string, double> standard_upper, folded_arms;
  double lowest_waist_drop_m = 0, lowest_chest_pitch_rad = 0;
  /// Sideways steps: the widest a swing sole lands beyond the standard spacing [m]
  /// (PlannerOptions::max_step_out_m).
  double max_step_out_m = 0;
  double kp_leg = 0, kd_leg = 0, kp_body = 0, kd_body = 0;  //!< [N m/rad], [N m s/rad]
  /// The physics' ankle stabilizer (sim::PhysicsOptions): [rad/rad], [rad s/rad].
  double stabilizer_gain = 0, stabilizer_damping = 0;
  /// The soles' contact bricks' half sizes [m] (zero: the feet's collision boxes).
  Eigen::Vector3d sole_half_size = Eigen::Vector3d::Zero();
  /// The soles' material stiffness (sim::PhysicsOptions::contact_stiffness) [N/m]; 0: the
  /// physics' default. Narrow soles need it stiffer: standing on one sole, the contact's springs
  /// must hold the robot's weight from tipping it over the sole's edge (sim::WalkSimulator
  /// checks it).
  double sole_stiffness_n_per_m = 0;

  /// The project's robot's (the options' defaults).
  static RobotConfig defaults();
  /// Reads a configuration file; keys it lacks keep defaults()' values.
  /// @throws InputError naming the file, the key and the value.
  static RobotConfig load(const std::string& path);
  static RobotConfig parse(const std::string& yaml_text, const std::string& source);
  /// Every name against the robot: a joint or link it lacks, a value outside a joint's limits.
  /// @throws InputError naming the file, the field and the value (every bad field at once).
  void check(const RobotModel& model) const;
  /// Into the generator's and the planner's options.
  void apply(PatternOptions* pattern) const;
  /// ... and H of the view control (eq. 8 - 10, the robot's height) the standard posture's top
  /// for `model`, to a centimetre (1.50 m for the project's robot, the default; 1.65 m for
  /// JVRC-1).
  void apply(PatternOptions* pattern, const RobotModel& model) const;
  void apply(PlannerOptions* planner) const;
};

}  // namespace gridwalk::loco
