#pragma once
/// @file
/// Where to look next (beyond the paper, whose head looks along the path). A robot whose path
/// turns behind a board sees the space there only from before it, through the opening: the
/// stereo ranges nothing nearer than the depth band's near end, and the view is narrow (32.8 deg
/// across, less its left edge). Planning only on what it has seen, it may never have looked
/// where it will have to go. The gaze takes an optimistic route to the goal over the map's
/// columns (never-seen space passable, surfaces not, kept a half-width from them) and turns the
/// head toward the first place on it (or across it, within its swath), within the depth band,
/// that has not been seen free.

#include <Eigen/Core>
#include <vector>

#include "gridwalk/map/dense_map.hpp"

namespace gridwalk::map {

struct GazeQuery {
  /// The camera's position in the map's frame [m] and the yaw it looks along with no gaze (the
  /// path's heading) [rad].
  Eigen::Vector3d camera = Eigen::Vector3d::Zero();
  double heading_rad = 0;
  /// The robot (the route's start; a start before the map's near end starts at it) and the
  /// goal, in the map's frame [m].
  Eigen::Vector2d start = Eigen::Vector2d::Zero(), goal = Eigen::Vector2d::Zero();
  /// The camera depths a view labels (the map's band) [m].
  double band_near_m = 1.7, band_far_m = 4.0;
  /// A column blocks the route where a cell from z_low_m to z_high_m is occupied (the heights of
  /// the lowest posture), and it is seen free where every one of them is observed free [m].
  double z_low_m = 0.1, z_high_m = 1.1;
  /// Where no place on the route is unseen at those heights, the first one with a cell unseen
  /// up to z_seen_m (the height a posture as narrow as half_width_m needs) is the target; at or
  /// below z_high_m: none such [m].
  double z_seen_m = 0;
  /// The route keeps this far from blocking columns and from the map's sides where it can
  /// (closer costs `near_cost` times as much a metre) [m].
  double half_width_m = 0.3;
  double near_cost = 20;
  /// A place on the route counts as seen free where the cells across the route out to this far
  /// either side (up to a surface or the map's side) are too; else the first of them not seen
  /// is the target: the room a posture beside the route needs, not only the route's own line
  /// (0: the route's cell alone) [m].
  double swath_half_width_m = 0;
  /// Turns smaller than min_turn_rad are not made (the view covers them); larger ones are capped
  /// at max_rad [rad]. max_rad 0: the head does not turn (yaw_rad 0; the route and the target
  /// are found all the same).
  double min_turn_rad = 0.08;
  double max_rad = 0.3;
  /// @throws InputError naming the field.
  void validate() const;
};

struct GazeChoice {
  double yaw_rad = 0;  //!< relative to the heading (0: look along it)
  /// The route, start to the goal's line across (ending where that line is cheapest to reach,
  /// counting the way along it to the goal), as cell centres (empty when the line cannot be
  /// reached).
  std::vector<Eigen::Vector2d> route;
  bool has_target = false;  //!< a place on the route in the band not seen free
  /// The target is seen free at the lowest posture's heights, not all up to z_seen_m.
  bool target_high = false;
  Eigen::Vector2d target = Eigen::Vector2d::Zero();
};

/// The gaze toward the first place on the optimistic route, in the camera's depth band, not seen
/// free. @throws InputError from the query's validate().
GazeChoice choose_gaze(const DenseGridMap& map, const GazeQuery& query);

/// The gaze toward `place` from the query's camera: the turn from its heading, 0 under
/// min_turn_rad, capped at max_rad (as choose_gaze turns toward its target).
double gaze_toward(const GazeQuery& query, const Eigen::Vector2d& place);

}  // namespace gridwalk::map
