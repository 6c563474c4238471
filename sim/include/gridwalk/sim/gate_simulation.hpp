#pragma once
/// @file
/// The paper's gate simulation (sections IV-B and V) in a closed loop: at every step the head
/// cameras' stereo pair is rendered from the simulated robot, run through libstereo and
/// accumulated into the grid map; the movable space found in the map plans the next steps; the
/// pattern generator continues the walk with them; Simbody walks it. Nothing but the renderer
/// and the contact model reads the scene's geometry.

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "gridwalk/core/tum.hpp"
#include "gridwalk/estimate/leg_imu_ekf.hpp"
#include "gridwalk/loco/pattern_generator.hpp"
#include "gridwalk/loco/step_planner.hpp"
#include "gridwalk/map/dense_map.hpp"
#include "gridwalk/map/stereo_depth.hpp"
#include "gridwalk/map/view_gain.hpp"
#include "gridwalk/odometry/stereo_odometry.hpp"
#include "gridwalk/sim/physics.hpp"
#include "gridwalk/sim/renderer.hpp"
#include "gridwalk/sim/scene.hpp"

namespace gridwalk::sim {

/// Where the robot thinks it is (issue: the closed loop with no ground-truth pose): the camera
/// pose the map takes each view at, the soles the planner starts from.
enum class PoseSource {
  kEstimated,  //!< legs + IMU (estimate::LegImuEkf) corrected by stereo odometry's motion
  kOdometry,   //!< legs + IMU alone
  kTruth,      //!< the simulation's truth (the map at the true camera, plans from the pattern)
};
const char* pose_source_name(PoseSource s);
/// "estimated", "odometry" or "truth". @throws InputError naming the value.
PoseSource parse_pose_source(const std::string& name);

/// Where a view's depths come from: the stereo pair matched (the paper's), or the renderer's
/// true depth at every pixel (an ablation: the loop with perception taken out; rays that hit
/// nothing are free up to the stereo's far limit).
enum class DepthSource {
  kStereo,
  kTruth,
};
const char* depth_source_name(DepthSource s);
/// "stereo" or "truth". @throws InputError naming the value.
DepthSource parse_depth_source(const std::string& name);

struct GateSimOptions {
  std::string robot_urdf;  //!< empty: the project's robot
  /// The map (paper: 3.5 m to 10.5 m ahead, 2 m wide, at 2 cm). Here 12 m long, so that the
  /// walk can go on past the third board at 10 m, and 1.7 m high, not 1.5 m, so that the 1.6 m
  /// openings' tops are in it. Nothing blocks before its near end (a priori free).
  Eigen::Vector3d map_min{3.5, -1.0, 0.0}, map_max{12.0, 1.0, 1.7};
  /// The paper's fixed box (dense, every cell of [map_min, map_max] stored), or a map that grows
  /// with what the views reach (sparse, map::SparseGridMap): its x and y bounds may then be
  /// infinite (its heights may not). The planner and the gaze read the part of either within the
  /// bounds and, along an unbounded axis, as far as the map holds cells; a sparse map inside the
  /// dense one's box gives the same walk, bit for bit. Along x unbounded below, the space is free
  /// a priori up to band_near_m ahead of where the robot starts (what its first views do not
  /// range).
  map::MapLayout map_layout = map::MapLayout::kDense;
  /// Where no goal is given and the map has no far end, the walk ends past the last obstacle the
  /// map shows (GoalRule): cells held occupied within the robot's half width plus
  /// goal_corridor_m of the goal's line count, and the robot's rear ends goal_past_m past the
  /// furthest [m].
  double goal_corridor_m = 0.5;
  double goal_past_m = 0.3;
  double resolution_m = 0.02;
  /// p_thd 80 % (the paper's); the band from 1.7 m to 4 m (the paper: from 2 m), the nearest
  /// the stereo searches: the space right behind a board is in it from closer, so that the
  /// robot sees it through an opening off its path before it is too close to see it at all.
  map::MapOptions map = [] {
    map::MapOptions m;
    m.band_near_m = 1.7;
    return m;
  }();
  int min_observations = 1;  //!< a cell counts as free when observed this often, below p_thd
  int fill_gaps = 3;         //!< see free_space_of (0: off)
  /// Stereo: the paper's matcher; depths searched from 1.7 m to 40 m (the paper: 1 m to 10 m),
  /// so that rays through the openings that end on the far floor still show the space before
  /// them as vacant (the map only takes 1.7 m to 4 m; precision far away does not matter), and so
  /// that the image's left columns where the right image cannot hold the whole disparity range
  /// (which give no depth and clear nothing) are 84 px of disparity wide, not 151; pixels beyond
  /// that range count as far (beyond_range_as_far), lines of sight along depth edges as free
  /// up to the nearer surface (edge_free_space). The background the right camera cannot see
  /// beside a nearer surface's left edge (occlusion_free_space, `--occlusion-free`) stays off:
  /// it maps an opening's right edge true to a cell (OcclusionFreeSpaceTest), but over the
  /// generated courses the robot then passes closer and three of 53 went under 0.02 m
  /// (README, courses).
  map::StereoDepthOptions stereo = [] {
    map::StereoDepthOptions s;
    s.depth_near_m = 1.7;
    s.depth_far_m = 40.0;
    s.beyond_range_as_far = true;
    s.edge_free_space = true;
    return s;
  }();
  CameraModel camera;
  RenderOptions render;
  std::string camera_link = "CAMERA_L_OPTICAL";
  /// The pattern generator's; H of the view control (eq. 8 - 10) is the robot's height plus
  /// 0.15 m here (the paper: the height itself), so that the map sees the space just above the
  /// robot's head, which the planner needs free with its clearance; the head nods 0.12 rad
  /// every 1.6 s (the paper: not), so that the floor right behind a board is seen from where
  /// it is in the depth band (the paper's view shows the floor only from about 3.4 m on), and
  /// 0.1 rad deeper while the gaze turns the head its full 0.3 rad (the floor behind a board,
  /// looked at aside from before it, is nearer than the view's lower edge reaches otherwise).
  loco::PatternOptions pattern = [] {
    loco::PatternOptions p;
    p.standard_height_m = 1.65;
    p.view_nod_rad = 0.12;
    p.view_lift_distance_m = 2.8;
    p.view_gaze_nod_rad = 0.1;
    return p;
  }();
  /// The gaze (beyond the paper): at each step the head turns from the path, by up to
  /// gaze.max_rad, toward the first place within the depth band not seen free on an optimistic
  /// route to the goal (map::choose_gaze; the camera, heading, start, goal, band, heights and
  /// half-width are filled in at each step); 0.3 rad here. 0: the head looks along the path (the
  /// paper's). The zigzag at the paper's spacing needs it (SceneRunTest.AZigzagAtThePapers...).
  map::GazeQuery gaze = [] {
    map::GazeQuery g;
    g.max_rad = 0.3;
    return g;
  }();
  /// The head turns only where the robot's posture is ducked this many levels at most where the
  /// plan starts (the steps planned may duck further; the turned head's planner covers every
  /// level). Ducked, the trunk's pitch tilts the neck's yaw axis and a turn raises the head;
  /// up to 6 of 20 levels (the trunk 0.26 rad forward) the head still turns: after a low beam
  /// the robot walks on a little ducked, and with the head held ahead (0) it never looked aside
  /// at the room beside a block further on (the dev courses: 48 of 53 passable passed, from 46).
  int gaze_max_duck = 6;
  /// true: the gaze's target is the first place not seen free across the route (in sight of
  /// the camera) out to the room the standard posture needs either side (half its width, the
  /// clearance and the sway: map::GazeQuery::swath_half_width_m), not only on the route's line.
  /// Beside a block the route's line is seen free while the strip along the far wall, which a
  /// posture passing there needs, never is: of the 14 courses of seed 505 that stopped wrongly,
  /// 5 pass with it, none touched. false (the default): the route's line alone; with it the head
  /// also turns aside before openings, and four scenes of SceneRunTest and GateSimulationTest
  /// that pass looking ahead stop (the low opening on the path, the zigzag of three boards, the
  /// beam and corridor, three boards with no map box).
  bool gaze_swath = false;
  /// true: where the way is blocked, the head turns toward what the blocked place lacks and was
  /// never seen (loco::StepPlanner::block_look_place: beside a block, the strip along the far
  /// wall), where that lies in the depth band and outside the view along the path (more than
  /// half the camera's horizontal field of view aside), instead of along the route; while the
  /// robot holds short of the place, stepping in place, at any posture (gaze_max_duck aside:
  /// after a low beam the robot holds still ducked). false (the default): the route's gaze
  /// alone. On seed 505's 100 courses it passes as many (63 / 76: one more, one fewer) and two
  /// stopped ones come within 0.02 m of a block (stepping in place with the soles staggered);
  /// without the view's bound the paper's gates stop at an ankle's limit.
  bool gaze_block = false;
  /// The gaze turns by at most this much from one step to the next [rad] (a head swung from
  /// one side to the other within a step, stepping in place, tipped the robot over).
  double gaze_step_rad = 0.15;
  /// The lateral path leads along the gaze's optimistic route to the goal (over space not seen
  /// yet, kept from surfaces; loco::StepPlanner::set_lead) instead of the goal's line: a block
  /// whose room lies across the way is made for from as far as the route shows it, not from
  /// where the seen space first shows the way straight on blocked. false (the default: not
  /// measured alone over a whole seed's courses): the goal's line.
  bool lead_route = false;
  PoseSource pose_source = PoseSource::kEstimated;
  DepthSource depth_source = DepthSource::kStereo;
  estimate::EkfOptions estimator;    //!< its IMU noise: physics.sensors'
  odometry::OdometryOptions vision;  //!< the stereo odometry that corrects it
  /// A view's motion from stereo odometry is taken when its normalised innovation squared (6
  /// degrees of freedom) is below this; its covariance is the odometry's times vision_scale,
  /// with floors of vision_floor_m and vision_floor_rad.
  double vision_gate = 30.0;
  double vision_scale = 1.0;
  double vision_floor_m = 1e-4, vision_floor_rad = 1e-4;
  /// Stereo views per step: one where each step is planned, the others during the step.
  int frames_per_step = 4;
  /// goal_x_m: < 0 (default) is the map's far end less the robot's front and the safe distance;
  /// without a far end, past the last obstacle the map shows (goal_corridor_m).
  loco::PlannerOptions planner;
  /// Simbody as for gridwalk walk, but friction's stick-slip regularisation at 0.02 m/s (0.01 m/s
  /// there): the 3 m walk slips 4.7 mm a step instead of 3.0 mm and runs 1.8 times faster.
  PhysicsOptions physics = [] {
    PhysicsOptions p;
    p.transition_velocity = 0.02;
    return p;
  }();
  double stand_before_s = 1.6;  //!< standing at the start (one preview horizon)
  double stand_after_s = 2.0;   //!< standing at the end (goal reached or stopped)
  double max_time_s = 300;      //!< simulated time limit
  /// Plans in a row whose first step gets no further before the robot stops and says why.
  int max_stalled_steps = 8;
  /// ... where a first step counts as getting further only when it ends at least this much
  /// beyond the furthest one before the count began (a robot stepping in place that creeps a
  /// few millimetres a step, its soles slipping, stalls too) [m]. Sidestepping in place counts
  /// too while each step ends this much further across from where the robot last got further
  /// along than any before (a sidestep toward an opening off the path: stepping back and forth
  /// across does not count).
  double min_progress_m = 0.03;
  /// Where the path is blocked ahead, the robot first walks no nearer to the blocked place than
  /// where its view, over the nod, covers it from the floor's clearance up to the robot's height
  /// and clearance (within the depth band; observe_distance) plus observe_margin_m, and looks
  /// there (the gaze), for up to
  /// max_hold_plans plans in a row while the place stays within 0.3 m (kHoldPlaceTolerance; plans
  /// that hold do not count toward max_stalled_steps); then it walks up to the
  /// planner's safe distance (loco::PlannerOptions::observe_distance_m). Negative: no hold [m].
  double observe_margin_m = 0.25;
  int max_hold_plans = 4;
  /// @throws InputError naming every bad field.
  void validate() const;
};

/// One step as planned (the paper's Fig. 13 green points).
struct StepRecord {
  double t = 0;         //!< when the step starts [s]
  double x = 0, y = 0;  //!< the mid-soles point at its end [m]
  double waist_height_m = 0;
  double robot_width_m = 0, robot_height_m = 0;
  double free_width_m = 0, free_height_m = 0;  //!< the movable space there, from the map
  double free_left_m = 0, free_right_m = 0;    //!< the free run holding the robot there
  int duck = 0, narrow = 0;                    //!< posture levels
  double gaze_rad = 0;  //!< the head's yaw from the path over the step (0: along it)
};

/// The movable space along the path as the map showed it (the paper's Fig. 13 red line): the
/// last estimate of each slice while it was in the planning space.
struct SpaceRecord {
  double x = 0;
  double y = 0;              //!< the path's y there as planned
  double free_height_m = 0;  //!< at the minimum walking width, at the path
  double free_width_m = 0;   //!< at the robot's height then: the free run holding the path
  double left_y_m = 0, right_y_m = 0;  //!< its edges
};

struct StageTimes {
  double render_s = 0, stereo_s = 0, map_s = 0, plan_s = 0, pattern_s = 0, physics_s = 0;
  double vision_s = 0;  //!< stereo odometry (pose source estimated)
};

struct GateSimResult {
  int gates_total = 0, gates_passed = 0;
  bool stopped = false;      //!< stopped in front of something no posture passes
  bool interrupted = false;  //!< ended early by the progress callback
  std::string stop_reason;
  /// Where the planner found the way blocked when it stopped the robot (the slice nothing
  /// passes, or the first it cannot reach) [m]; NaN when no plan stopped it.
  double stop_x_m = std::numeric_limits<double>::quiet_NaN();
  bool goal_reached = false;
  /// The goal at the end (it moves on as the map grows where it follows the map) and how it was
  /// set: "given", "the map's far end" or "past the last obstacle seen".
  double goal_x_m = 0, goal_y_m = 0;
  std::string goal_rule;
  /// Space nearer than this that no view saw counted as free (a growing map's; the box's near
  /// end for the dense box, where everything nearer is free) [m].
  double prior_free_x_m = 0;
  bool fell = false;
  std::string fall_reason;
  int scene_contacts = 0;
  double min_clearance_m = -1;  //!< between the robot's links and any scene body [m]
  double final_x_m = 0;         //!< the simulated robot's root at the end
  /// The simulated robot's links at the end: their rearmost and foremost x [m].
  double final_rear_x_m = 0, final_front_x_m = 0;
  double sim_time_s = 0, wall_time_s = 0;
  int frames = 0;  //!< stereo pairs mapped
  /// The left camera's true pose at each mapped pair (stamp: simulated time [s]).
  std::vector<StampedPose> cameras;
  /// ... and where the robot thought it was (the map's pose of each view), with the root's
  /// estimate and the legs + IMU alone (without vision) at each view.
  std::vector<StampedPose> camera_estimates, base_estimates, base_odometry, base_truth;
  std::string pose_source;
  double camera_position_rmse_m = 0, camera_yaw_error_max_deg = 0;
  double final_position_error_m = 0;           //!< the root's estimate against the truth
  double odometry_final_position_error_m = 0;  //!< the legs + IMU alone's
  int vision_updates = 0, vision_rejected = 0, vision_lost = 0;
  StageTimes times;
  std::vector<StepRecord> steps;
  std::vector<SpaceRecord> space;
  WalkResult physics;     //!< the walk's measurements and 5 ms trace
  loco::Pattern pattern;  //!< the whole pattern walked
};

/// A robot's configuration into the gate simulation's options (its URDF in `model`): the
/// pattern's and the planner's joints, the physics' feet and servos, the left camera's link and
/// the stereo head from the two camera links (the baseline their distance, the images and field
/// of view the configuration's where it gives them), and H of the view control the standard
/// posture's height plus 0.15 m, to a centimetre (1.65 m for the project's robot).
/// @throws InputError naming the field when the cameras are not a rectified pair (the right
/// one beside the left along its x axis, both looking the same way).
void apply_robot_config(const loco::RobotConfig& config, const loco::RobotModel& model,
                        GateSimOptions* options);

/// The map's cells that count as free for the movable space: observed at least
/// `min_observations` times with p below p_thd; space before the map's near end is free a priori.
/// With `fill_gaps`, a cell without a range (Unknown, or observed free too rarely; not Hidden)
/// also counts as free when free cells flank it within `fill_gaps` cells on both sides across
/// the path, or above and below, and no occupied cell touches it: stereo drops pixels along lines
/// of sight that graze depth edges, which leaves streaks one or two cells wide in free space.
/// Cells never seen (OutOfView, Unknown) nearer than `unseen_free_below_x` are free a priori too
/// (a growing map's space before what the first views ranged).
loco::FreeSpaceGrid free_space_of(
    const map::DenseGridMap& map, int min_observations, int fill_gaps = 0,
    double unseen_free_below_x = -std::numeric_limits<double>::infinity());

/// Progress after every step: simulated time, the robot's x, and a line of what happened. It
/// returns false to end the run there (the result then says "interrupted").
using GateProgress = std::function<bool(double t, double x, const std::string& what)>;

class GateSimulation {
 public:
  /// @throws InputError on bad options, robot or scene.
  GateSimulation(const Scene& scene, const GateSimOptions& options);
  ~GateSimulation();
  GateSimResult run(const GateProgress& progress = GateProgress());
  /// The map (dense or sparse, GateSimOptions::map_layout).
  const map::GridMap& map() const;
  const loco::StepPlanner& planner() const;
  /// Whether the goal follows the map (none given, no far end): then planner()'s goal is where it
  /// stands so far.
  bool goal_follows_map() const;
  /// How the goal is set (GateSimResult::goal_rule).
  const std::string& goal_rule() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gridwalk::sim
