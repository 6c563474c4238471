#pragma once
/// @file
/// OctoMap fed the same range data as the dense map, for the cell-by-cell cross-check, and
/// conversions between the dense map and OctoMap files (.bt, .ot) that octovis opens.

#include <memory>
#include <string>

#include "gridwalk/map/dense_map.hpp"

namespace octomap {
class OcTree;
}

namespace gridwalk::map {

/// An octomap::OcTree updated with insertPointCloud() from each view's camera origin (OctoMap's
/// defaults: hit 0.7, miss 0.4, clamping 0.1192 / 0.971, threshold 0.5).
class OctoMapLayer {
 public:
  /// `max_range_m`: beams longer than this are cut there and end free (OctoMap's maxrange).
  OctoMapLayer(double resolution_m, double max_range_m, bool discretize = true);
  ~OctoMapLayer();
  OctoMapLayer(OctoMapLayer&&) noexcept;
  OctoMapLayer& operator=(OctoMapLayer&&) noexcept;

  /// Inserts the points of one depth image (those with depth at least `min_depth_m`).
  void insert(const DepthFrame& frame, double min_depth_m = 0.0);

  /// Occupied, free or unknown at a point (the leaf containing it).
  Occupancy occupancy_at(const Eigen::Vector3d& p_W) const;

  octomap::OcTree& tree() { return *tree_; }
  const octomap::OcTree& tree() const { return *tree_; }
  /// Reads a .bt or .ot file. @throws InputError naming the file.
  static OctoMapLayer load(const std::string& path);

 private:
  std::unique_ptr<octomap::OcTree> tree_;
  double max_range_m_ = -1;
  bool discretize_ = true;
};

/// Writes a map (either layout) as an OcTree: occupied and free cells by p_thd, unseen cells left
/// out (unknown). `.bt` (maximum likelihood, binary) or `.ot` (full data) by the extension; atomic.
void write_octree(const std::string& path, const GridMap& map);

}  // namespace gridwalk::map
