#pragma once
/// @file
/// Step planning from the movable space (paper IV-B): the waist as high as possible; the height
/// of the movable space at the minimum walking width first, then the smallest rate of waist
/// change that fits it, the next waist height and step length from it; then the widest width at
/// that height, and the upper-body posture (trunk twist, arm folding) that fits it.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "gridwalk/loco/movable_space.hpp"
#include "gridwalk/loco/pattern_generator.hpp"
#include "gridwalk/loco/walk_plan.hpp"

namespace gridwalk::loco {

/// PlannerOptions::path_slope_columns at most.
constexpr int kMaxPathSlopeColumns = 20;
/// A stop reason's words where most of the cells a posture needs at the blocked place are hidden
/// or never seen rather than seen occupied.
constexpr const char* kNotSeenFreeWords = "the map has not seen that space free";

struct PlannerOptions {
  double planning_length_m = 1.0;  //!< the walking planning space: up to this far ahead (paper)
  double clearance_m = 0.04;       //!< kept between the robot and the free space's bounds
  /// Where the robot already stands nearer the free space's bounds than clearance_m (its soles
  /// land millimetres off the plan, the estimate moves, the map's edges come nearer with more
  /// views), a plan keeps the clearance it has there, in steps of 5 mm, down to clearance_m less
  /// this, and no lower than 0 (the robot steps out of where it is; 0: it stops) [m].
  double recovery_clearance_m = 0.01;
  /// The upper body sways sideways while walking, toward each support sole: by the linear
  /// inverted pendulum's periodic sway at the posture's mass point height z_c (for a ZMP
  /// alternating between soles d to either side of the mid-soles point, every T =
  /// single_support_s + double_support_s: d (1 - 1 / cosh(sqrt(g / z_c) T / 2)), 0.053 m at the
  /// standard waist and spacing, 0.09 m ducked to the lowest with the soles 0.27 m apart), plus
  /// this much more each side (the trunk's roll, the servos' lag) [m].
  double lateral_sway_m = 0.0;
  double step_length_m = 0.25;      //!< a foot's advance past the other at the standard height
  double low_step_length_m = 0.15;  //!< ... at the lowest waist
  double foot_spacing_m = 0.19;     //!< between the soles' centres across the path
  double single_support_s = 0.7, double_support_s = 0.1;
  /// The lowest posture: the mass point this much below the standard one, the trunk bent forward
  /// by the chest pitch (lower levels interpolate).
  double lowest_waist_drop_m = 0.24;
  double lowest_chest_pitch_rad = 0.85;
  /// ... but no lower than where a knee holding the robot's whole weight, standing still on one
  /// leg in that posture, needs more than this share of its effort limit (the URDF's <limit
  /// effort>; none: no bound). The rest is the walk's: the ZMP's swing, the height's change.
  /// JVRC-1 (100 N m knees, 62 kg) walks with its mass point at 0.82 m (the knees at 0.82 of it
  /// standing still) and falls at 0.73 m (1.28).
  double knee_effort_share = 0.85;
  std::string chest_pitch_joint = "CHEST_P", chest_yaw_joint = "CHEST_Y";
  /// The narrowest posture: the trunk twisted, the arms folded to these joints.
  double narrow_twist_rad = 1.0;
  std::map<std::string, double> folded_arms = {{"LARM_SHOULDER_R", 0.0},
                                               {"RARM_SHOULDER_R", 0.0},
                                               {"LARM_SHOULDER_P", 0.0},
                                               {"RARM_SHOULDER_P", 0.0}};
  int levels = 20;  //!< posture levels between the standard and the extremes
  /// Sideways steps: a swing sole lands at most this fraction of the legs' sideways reach
  /// (PatternGenerator::lateral_reach, the smaller at the standard and the lowest waist) further
  /// out than the standard spacing, and no more than max_step_out_m; at least min_foot_gap_m
  /// between the soles' inner edges. The mid-soles point then moves sideways by at most half of
  /// (step out + spacing - the closest spacing) a step.
  double lateral_reach_fraction = 0.2;
  double max_step_out_m = 0.15;
  double min_foot_gap_m = 0.02;
  double rise_rate = 0.5;         //!< the fastest rise of height or width per metre walked
  double safe_distance_m = 0.15;  //!< a stop leaves this between the robot and what blocks it
  /// Where the path is blocked ahead, the robot first walks no nearer than this to the blocked
  /// slice's nearest part (its mid-soles point to the slice less the postures' reach behind
  /// theirs; PlannerState::observe): the cameras map nothing nearer than
  /// their depth band, so a place not seen free that the robot walks up to is never seen. From
  /// there the view turns to it; the caller releases the hold once looking did not open the way
  /// (PlannerState::observe false), and the robot walks up to the safe distance. 0: off (the
  /// robot walks up to the block at once) [m].
  double observe_distance_m = 0.0;
  /// ... and a robot up to this much nearer than that (a step took it past) holds where it is [m].
  double observe_window_m = 0.25;
  /// The goal: the walk ends when the robot reaches x = goal_x_m within goal_tolerance_m, and
  /// stands within goal_lateral_tolerance_m of y = goal_y_m; between boards the path comes back
  /// toward the goal's line y = goal_y_m.
  double goal_x_m = 1e9;
  double goal_y_m = 0.0;
  double goal_tolerance_m = 0.02;  //!< also: how close to a stop the robot comes before it stands
  double goal_lateral_tolerance_m = 0.1;
  /// The lateral path: stations this far apart (or further: path_slope_columns columns' width
  /// over the steepest slope),
  /// up to lookahead_m ahead, across the whole width
  /// of the map; the path turns by at most max_path_slope (dy/dx; no more than a standard step's
  /// sideways shift over its advance, step_length_m).
  /// A path's cost per metre: deviation_weight times the distance from the goal's line, plus
  /// turn_weight times the slope squared, posture_weight times how far the posture is from the
  /// standard one (0 to 1: levels ducked and narrowed over twice the levels), and margin_weight
  /// times the lateral slack short of preferred_slack_m (as a fraction of it). The path that
  /// reaches furthest wins; among those, the cheapest.
  /// Sidestepping in place costs sidestep_weight per metre. A path's end pays what coming back
  /// to the goal's line at the steepest slope would.
  double path_station_m = 0.05;
  int path_slope_columns = 3;  //!< columns a station at the steepest slope
  double lookahead_m = 3.0;
  double max_path_slope = 0.4;
  double deviation_weight = 0.3;
  double turn_weight = 3.0;
  double posture_weight = 2.0;
  double margin_weight = 2.0;
  double preferred_slack_m = 0.1;
  double sidestep_weight = 5.0;
  /// A step moves toward the path's point by the first of these fractions of the way where the
  /// posture as planned fits, or failing that a lower or narrower one.
  std::vector<double> lateral_fractions = {1.0, 0.75, 0.5, 0.25, 0.0};
  int max_in_place_steps = 3;  //!< steps in a row that do not advance end a plan
  /// Where neither the ramps' posture nor a lower or narrower one stands, the step may take any
  /// width at up to this many levels higher (the family's widths are not monotonic: a bent
  /// trunk twisted is wider on one side).
  int relax_levels = 2;
  /// A step that advances while its posture goes down also checks the postures on the way (at
  /// each quarter of the step, the height level between the one it starts and the one it ends
  /// in, rounded toward the start), and where they do not stand the robot goes down in place
  /// first. Without it (the default), a step checks only the posture it ends in over the whole
  /// step. The boxes on the way then overlap the paper's first board up to 0.034 m above its top
  /// less the clearance, but their parts along the path do not (the head is past it first:
  /// PlannerTest.PosturesOnTheWayDown...). Off: in the closed loop it stops more runs than it
  /// helps (README: 24 of 36 gates over the paper's pose sources and seeds against 33, the beam
  /// and corridor not passed, the odometry runs stopped at 3.56 m by an ankle limit).
  bool check_transitions = false;
  /// A step that changes the posture (or sidesteps changing it) also checks the posture half
  /// way between the one it starts in and the one it ends in (levels rounded toward the start)
  /// over the first half of the step (the upper body and the waist move over the whole step);
  /// where it does not stand, the robot changes in place first. Off by default: over the
  /// generated courses it passed no more of them, and came nearer the boards (README, courses
  /// and sweeps); on, a ducked robot before a corridor too narrow for it ducked rises first.
  bool check_start_posture = false;
  /// A step whose mid-soles target is within this of where the robot stands goes straight: its
  /// sole lands the usual spacing from the target (the spacing widened by steering comes back).
  double straight_tolerance_m = 0.005;
  /// The silhouettes' height along the path (opt-in): in bins this long (the collision boxes
  /// cut into pieces; 0.005 to 1 m), neighbouring bins one part while its lowest and highest are
  /// within profile_merge_m (at the highest), each part fitted under the slices it covers. A
  /// posture then stands where its box (the full height over its whole length) does, or else where
  /// each part does: a ducked, bent posture's low back (0.39 m high, 0.3 m behind the soles) stands
  /// under what its head could not. The highest posture at a place is looked for by the boxes
  /// first, by the profiles only where no box stands; a step there reports as its free height the
  /// posture's height plus its smallest headroom over its parts. 0 (the default): the boxes only.
  /// Measured in the closed loop: behind a beam with a corridor after it the robot gets on (to 7.6
  /// m instead of 4.9 m in SceneRunTest.CreepingInFrontOfABlock...), but where a board has a small
  /// opening straight ahead and a passable one beside it, it walks up to the small one and stops
  /// (README).
  double profile_bin_m = 0.0;
  double profile_merge_m = 0.02;
  SpaceQuery space;
  /// @throws InputError naming every bad field.
  void validate() const;
};

/// Part of a posture's silhouette along the path: from back to front of the mid-soles point, as
/// high as height [m].
struct HeightSegment {
  double back = 0, front = 0, height = 0;
};

/// One posture of the family the planner chooses from: a height level (waist down, trunk bent)
/// and a width level (trunk twisted, arms folded).
struct PostureLevel {
  int duck = 0, narrow = 0;
  double waist_height = 0;  //!< z_c
  /// The mass point's height the steps ask the pattern for: z_c less the walked rise
  /// (PatternGenerator::walked_posture's waist over the balanced one's), so that the robot walks
  /// this silhouette, where the legs reach that with the soles staggered and the body swayed
  /// along over them (as steps in place sway it); else less of the rise, by quarters, or z_c.
  double walk_height = 0;
  std::map<std::string, double> upper;
  double width = 0, height = 0;  //!< silhouette [m]
  double front = 0, back = 0;    //!< extents ahead of and behind the mid-soles point [m]
  double left = 0, right = 0;    //!< extents left (+) and right (-) of the mid-soles point [m]
  /// The height along the path, back to front (PlannerOptions::profile_bin_m; empty: 0).
  std::vector<HeightSegment> profile;
  double step_length = 0;
  /// The upper body's sway each side per metre of the support sole's distance across from the
  /// mid-soles point: 1 - 1 / cosh(sqrt(g / z_c) T / 2) (see PlannerOptions::lateral_sway_m).
  double sway_gain = 0;
};

/// The robot where a plan starts: at the start of a step, in double support.
struct PlannerState {
  Eigen::Vector3d left{0, 0.095, 0}, right{0, -0.095, 0};  //!< soles (x, y, yaw)
  Foot next_foot = Foot::kRight;
  int duck = 0, narrow = 0;  //!< the posture level now
  /// Hold short of a blocked path, at PlannerOptions::observe_distance_m, to look at it.
  bool observe = true;
};

struct PlannedStep {
  StepSpec spec;
  int duck = 0, narrow = 0;
  double x = 0, y = 0;  //!< the mid-soles point at the end of the step
  double robot_width = 0, robot_height = 0;
  /// The movable space there: the tightest over the robot's extent (height over the robot's
  /// width with the margins, width at the robot's height with the clearance), and the free run
  /// across the path that holds the robot (its left and right edges).
  double free_width = 0, free_height = 0;
  double free_left = 0, free_right = 0;
};

/// The free space along the path at one slice (for Fig. 13).
struct ProfilePoint {
  double x = 0, y = 0;                         //!< the slice and the path's y there
  double free_height = 0;                      //!< over the narrowest posture's width at the path
  double free_width = 0, left = 0, right = 0;  //!< the run holding the path at the robot's height
};

/// How well a posture stands at one place across the path under an envelope of ceilings.
struct PostureFit {
  bool fits = false;
  int duck = 0, narrow = 0;  //!< the highest level at which a width fits, then the widest there
  /// The free height over the posture's band (margins included) [m].
  double free_height = 0;
  double left = 0, right = 0;  //!< the free run that holds the posture, at its height [m]
  double slack = 0;            //!< lateral room beyond the margins, the smaller side [m]
};

struct PathStation {
  double x = 0, y = 0;  //!< the mid-soles point
  PostureFit fit;
};

/// The lateral path ahead (paper IV-B's movable space, searched across the map's width): where
/// across the path the robot walks, station by station, and how it fits there.
struct LateralPath {
  std::vector<PathStation> stations;  //!< stations[0] where the robot stands
  /// Nothing passes further than the last station: at block_x (the first slice beyond it where
  /// no posture stands anywhere across, or the first it cannot reach), with the free height
  /// (the highest ceiling across) and width (the widest run at the lowest posture's height plus
  /// clearance) there.
  bool blocked = false;
  double block_x = 0, block_free_height = 0, block_free_width = 0;
  /// Every slice up to block_x has room for some posture somewhere across, but none stands
  /// there with its whole extent along the path (the space around it is not free: blocked, or
  /// not seen).
  bool block_has_room = false;
  /// The path's y at x (linear between stations, constant past the ends).
  double y_at(double x) const;
};

/// A step's end along the path and the posture levels it ends in (StepPlanner::step_levels).
struct StepLevels {
  double x_next = 0;
  int duck = 0, narrow = 0;
};

struct StepPlan {
  std::vector<PlannedStep> steps;  //!< ahead, within the planning space
  bool stop = false;               //!< no step can go on: the robot stops standing
  std::string stop_reason;
  /// Where the first step does not advance (a step in place instead, the way open): what fails
  /// for the step ahead, with its numbers (empty where it advances).
  std::string advance_reason;
  bool goal_reached = false;          //!< the steps end at the goal
  /// The robot holds where it can still see the place the path is blocked at (path.block_x),
  /// stepping in place (PlannerOptions::observe_distance_m).
  bool hold = false;
  std::vector<ProfilePoint> profile;  //!< the movable space along the planning space
  LateralPath path;                   //!< as planned from the robot's position
};

class StepPlanner {
 public:
  /// Builds the posture family from the robot (silhouettes of every level).
  /// @throws InputError on bad options or a level the robot cannot stand in.
  StepPlanner(const PatternGenerator& generator, const PlannerOptions& options = PlannerOptions());

