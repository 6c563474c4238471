#pragma once
/// @file
/// The paper's dense 3D grid map (sections III-C and III-D) over a fixed box: every cell of the
/// box stored, 4 bytes each.

#include <cstdint>
#include <string>
#include <vector>

#include "gridwalk/map/grid_map.hpp"

namespace gridwalk::map {

/// The dense grid map: 4 bytes per cell (2 bits of state, 15-bit CNT_o, 15-bit CNT_v). When a
/// counter would pass 32767, both counters of that cell are halved first, so p is kept and the
/// map keeps learning. Its bounds() are its spec(); it is one block.
class DenseGridMap final : public GridMap {
 public:
  static constexpr std::uint32_t kCounterMax = cell::kCounterMax;
  /// Grids larger than this are refused before allocating (2^28 cells = 1 GiB).
  static constexpr std::int64_t kMaxCells = std::int64_t{1} << 28;

  /// @throws InputError when the grid or the options are invalid or the grid is too large.
  DenseGridMap(const GridSpec& spec, const MapOptions& options);

  MapLayout layout() const override { return MapLayout::kDense; }
  void integrate(const DepthFrame& frame) override;
  GridSpec bounds() const override { return spec_; }
  bool find_block(const CellKey& k, CellBlockView* out) const override;
  void for_each_block(const std::function<void(const CellBlockView&)>& visit) const override;
  std::size_t memory_bytes() const override { return cells_.size() * sizeof(std::uint32_t); }

  /// Labels every cell for one view on its own (III-C), with no depth band.
  static void label_frame(const GridSpec& spec, const DepthFrame& frame, double tolerance_m,
                          std::vector<FrameLabel>* labels);

  const GridSpec& spec() const { return spec_; }

  CellState state(std::int64_t index) const { return cell::state(cells_[index]); }
  std::uint32_t cnt_o(std::int64_t index) const { return cell::cnt_o(cells_[index]); }
  std::uint32_t cnt_v(std::int64_t index) const { return cell::cnt_v(cells_[index]); }
  /// p of eq. 5 [%]; NaN unless the cell is Observed.
  double probability_pct(std::int64_t index) const;
  Occupancy occupancy(std::int64_t index) const { return occupancy_of_raw(cells_[index]); }

  /// The raw cells (for files and tests).
  const std::vector<std::uint32_t>& raw() const { return cells_; }
  std::size_t bytes_per_cell() const { return sizeof(std::uint32_t); }

  /// The native file: a versioned header (grid, options, frame count) and the raw cells with a
  /// CRC-32, written atomically; load() resumes accumulation exactly where it stopped.
  void save(const std::string& path) const override;
  /// @throws InputError naming the file: missing, truncated, another format or version, bad CRC,
  /// or a sparse map (read those with load_grid_map()).
  static DenseGridMap load(const std::string& path);
  /// The cells of `map` (either layout, on the same lattice) over the box `box`, as a dense map:
  /// its options and frame count, its cells where it stores them, OutOfView elsewhere. For a
  /// growing (sparse) map, the dense part a reader of fixed boxes (the movable space, the gaze)
  /// works on. @throws InputError when the box is not on the map's lattice or too large.
  static DenseGridMap window(const GridMap& map, const GridSpec& box);

 private:
  DenseGridMap() = default;
  friend std::unique_ptr<GridMap> load_grid_map(const std::string& path);
  static DenseGridMap parse(const std::string& bytes, const std::string& path);
  GridSpec spec_;
  std::vector<std::uint32_t> cells_;
};

}  // namespace gridwalk::map
