#pragma once
/// @file
/// The loop from views to a map, in one place for the command line, the tests and the gate
/// simulation: a MapBuilder is fed depth frames (or stereo pairs through StereoDepth) and keeps
/// the map (the paper's fixed box, or sparse blocks where views reach), the OctoMap side map fed
/// the same range data, checkpoints, and per-frame timings; map_dataset() runs it over a dataset
/// on disk, reporting and skipping frames it cannot use.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "gridwalk/core/status.hpp"
#include "gridwalk/map/dense_map.hpp"
#include "gridwalk/map/octomap_layer.hpp"
#include "gridwalk/map/sparse_map.hpp"
#include "gridwalk/map/stereo_depth.hpp"
#include "gridwalk/stereo/dataset.hpp"

namespace gridwalk::map {

struct MapBuilderOptions {
  double resolution_m = 0.02;  //!< cell edge (paper: 2 cm)
  MapOptions map;              //!< band, p_thd, threads
  /// The paper's fixed box (DenseGridMap) when set; otherwise the sparse layout.
  bool fixed_grid = false;
  Eigen::Vector3d grid_min = Eigen::Vector3d::Zero(), grid_max = Eigen::Vector3d::Zero();
  SparseMapOptions sparse;  //!< the sparse layout's block edge, clip box and memory guard
  bool octomap = false;     //!< also feed an OctoMap (max range: the band's far end)
  /// Save the map here after every checkpoint_every-th frame of the dataset (0: never).
  std::string checkpoint_path;
  int checkpoint_every = 0;
  /// @throws InputError naming every bad field.
  void validate() const;
};

class MapBuilder {
 public:
  /// A new, empty map. @throws InputError on bad options (or a box too large).
  explicit MapBuilder(const MapBuilderOptions& options);
  /// Continues `resumed` (its layout, grid and band; p_thd from the options).
  MapBuilder(std::unique_ptr<GridMap> resumed, const MapBuilderOptions& options);
  MapBuilder(MapBuilder&&) noexcept;
  MapBuilder& operator=(MapBuilder&&) noexcept;
  ~MapBuilder();

  /// Integrates one view into the map (and the OctoMap). `sequence_index`: the frame's index in
  /// its dataset, for checkpoints (saved when (sequence_index + 1) is a multiple of
  /// checkpoint_every). A malformed frame or a map that would outgrow its memory guard is
  /// reported as a Status (the map is unchanged).
  Status add(const DepthFrame& frame, long long sequence_index = -1);

  GridMap& map() { return *map_; }
  const GridMap& map() const { return *map_; }
  /// The dense map, or nullptr for the sparse layout.
  const DenseGridMap* dense() const { return dynamic_cast<const DenseGridMap*>(map_.get()); }
  const OctoMapLayer* octomap() const { return octomap_.get(); }
  OctoMapLayer* octomap() { return octomap_.get(); }
  const MapBuilderOptions& options() const { return options_; }
  std::int64_t frames_added() const { return added_; }
  /// Wall time of each add(): the map's update and the OctoMap's [ms].
  const std::vector<double>& map_ms() const { return map_ms_; }
  const std::vector<double>& octomap_ms() const { return octomap_ms_; }

 private:
  MapBuilderOptions options_;
  std::unique_ptr<GridMap> map_;
  std::unique_ptr<OctoMapLayer> octomap_;
  std::int64_t added_ = 0;
  std::vector<double> map_ms_, octomap_ms_;
};

/// How map_dataset() gets depth from a dataset's frames.
struct FrameFailure {
  std::size_t frame = 0;
  std::string reason;
};

struct DatasetMapOptions {
  StereoDepthOptions stereo;  //!< SAD stereo (the depth range sets the disparities)
  bool true_depth = false;    //!< read the dataset's true depth (gridwalk layout) instead
  std::size_t first_frame = 0;
  /// Asked before each frame; true stops the run (what is mapped stays).
  std::function<bool()> interrupted;
  /// After each frame: (frames done, frames in the dataset, a note).
  std::function<void(std::size_t, std::size_t, const std::string&)> progress;
  /// A frame reported and skipped.
  std::function<void(const FrameFailure&)> on_failure;
  /// The first frame mapped, before it is integrated.
  std::function<void(std::size_t, const DepthFrame&)> first_frame_hook;
};

struct DatasetMapResult {
  std::size_t mapped = 0;            //!< frames integrated
  std::vector<FrameFailure> failed;  //!< frames reported and skipped, with why
  bool interrupted = false;
  std::size_t stopped_at = 0;  //!< the first frame not looked at (the dataset's size when done)
  std::vector<double> total_ms, depth_ms;  //!< per mapped frame
};

/// The settings that fit a dataset's rig when the user gives none ("auto"): the cell size (the
/// paper's 2 cm; 5 cm for KITTI's street scenes), the accumulation band and the depths stereo
/// searches. The gridwalk layout keeps the paper's band (2 m to 4 m) and depths (1 m to 10 m);
/// for real rigs the band ends where the depth noise, sigma_Z = Z^2 sigma_d / (f B) with sigma_d
/// = 0.2 px of disparity, reaches one cell (the paper's rig at 2 cm: 3.9 m), starts at half of
/// that, and stereo searches from half the band's near end to 2.5 times its far end (the paper's
/// ratios).
struct DatasetDefaults {
  double resolution_m = 0.02;
  double band_near_m = 2.0, band_far_m = 4.0;
  double depth_near_m = 1.0, depth_far_m = 10.0;
  std::string band_rule, depth_rule;  //!< how they were chosen, for summaries
};
constexpr double kDisparityNoisePx = 0.2;
/// `resolution_m` > 0 is kept (and the band follows it); <= 0 takes the layout's.
DatasetDefaults dataset_defaults(const stereo::StereoDataset& dataset, double resolution_m = 0);

/// Runs a dataset's frames (from first_frame) into the builder: read the pair, rectify, SAD
/// stereo (or the true depth), the map. Frames that cannot be read, have no pose or fail are
/// reported and skipped. @throws InputError on bad stereo options or calibration.
DatasetMapResult map_dataset(const stereo::StereoDataset& dataset, MapBuilder* builder,
                             const DatasetMapOptions& options);

}  // namespace gridwalk::map
