#pragma once
/// @file
/// The figures people look at (PNG and SVG, drawn by gnuplot from data files kept beside them):
/// the paper's Fig. 6 stereo breakdown, the map as coloured cells and as slices (Fig. 6, 12),
/// Fig. 9, Fig. 13, the ZMP and CoM over the support polygons, and Fig. 14's snapshots.

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gridwalk/map/grid_map.hpp"
#include "gridwalk/sim/renderer.hpp"
#include "gridwalk/stereo/matcher.hpp"

namespace gridwalk::report {

/// A figure written as `stem`.png and `stem`.svg in its folder (with `stem`.gp, its script).
struct Figure {
  std::string stem;     //!< file name without extension
  std::string title;    //!< one line
  std::string caption;  //!< what it shows, with the run's numbers
};

/// The map drawn as cells seen from a camera: Occupied red (opaque), Hidden blue and OutOfView
/// green see-through (as the paper's Fig. 6 and 12), each region's faces shaded by their axis.
struct MapViewOptions {
  bool occupied = true, hidden = true, out_of_view = false;
  double hidden_alpha = 0.3, out_of_view_alpha = 0.15;
  int threads = 2;
};
cv::Mat3b render_map_view(const map::GridMap& map, const Eigen::Isometry3d& X_WC,
                          const sim::CameraModel& camera, const MapViewOptions& options);

/// A camera at `eye` looking at `target` (image x to the right, z up in the picture).
Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

/// The map from a viewpoint behind and to the left of its near end, with a legend and counts.
Figure plot_map_cells(const map::GridMap& map, const std::string& dir, const std::string& stem,
                      const MapViewOptions& options = MapViewOptions());

/// Axis-aligned slices of the map's labels: horizontal at `heights_m`, and vertical along x at
/// y = `y_m`.
Figure plot_map_slices(const map::GridMap& map, const std::string& dir, const std::string& stem,
                       const std::vector<double>& heights_m, double y_m = 0.0);

/// Stereo (the paper's Fig. 6 lower left): the left image, the disparity colour-mapped with the
/// pixels that have none in black, and which filter removed which pixels, with counts.
Figure plot_stereo(const cv::Mat& left, const stereo::DisparityImage& disparity,
                   const std::string& dir, const std::string& stem);

// The gate simulation's figures, from the files of its run folder (summary.json, trace.csv,
// pattern.csv, footsteps.csv, postures.json, fig13_*.csv, scene.yaml).

/// A trajectory seen from above: positions in the first camera's frame (x right, z forward), the
/// estimate and (when given) the truth, with the errors in the caption.
Figure plot_trajectory(const std::vector<Eigen::Vector3d>& estimate,
                       const std::vector<Eigen::Vector3d>& truth, const std::string& dir,
                       const std::string& stem, const std::string& caption);

/// Fig. 13: free height and width along the path from the map, the robot's at each step, the
/// true openings as boxes.
Figure plot_fig13(const std::string& run_dir, const std::string& dir);
/// Fig. 13 from above: the free run across the path at each slice (its left and right edges)
/// around the path the steps walked, the openings' true edges at the boards.
Figure plot_fig13_top(const std::string& run_dir, const std::string& dir);
/// Where the robot thought it was (paths.csv): the true, estimated and legs + IMU paths of the
/// root from above, and their errors over time.
Figure plot_paths(const std::string& run_dir, const std::string& dir);
/// The planned ZMP, the CoM and the measured CoP over the footprints (top view).
Figure plot_zmp_com(const std::string& run_dir, const std::string& dir);
/// Trunk roll and pitch, the CoP's margin to the support polygon's edge, and the slip.
Figure plot_attitude(const std::string& run_dir, const std::string& dir);
/// Fig. 14: the robot in the scene from an outside camera at `count` evenly spaced times.
Figure plot_snapshots(const std::string& run_dir, const std::string& dir, int count = 8);

/// Fig. 9: the CoM deviation of the pattern and the trunk's roll and pitch in physics, with
/// and without CoM compensation (two `gridwalk walk` run folders).
Figure plot_fig9(const std::string& with_dir, const std::string& without_dir,
                 const std::string& dir);

}  // namespace gridwalk::report
