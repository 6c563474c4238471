#pragma once
/// @file
/// The small stages of the gate simulation's loop (GateSimulation::run), each a value in and a
/// value out: the planar motion between the pattern's soles and the estimated ones, the progress
/// the plans make, holding short of a blocked place to look at it, and the gaze from one step to
/// the next.

#include <Eigen/Core>
#include <limits>
#include <string>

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

 private:
  double min_progress_, goal_x_, goal_y_, goal_tolerance_;
  int stalled_ = 0;
  double furthest_x_ = -std::numeric_limits<double>::infinity();
  double y_last_further_, widest_aside_ = 0;
  double nearest_goal_y_ = std::numeric_limits<double>::infinity();
};

/// Holding short of a blocked place to look at it (loco::PlannerOptions::observe_distance_m):
/// plans in a row that held at about the same place (within 0.1 m); after `max_hold_plans` of
/// them the robot is let walk up to it, until the place moves.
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

/// The gaze a step turns the head to: the one wanted, within step_rad of where the last steps
/// left it [rad].
double limit_gaze(double wanted_rad, double walked_rad, double step_rad);

}  // namespace gridwalk::sim