  /// The steps from `state` on, through the planning space of `space`.
  StepPlan plan(const PlannerState& state, const FreeSpaceGrid& space) const;

  /// The parts of a plan, each testable alone.
  /// Whether the posture (duck, narrow) stands at y under the envelope with its clearance above
  /// and its margins (clearance and sway) each side.
  bool fits_under(const ColumnEnvelope& e, double y, int duck, int narrow) const;
  bool fits_under(const ColumnEnvelope& e, double y_right, double y_left, int duck, int narrow,
                  double support_offset = 0) const;
  /// Whether the posture stands with its mid-soles point at (x, y): under the envelope of the
  /// slices it covers there, from its back to its front. With a `from` point, over all it
  /// sweeps moving there from it in a step (a posture reached during a step is taken on
  /// from the step's start).
  /// `support_offset` is the support sole's distance across from the mid-soles points during
  /// the step (the sway grows with it); <= 0: half the standard foot spacing.
  bool fits(const SliceProfile& profile, double x, double y, int duck, int narrow) const;
  bool fits(const SliceProfile& profile, double x, double y, int duck, int narrow,
            const Eigen::Vector2d& from, double support_offset = 0) const;
  /// The highest posture (level min_duck or lower) at which some width (level min_narrow or
  /// narrower) stands at (x, y), then the widest there; with `from`, over the sweep from it.
  PostureFit fit(const SliceProfile& profile, double x, double y, int min_duck = 0,
                 int min_narrow = 0) const;
  PostureFit fit(const SliceProfile& profile, double x, double y, int min_duck, int min_narrow,
                 const Eigen::Vector2d& from, double support_offset = 0) const;
  /// The margin kept each side of the posture across the path: the clearance and the sway with
  /// the support sole `support_offset` across from the mid-soles point (<= 0: half the standard
  /// foot spacing) [m].
  double lateral_margin(const PostureLevel& p, double support_offset = 0) const;
  /// Why nothing passes where `path` is blocked, in words with the numbers that fail: the
  /// posture that comes closest there, what it needs across up to what height, the widest free
  /// run at that height, and what the cells it needs are (seen occupied, hidden, never seen;
  /// from the grid's evidence). Empty when the path is not blocked.
  std::string block_reason(const FreeSpaceGrid& space, const LateralPath& path) const;
  /// Where to look to settle a blocked place (beyond the paper): the mean place of the cells
  /// beside the widest free run there that were never in view (CellEvidence::kUnseen), out from
  /// each of the run's edges as far as the posture that comes closest needs room or up to the
  /// first column with a cell seen occupied, from the floor clearance up to its top and
  /// clearance, over its length along the path; of the two sides, the one with more of them.
  /// None where the path is not blocked, the grid has no evidence, or no such cell is there
  /// (cells seen occupied or hidden behind a surface: turning the head does not show them).
  std::optional<Eigen::Vector3d> block_look_place(const FreeSpaceGrid& space,
                                                  const LateralPath& path) const;
  /// The lateral path from (x, y) to x_end (dynamic programming over stations and places
  /// across the profile's width).
  LateralPath lateral_path(const SliceProfile& profile, double x, double y, double x_end) const;
  /// The next step's end along the path and the posture levels it takes on (paper IV-B), from
  /// the mid-soles point at x in posture (duck, narrow), the support sole at support_x, the step
  /// ending no further than x_max: the height level with the smallest rate of height change that
  /// keeps the posture, with its clearance, under every place of `ahead` beyond x up to x_reach
  /// (up again no faster than rise_rate a metre, and never above a place ahead allows), the
  /// step length from that height (x_next = support_x + length / 2); then the width level the
  /// same way from the widths of the postures fitting at those places.
  StepLevels step_levels(const std::vector<PathStation>& ahead, double x, int duck, int narrow,
                         double support_x, double x_max, double x_reach) const;

