#pragma once
/// @file
/// The whole-body pattern generator of the paper (Fig. 8): step information in; ZMP preview
/// control of the mass point with a changing height; waist and feet trajectories; CoM
/// compensation of the upper-body posture; leg IK; the whole-body posture every 5 ms.

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "gridwalk/loco/leg_ik.hpp"
#include "gridwalk/loco/preview_control.hpp"
#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/loco/walk_plan.hpp"

namespace gridwalk::loco {

/// A leg as the generator drives it: six joints from the root to the foot (the fourth the
/// knee), and the sole frame (X_LinkSole in sole_link; an empty sole_link: the last joint's
/// child link).
struct LegJoints {
  std::array<std::string, 6> joints;
  std::string sole_link;
  Eigen::Isometry3d X_LinkSole = Eigen::Isometry3d::Identity();
};

struct PatternOptions {
  PreviewOptions preview;
  /// The legs (the project's robot's by default; see RobotConfig for others).
  LegJoints left_leg{
      {"LLEG_HIP_Y", "LLEG_HIP_R", "LLEG_HIP_P", "LLEG_KNEE", "LLEG_ANKLE_P", "LLEG_ANKLE_R"},
      "LLEG_SOLE"};
  LegJoints right_leg{
      {"RLEG_HIP_Y", "RLEG_HIP_R", "RLEG_HIP_P", "RLEG_KNEE", "RLEG_ANKLE_P", "RLEG_ANKLE_R"},
      "RLEG_SOLE"};
  /// The standard walking posture's upper body: arms a little out and bent (joints the robot
  /// lacks are left out).
  std::map<std::string, double> standard_upper = {
      {"LARM_SHOULDER_R", 0.20}, {"RARM_SHOULDER_R", -0.20}, {"LARM_ELBOW", -0.30},
      {"RARM_ELBOW", -0.30},     {"LARM_SHOULDER_P", 0.05},  {"RARM_SHOULDER_P", 0.05}};
  bool com_compensation = true;  //!< shift the waist by the CoM error of the upper body (Fig. 8)
  /// Passes of Kajita's second preview stage: the multibody model's ZMP error fed back through the
  /// preview controller to correct the mass point (0: the paper's single mass point only).
  int multibody_passes = 0;
  double standard_height_m = 1.5;              //!< H of eq. 8 - 10
  double camera_vfov_rad = 25.4 * M_PI / 180;  //!< theta of eq. 8 - 10
  std::string camera_link = "CAMERA_L_OPTICAL";
  std::string neck_pitch_joint = "HEAD_P";
  /// With view control, the head also nods down by up to this much, 0.5 (1 - cos(2 pi t / T))
  /// with T = view_nod_period_s, so that the views sweep the floor nearer than the paper's view
  /// direction shows (it covers the heights up to H at D, and the floor only from about D on)
  /// [rad]; 0: the paper's view direction alone.
  double view_nod_rad = 0.0;
  double view_nod_period_s = 1.6;
  /// With view control, a camera lower than the standard posture's also nods up, by
  /// (1 - nod) times the lift (most where the nod down is least): the elevation from the camera
  /// to H this far ahead less that of eq. 9's upper edge, less the same at the standard
  /// posture's camera height (so that standing there is none) [m]. Eq. 9's view reaches H about
  /// D ahead at any camera height, so a ducked camera sees the heights a rise needs only from
  /// further back. 0: off.
  double view_lift_distance_m = 0.0;
  /// With view control, the head may also turn from the path by up to this much, where the upper
  /// body's neck yaw (a step's `upper_body`, the gaze a caller picks) asks for it; the planner's
  /// silhouettes cover the head turned either way by this much [rad]. 0: the neck yaw only undoes
  /// the trunk's twist.
  double view_gaze_max_rad = 0.0;
  /// ... and while turned, the nod goes this much deeper (in proportion to the turn, all of it
  /// at view_gaze_max_rad): a look aside at space behind a board needs its floor [rad].
  double view_gaze_nod_rad = 0.0;
  std::string chest_pitch_joint = "CHEST_P";
  /// With view control, the neck yaw undoes the trunk's twist so that the cameras keep looking
  /// along the path (empty names: off).
  std::string neck_yaw_joint = "HEAD_Y";
  std::string chest_yaw_joint = "CHEST_Y";
  /// The soles' contact rectangle, half its length and width about the sole frame [m] (as the
  /// physics' contact bricks, RobotConfig's soles.half_size); zero: the footprint of the foot's
  /// collision boxes.
  Eigen::Vector2d sole_half_size = Eigen::Vector2d::Zero();
};

enum class Support : std::uint8_t { kDouble = 0, kLeft, kRight };

struct PatternSample {
  double t = 0;
  Eigen::Vector2d zmp_ref = Eigen::Vector2d::Zero();  //!< planned ZMP, world [m]
  CartState com_plan;                                 //!< the mass point (x, y) [m, m/s, m/s^2]
  double z = 0, zdd = 0;                              //!< its height and vertical acceleration
  Eigen::Isometry3d X_WLsole = Eigen::Isometry3d::Identity(),
                    X_WRsole = Eigen::Isometry3d::Identity();
  Support support = Support::kDouble;
  int step = -1;                                        //!< the step under way (-1 standing)
  Eigen::Vector2d com_error = Eigen::Vector2d::Zero();  //!< c_err's horizontal part (world)
  Posture posture;                                      //!< whole body
  /// The joints as the upper-body motions set them, before view control moves the neck and IK the
  /// legs (a continuation starts from them).
  Eigen::VectorXd q_upper;
};

struct Pattern {
  double dt = 0.005;
  std::vector<PatternSample> samples;  //!< samples[i].t = (first_index + i) dt
  std::size_t first_index = 0;
  double zmp_error_max_m = 0;  //!< cart-table ZMP (true moving height) against the plan
  /// The walk's initial posture q_i and its CoM c_i in the waist frame (Fig. 8): c_err is taken
  /// against them for the whole walk, continuations included.
  Posture initial;
  Eigen::Vector3d c_i_local = Eigen::Vector3d::Zero();
};

/// Where a pattern continues an earlier one: the online generation of the gate simulation, which
/// replans the steps ahead at every step. The state of the sample (the mass point and the
/// controller's memory, the soles, the upper body) is kept, so that with the same steps ahead the
/// continuation reproduces the earlier pattern.
struct Continuation {
  const Pattern* pattern = nullptr;
  std::size_t sample = 0;  //!< index into pattern->samples: double support, the height at rest
};

/// Replaces the samples of `base` from the continuation's first one on by it.
/// @throws InputError when `continuation` does not start inside `base`.
void splice(Pattern* base, const Pattern& continuation);

/// A sole's contact rectangle in its sole frame.
struct SoleShape {
  double x_min = -0.1, x_max = 0.1, y_min = -0.05, y_max = 0.05;
};

class PatternGenerator {
 public:
  /// Reads the legs (options.left_leg, right_leg, see read_leg) and the standard walking
  /// posture.
  /// @throws InputError when the model lacks what the generator needs.
  PatternGenerator(const RobotModel& model, const PatternOptions& options = PatternOptions());

