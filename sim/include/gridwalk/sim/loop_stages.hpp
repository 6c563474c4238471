#pragma once
/// @file
/// The small stages of the gate simulation's loop (GateSimulation::run), each a value in and a
/// value out: the planar motion between the pattern's soles and the estimated ones, the progress
/// the plans make, holding short of a blocked place to look at it, the gaze from one step to the
/// next, and the goal where it follows the map.

#include <Eigen/Core>
#include <limits>
#include <string>

#include "gridwalk/loco/movable_space.hpp"

namespace gridwalk::sim {

/// A planar rigid motion D = (x, y, yaw) applied to a pose p = (x, y, yaw) [m, rad].
Eigen::Vector3d apply_planar(const Eigen::Vector3d& D, const Eigen::Vector3d& p);
/// The inverse of a planar rigid motion.
Eigen::Vector3d invert_planar(const Eigen::Vector3d& D);
/// The planar motion that takes the pair of soles `a` (left, right) onto `b`: their mid points
/// onto each other, turned by the mean of their yaw differences.
Eigen::Vector3d soles_motion(const Eigen::Vector3d a[2], const Eigen::Vector3d b[2]);

/// Whether the plans' first steps get the robot anywhere (GateSimOptions::max_stalled_steps):
/// further along by min_progress_m past the furthest so far, closer across to the goal's line
/// once at the goal's x, or (sidestepping in place) further across from where the robot last got
/// further along than any step since.
class ProgressMonitor {
 public:
  ProgressMonitor(double min_progress_m, double goal_x_m, double goal_y_m, double goal_tolerance_m,
                  double y_start_m);
  /// The mid-soles point (x, y) a plan's first step ends at; returns the plans in a row, this
  /// one included, that got no further (0: it did).
  int update(double x, double y);
  int stalled() const { return stalled_; }
  double furthest_x() const { return furthest_x_; }
  /// The goal moved (a goal that follows the map).
  void set_goal(double goal_x_m, double goal_y_m) {
    goal_x_ = goal_x_m;
    goal_y_ = goal_y_m;
  }

 private:
  double min_progress_, goal_x_, goal_y_, goal_tolerance_;
  int stalled_ = 0;
  double furthest_x_ = -std::numeric_limits<double>::infinity();
  double y_last_further_, widest_aside_ = 0;
  double nearest_goal_y_ = std::numeric_limits<double>::infinity();
};

/// How far short of a blocked place the robot holds to look at it
/// (loco::PlannerOptions::observe_distance_m): where the view covers it, `cover_m` (the robot's
/// loco::PatternGenerator::view_cover_distance over the heights the planner needs free), within
/// the depth band [band_near_m, band_far_m - margin_m], plus margin_m [m].
double observe_distance(double band_near_m, double band_far_m, double cover_m, double margin_m);

/// How far the place the path is blocked at may move between plans and still be the same place
/// (HoldTracker) [m].
constexpr double kHoldPlaceTolerance = 0.3;

/// Holding short of a blocked place to look at it (loco::PlannerOptions::observe_distance_m):
/// plans in a row that held at about the same place (within kHoldPlaceTolerance); after
/// `max_hold_plans` of them the robot is let walk up to it, until the place moves. Plans that
/// hold do not count as stalled (GateSimOptions::max_stalled_steps).
class HoldTracker {
 public:
  explicit HoldTracker(int max_hold_plans) : max_(max_hold_plans) {}
  /// Whether the next plan may hold (loco::PlannerState::observe).
  bool observe() const { return held_ < max_; }
  /// What the last plan did: held, and where its path was blocked (blocked false: nowhere).
  void update(bool held, bool blocked, double block_x);
  int held() const { return held_; }

 private:
  int max_;
  int held_ = 0;
  double block_x_ = std::numeric_limits<double>::quiet_NaN();
};

/// The goal where none is given and the map has no far end: past the last obstacle the map
/// shows. An obstacle is any cell the map holds occupied, or hidden behind a surface (how deep a
/// solid goes is not seen until the space behind it is), within half_width_m of the goal's line,
/// from z_low_m to z_high_m (the floor's clearance to the robot's height); the walk ends where
/// the robot's rear (rear_m behind its mid-soles point) is past_m beyond the furthest one's far
/// face, and no nearer than min_x_m (where the first views ranged). As the map grows the goal
/// moves on past what it shows next; a surface across the way (a back wall) is an obstacle too,
/// and the robot stops before it.
struct GoalRule {
  double half_width_m = 0.8;
  double z_low_m = 0.1, z_high_m = 1.8;
  double rear_m = 0.2;
  double past_m = 0.3;
  double min_x_m = 0;
};
/// The goal's x by the rule over the grid's evidence; `last_obstacle_x` (optional): the furthest
/// obstacle cell's far face, -infinity where there is none.
double goal_past_obstacles(const loco::FreeSpaceGrid& grid, double goal_y_m, const GoalRule& rule,
                           double* last_obstacle_x = nullptr);

/// The gaze a step turns the head to: the one wanted, within step_rad of where the last steps
/// left it [rad].
double limit_gaze(double wanted_rad, double walked_rad, double step_rad);

}  // namespace gridwalk::sim