  const PostureLevel& level(int duck, int narrow) const;
  int levels() const { return options_.levels; }
  const PlannerOptions& options() const { return options_; }
  /// Moves the goal (PlannerOptions::goal_x_m, goal_y_m): where a walk's goal follows what the
  /// map shows. @throws InputError when x or y is not finite.
  void set_goal(double x_m, double y_m);
  /// The line the lateral path keeps to (deviation_weight) and ends toward, instead of the
  /// goal's line y = goal_y_m: a route to the goal (as map::choose_gaze's, over space not seen
  /// yet), its y where it first passes each x, linearly between; before its start, its first y;
  /// past its end, the goal's line. Empty: the goal's line. @throws InputError on a point not
  /// finite.
  void set_lead(const std::vector<Eigen::Vector2d>& route);
  /// The lead's y at x (the goal's line where there is none) [m].
  double lead_y(double x) const;
  /// The largest front and back extents over the family.
  double front() const { return front_; }
  double back() const { return back_; }
  /// The sideways shift of the mid-soles point per step, from the robot's legs and soles and the
  /// options [m].
  double max_lateral_step() const { return max_lateral_step_; }
  /// Why the step ahead, from (x, y) in levels (d, n), the support sole `support_offset` across,
  /// toward x_next (the path there at y_path, a step reaching y_reach, the rates asking for duck
  /// level d_next) fits nowhere, with the numbers: no posture stands there (the one that comes
  /// closest, or where one does stand out of a step's reach), only one higher than a step rises
  /// to, or not over the way there (StepPlan::advance_reason).
  std::string advance_reason(const SliceProfile& profile, const FreeSpaceGrid& space, double x,
                             double y, int d, int n, double support_offset, double x_next,
                             double y_path, double y_reach, int d_next) const;
  /// The soles' spacing (centre to centre across the path) a step may land at: from the closest
  /// to the widest [m].
  double min_spacing() const { return min_spacing_; }
  double max_spacing() const { return max_spacing_; }
  /// The legs' sideways reach at the lowest waist [m].
  double lateral_reach() const { return lateral_reach_; }
  /// How far the lowest posture drops the mass point [m]: lowest_waist_drop_m, or less where the
  /// knees' effort limits bound it; and what bounds the lowest posture, in words.
  double waist_drop() const { return waist_drop_; }
  const std::string& lowest_limit() const { return lowest_limit_; }