  /// @throws InputError naming the step (and the time) when a foot pose is out of reach or needs
  /// a joint beyond its limits, or when the plan names a joint the robot does not have.
  /// With `from`, the plan continues that pattern at that sample: its start soles, height and
  /// posture are the sample's (the plan's are ignored), its times are absolute, and its steps are
  /// those after the sample; multibody passes are not run.
  Pattern generate(const WalkPlan& plan, const Continuation* from = nullptr) const;

  /// The standard walking posture: arms a little out, knees bent so that the robot is about
  /// 1.5 m high (HRP-2's 0.75 m x 1.5 m), feet under the hips, standing at the origin.
  Posture standard_posture() const;
  /// z_c (the mass point's height) of the standard posture [m].
  double standard_waist_height() const;
  /// The top of the collision geometry in the standard posture, the neck straight [m] (0 where
  /// the robot has none): the robot's height, H of the view control (eq. 8 - 10) for a robot
  /// given by its configuration.
  double standard_posture_height() const;
  /// How far ahead of the mid-soles point the view, as walked in the standard posture looking
  /// along the path, first covers every height from z_low_m to z_high_m over its nod: where the
  /// lower edge nodded fully down (view_nod_rad) reaches z_low_m and the upper edge not nodded
  /// reaches z_high_m, from the camera's pose by the kinematics (joint limits included) [m].
  /// Infinity where the upper edge never rises to z_high_m; 0 where the robot has no view
  /// control (no camera link or neck pitch joint).
  double view_cover_distance(double z_low_m, double z_high_m) const;
  /// Standing at the origin with the soles under the hips: the standard upper body with `upper`
  /// over it, the waist placed so that the CoM is at `waist_height` right above the mid-soles
  /// point (as CoM compensation keeps it). @throws InputError naming the leg and joint when the
  /// height is out of reach.
  Posture balanced_posture(double waist_height, const std::map<std::string, double>& upper) const;
  /// The balanced posture as a walk from the standard posture holds it (as the gate simulation
  /// walks): its waist at `waist_height` less the standard posture's CoM offset in the waist
  /// frame, since the pattern keeps the initial offset and compensates the upper body's CoM
  /// shift across only. Ducked, the knees' bend raises the legs' mass towards the waist, so the
  /// waist and the head are higher than in the balanced posture (the project's robot: 0.03 m at
  /// its lowest; the planner's silhouettes are of the balanced posture, which the robot walks
  /// only upright). @throws InputError as balanced_posture.
  Posture walked_posture(double waist_height, const std::map<std::string, double>& upper) const;
  /// `p` with its soles staggered along the path as a step leaves them: the left sole `ahead` m
  /// in front of its place in `p`, the right as far behind (negative: the other way round), the
  /// waist and upper body as they are, or moved `sway` m along the path over those soles (as
  /// steps in place sway them toward each support sole). @throws InputError naming the leg
  /// where out of reach.
  Posture staggered_posture(const Posture& p, double ahead, double sway = 0) const;
  /// How far sideways past its hip's standard place a swing sole can land, with the waist (of
  /// the balanced posture at `waist_height`) halfway between the soles, within the legs' reach
  /// and joint limits [m] (the smaller over the two legs; 0 when the soles' standard places are
  /// out of reach). Bisection to 1 mm.
  double lateral_reach(double waist_height) const;
  /// The neck as view control sets it while walking (eq. 8 - 10): its pitch from the camera's
  /// height `camera_height_m`, the chest's pitch in `q` and the camera's mounting pitch, nodded
  /// down by `nod` (0 to 1) of view_nod_rad, and its yaw undoing the chest's twist plus the
  /// neck yaw in `q` (the gaze, clamped to view_gaze_max_rad either way); within the joints'
  /// limits; a camera at or above H aims as it would 1 cm below it (eq. 9 needs it below). Nothing
  /// changes where the robot has no such neck or camera.
  void apply_view_control(Eigen::VectorXd* q, double camera_height_m, double nod) const;
  /// The same for a whole posture, the camera's height from its kinematics.
  void apply_view_control(Posture* posture, double nod) const;
  /// The upper edge's lift of PatternOptions::view_lift_distance_m at a camera height, before
  /// the standard posture's is taken off [rad].
  double upper_edge_lift(double camera_height_m) const;
  /// The upper-body joints of the standard walking posture.
  const std::map<std::string, double>& standard_upper() const { return standard_upper_; }
  const SoleShape& sole() const { return sole_; }
  const PatternOptions& options() const { return options_; }
  /// The legs as read (joint indices, lengths, sole frames).
  const LegGeometry& left_leg() const { return left_; }
  const LegGeometry& right_leg() const { return right_; }
  /// How far the camera's optical axis (z) looks down with every joint at 0 [rad].
  double camera_mount_pitch() const { return view_mount_pitch_; }
  const RobotModel& model() const { return model_; }

