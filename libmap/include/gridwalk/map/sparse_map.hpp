#pragma once
/// @file
/// The paper's grid map with memory only where views update cells: cubes of E^3 cells (blocks)
/// on OctoMap's lattice, found through a hash of their keys, allocated the first time a view
/// labels one of their cells. The update is the paper's projection (each cell of the blocks in
/// the camera's frustum and depth band into the depth image), the cells are those of
/// DenseGridMap: the same lattice cell gets the same labels and counts in both layouts.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "gridwalk/map/grid_map.hpp"

namespace gridwalk::map {

/// Keys of the lattice: cell (a, b, c) is centred at ((a, b, c) + 1/2) x resolution [m, world].
using LatticeKey = Eigen::Vector3i;

struct SparseMapOptions {
  int block_edge = 16;  //!< E: cells along each edge of a block (4, 8, 16 or 32)
  /// Cells outside [clip_min, clip_max] (world, m) are never stored (default: no limit; the
  /// depth band limits what a view reaches).
  Eigen::Vector3d clip_min = Eigen::Vector3d::Constant(-1e9);
  Eigen::Vector3d clip_max = Eigen::Vector3d::Constant(1e9);
  /// Refused when a view would grow the map past this many blocks (memory guard).
  std::int64_t max_blocks = std::int64_t{1} << 20;
  /// @throws InputError naming every bad field.
  void validate() const;
};

class SparseGridMap final : public GridMap {
 public:
  /// @throws InputError when the resolution or the options are invalid (the band must be
  /// finite: it bounds what a view reaches).
  SparseGridMap(double resolution, const MapOptions& options,
                const SparseMapOptions& sparse = SparseMapOptions());

  MapLayout layout() const override { return MapLayout::kSparse; }
  /// @throws InputError when the frame is malformed, or when it would grow the map past
  /// max_blocks (the map is then unchanged).
  void integrate(const DepthFrame& frame) override;
  GridSpec bounds() const override;
  bool find_block(const CellKey& k, CellBlockView* out) const override;
  void for_each_block(const std::function<void(const CellBlockView&)>& visit) const override;
  std::size_t memory_bytes() const override;
  void save(const std::string& path) const override;

  const SparseMapOptions& sparse_options() const { return sparse_; }
  std::int64_t block_count() const { return static_cast<std::int64_t>(keys_.size()); }
  /// The cell of a lattice key (0, OutOfView, when not stored).
  std::uint32_t raw_at_lattice(const LatticeKey& key) const;
  /// The lattice key of the cell containing p.
  LatticeKey lattice_key_of(const Eigen::Vector3d& p_W) const;

 private:
  SparseGridMap() = default;
  friend std::unique_ptr<GridMap> load_grid_map(const std::string& path);
  static SparseGridMap parse(const std::string& bytes, const std::string& path);
  static std::uint64_t pack(const LatticeKey& block);
  std::int64_t find(const LatticeKey& block) const;  // -1: none
  void add_block(const LatticeKey& block);

  SparseMapOptions sparse_;
  LatticeKey clip_lo_ = LatticeKey::Zero(), clip_hi_ = LatticeKey::Zero();  // cell keys
  std::vector<LatticeKey> keys_;                            // block keys, in allocation order
  std::vector<std::unique_ptr<std::uint32_t[]>> blocks_;    // E^3 cells each
  std::unordered_map<std::uint64_t, std::uint32_t> index_;  // packed block key -> position
  LatticeKey block_lo_ = LatticeKey::Zero(), block_hi_ = LatticeKey::Constant(-1);
  std::vector<std::uint8_t> codes_;  // scratch: codes of the candidate blocks of a frame
};

}  // namespace gridwalk::map