 private:
  // The slices a posture covers with its mid-soles point anywhere from x0 to x1 (x0 <= x1), the
  // clearance kept ahead and behind; and the band across it covers from y0 to y1 (y0 <= y1)
  // with its margins (clearance and sway) each side, as (right, left).
  const ColumnEnvelope& covered(const SliceProfile& profile, const PostureLevel& p, double x0,
                                double x1) const;
  std::pair<double, double> band(const PostureLevel& p, double y0, double y1,
                                 double support_offset = 0) const;
  // fits(), by the box alone unless with_profile.
  bool fits_as(const SliceProfile& profile, double x, double y, int duck, int narrow,
               const Eigen::Vector2d& from, double support_offset, bool with_profile) const;
  // The room the posture has with its mid-soles point anywhere from x0 to x1 over the band
  // [b_right, b_left] (margins included): the free height as the posture's height plus its
  // smallest headroom over its profile's parts (over its box without one), and the free run
  // across that holds the band, every part at its own height plus the clearance, as (left,
  // right) (left == right: none). Where its box fits, the box's.
  struct Room {
    double free_height = 0, left = 0, right = 0;
  };
  Room room(const SliceProfile& profile, const PostureLevel& p, double x0, double x1,
            double b_right, double b_left) const;
  // Marks `path` blocked at the first slice in [x_from, x_to] where no posture stands anywhere
  // across (x_to's if none), with the free height and width there.
  void find_block(const SliceProfile& profile, double x_from, double x_to, LateralPath* path) const;
  std::string blocked_reason(const SliceProfile& profile, const FreeSpaceGrid& space,
                             const LateralPath& path) const;
  // At the path's blocked slice, the posture that comes closest to passing: at each height
  // level the narrowest and what it needs across; over the slice (or, where every slice alone
  // has room, over the posture's length along the path there, x0 to x1), the widest run free
  // up to its height and clearance (have, from right to left); gap = need - have.
  struct ClosestFit {
    int d = -1, n = 0;
    double need = 0, have = 0, left = 0, right = 0, x0 = 0, x1 = 0, gap = 0;
  };
  ClosestFit closest_fit(const SliceProfile& profile, const LateralPath& path) const;
  // What the cells from best.x0 to best.x1, mid +- half across, up to top are, in words (seen
  // occupied, hidden, never seen; empty where all are free).
  std::string evidence_words(const FreeSpaceGrid& space, const ClosestFit& best, double mid,
                             double half, double top, bool on_the_way) const;
  // Why no step goes on from (x, y) in posture (d, n) where the path ahead is open: the room
  // the map leaves the robot where it stands.
  std::string stuck_reason(const SliceProfile& profile, double x, double y, int d, int n,
                           double x_next, double y_next, double support_offset) const;
  // One plan's steps, taken one at a time (plan_steps.cpp); the lateral path's search
  // (lateral_path.cpp).
  class Walk;
  class PathSearch;
  // Where the robot already stands nearer the bounds than the clearance: the planner with the
  // clearance it has there, in 5 mm steps down to recovery_clearance_m less (none where it
  // stands with the clearance, or no relief lets it stand).
  std::optional<StepPlanner> relieved(const PlannerState& state, const SliceProfile& profile) const;
  // waist_drop_ and lowest_limit_ (see PlannerOptions::knee_effort_share).
  void limit_waist_drop(const PatternGenerator& generator, double z_std);
  // h_min_, w_min_, the core and its profile from the table and the postures' height bins.
  void find_core(const std::vector<std::map<int, double>>& bins);
  PlannerOptions options_;
  std::vector<PostureLevel> table_;  // (levels + 1)^2, duck major
  double front_ = 0, back_ = 0;
  std::vector<Eigen::Vector2d> lead_;  // x increasing
  double h_min_ = 0, w_min_ = 0;  // the lowest and narrowest silhouettes of the family
  double waist_drop_ = 0;
  std::string lowest_limit_;
  double min_margin_ = 0;  // the smallest lateral margin of any level and step
  // The band across and the extent along that every silhouette covers.
  double core_left_ = 0, core_right_ = 0, core_front_ = 0, core_back_ = 0;
  // Over the core along the path, the parts every posture is at least as high as, highest first
  // (with the profile; else the core at h_min_).
  std::vector<HeightSegment> core_profile_;
  double lateral_reach_ = 0, max_lateral_step_ = 0, min_spacing_ = 0, max_spacing_ = 0;
};

}  // namespace gridwalk::loco