 private:
  class Build;  // one pattern's generation, stage by stage
  // Both legs of `p` solved for the soles flat under their hips (at the origin), the waist as
  // `p` has it. @throws InputError "<doing> with the mass point at <z_c> m: <leg> leg: <why>".
  void stand_on_soles(Posture* p, double waist_height, const char* doing) const;
  Posture posture_at(double waist_z, const Eigen::Vector3d& left, const Eigen::Vector3d& right,
                     const std::map<std::string, double>& upper, std::string* why) const;
  RobotModel model_;
  /// The generator's own kinematics (its legs' numerical IK, the CoM of its postures): scratch,
  /// so one generator is not for two threads at once (copies are).
  mutable RobotState state_;
  PatternOptions options_;
  LegGeometry left_, right_;
  SoleShape sole_;
  std::map<std::string, double> standard_upper_;
  double straight_waist_z_ = 0;
  // upper_edge_lift with eq. 9's distance for camera height Hc (below H) already found.
  double lift_over(double Hc, double eq9_distance_m) const;
  double view_lift_standard_ = 0;  // upper_edge_lift at the standard posture's camera height
  // View control's camera link and neck and chest joints (-1: the robot has none), found once.
  int view_camera_ = -1, view_neck_ = -1, view_chest_p_ = -1, view_neck_y_ = -1, view_chest_y_ = -1;
  /// How far the camera's optical axis looks down with the trunk and neck straight [rad] (its
  /// mounting: 0 for the project's robot, 30 deg for JVRC-1's).
  double view_mount_pitch_ = 0;
};

/// The ZMP computed back from the multibody model (Simbody inverse dynamics along the joint
/// trajectory, rates by central differences) and its margin to the support polygon's edges
/// (positive inside, negative outside).
struct MultibodyZmp {
  std::vector<Eigen::Vector2d> zmp;
  std::vector<double> margin;
  double error_max_m = 0;  //!< against the planned ZMP
  double min_margin_m = 0;
};
MultibodyZmp multibody_zmp(const RobotModel& model, const Pattern& pattern, const SoleShape& sole);

/// Signed distance from p to the edges of the convex support polygon of the sample [m].
double support_margin(const PatternSample& s, const SoleShape& sole, const Eigen::Vector2d& p);
/// The same for any set of sole poses (the convex hull of their rectangles).
double support_margin(const std::vector<Eigen::Isometry3d>& soles, const SoleShape& sole,
                      const Eigen::Vector2d& p);

}  // namespace gridwalk::loco
