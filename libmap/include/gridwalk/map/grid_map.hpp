#pragma once
/// @file
/// The paper's grid map (sections III-C and III-D) in either memory layout: each cell projected
/// into the depth image of a view, labelled by comparing its depth with the measured one, and
/// accumulated over views with the counters CNT_o and CNT_v.
///
/// Two layouts share one cell format and one update: DenseGridMap (the paper's fixed box,
/// dense_map.hpp) and SparseGridMap (blocks of cells allocated where views update cells,
/// sparse_map.hpp). Both label a cell of the lattice alike, bit for bit. Exports, comparisons and
/// figures take a GridMap.

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "gridwalk/core/camera.hpp"
#include "gridwalk/map/grid_spec.hpp"

namespace gridwalk::map {

/// One frame's label of a cell (III-C).
enum class FrameLabel : std::uint8_t {
  kOutOfView = 0,  //!< the cell does not project into the image
  kOccupied,       //!< |Z - z| < tolerance: the measured surface is in the cell
  kVacant,         //!< the cell lies between the camera and the measured surface
  kHidden,         //!< the cell lies behind the measured surface
  kUnknown,        //!< no range at the pixel
};

/// The accumulated state of a cell (III-D).
enum class CellState : std::uint8_t {
  kOutOfView = 0,  //!< never in view (within the band)
  kObserved,       //!< seen as occupied or vacant at least once: CNT_o, CNT_v hold the counts
  kHidden,         //!< only ever seen behind a surface
  kUnknown,        //!< in view, but never with a range, and not Observed
};

/// What the map says about a cell, from the counters and p_thd.
enum class Occupancy : std::uint8_t { kUnknown = 0, kFree, kOccupied };

const char* frame_label_name(FrameLabel l);
const char* cell_state_name(CellState s);

/// The pinhole camera of a depth image (the project's one camera model).
using PinholeCamera = gridwalk::PinholeCamera;

/// A depth image with its camera and pose.
struct DepthFrame {
  /// Distance along the optical axis [m]; not finite: no range; negative: no surface known,
  /// but the line of sight is free up to -depth (the cells beyond get no evidence).
  cv::Mat1f depth_m;
  PinholeCamera camera;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();  //!< camera C in world W
};

struct MapOptions {
  double band_near_m =
      2.0;  //!< accumulate only cells whose camera depth is in [near, far] (paper: 2 m to 4 m)
  double band_far_m = 4.0;
  double p_thd_pct =
      80.0;  //!< occupied when p = CNT_o / (CNT_o + CNT_v) x 100 >= p_thd (paper: 80 %)
  double tolerance_m = -1.0;  //!< occupied when |Z - z| < this; < 0: the resolution (paper)
  int threads = 1;
  bool simd = true;  //!< the AVX2 kernel where the CPU has it (false: the portable one)
  /// @throws InputError naming every bad field.
  void validate() const;
};

/// Counts of cells by state and occupancy (of the cells the map stores).
struct MapStats {
  std::int64_t cells = 0, out_of_view = 0, observed = 0, hidden = 0, unknown = 0;
  std::int64_t occupied = 0, free = 0;
};

/// The 4 bytes of a cell: bits 0-1 state, 2-16 CNT_o, 17-31 CNT_v.
namespace cell {
constexpr std::uint32_t kCounterMax = 32767;
inline CellState state(std::uint32_t raw) { return static_cast<CellState>(raw & 3u); }
inline std::uint32_t cnt_o(std::uint32_t raw) { return (raw >> 2) & kCounterMax; }
inline std::uint32_t cnt_v(std::uint32_t raw) { return raw >> 17; }
/// Occupied when Observed and p >= p_thd, free when Observed below it, unknown otherwise.
inline Occupancy occupancy(std::uint32_t raw, double p_thd_pct) {
  if (state(raw) != CellState::kObserved) return Occupancy::kUnknown;
  const double o = cnt_o(raw), v = cnt_v(raw);
  return 100.0 * o >= p_thd_pct * (o + v) ? Occupancy::kOccupied : Occupancy::kFree;
}
}  // namespace cell

/// Cells stored contiguously: size.x() * size.y() * size.z() of them, x fastest, the first at
/// key `first` of the map's bounds().
struct CellBlockView {
  CellKey first;
  Eigen::Vector3i size = Eigen::Vector3i::Zero();
  const std::uint32_t* cells = nullptr;
  bool contains(const CellKey& k) const {
    return k.i >= first.i && k.j >= first.j && k.k >= first.k && k.i < first.i + size.x() &&
           k.j < first.j + size.y() && k.k < first.k + size.z();
  }
  std::uint32_t at(const CellKey& k) const {
    return cells[(k.i - first.i) +
                 static_cast<std::int64_t>(size.x()) *
                     ((k.j - first.j) + static_cast<std::int64_t>(size.y()) * (k.k - first.k))];
  }
};

enum class MapLayout : std::uint8_t { kDense = 0, kSparse };
const char* map_layout_name(MapLayout layout);

/// A grid map in either layout. Cells are addressed by their key in bounds(), a GridSpec over
/// every cell the map stores (a cell outside it, or in a part not stored, is OutOfView).
class GridMap {
 public:
  virtual ~GridMap() = default;
  GridMap(const GridMap&) = default;
  GridMap& operator=(const GridMap&) = default;
  GridMap(GridMap&&) = default;
  GridMap& operator=(GridMap&&) = default;

  virtual MapLayout layout() const = 0;
  /// Accumulates one view (III-D). Cells outside the depth band are untouched.
  /// @throws InputError when the frame is malformed (empty, sizes, focal length, pose).
  virtual void integrate(const DepthFrame& frame) = 0;
  /// The box of stored cells, on OctoMap's lattice; keys of find_block() and raw_at() are its.
  virtual GridSpec bounds() const = 0;
  /// The stored block holding key k of bounds(); false when k is not stored.
  virtual bool find_block(const CellKey& k, CellBlockView* out) const = 0;
  /// Every stored block, in a fixed order.
  virtual void for_each_block(const std::function<void(const CellBlockView&)>& visit) const = 0;
  /// Bytes held by the cells and their index.
  virtual std::size_t memory_bytes() const = 0;
  /// The native file (.gwm), written atomically; load_grid_map() resumes from it exactly.
  virtual void save(const std::string& path) const = 0;

  double resolution() const { return resolution_; }
  const MapOptions& options() const { return options_; }
  void set_p_thd(double p_thd_pct);
  std::int64_t frames() const { return frames_; }
  /// Cells the last integrate() labelled (in view and in the band).
  std::int64_t last_updated_cells() const { return last_updated_; }

  /// The cell at key k of bounds() (0, OutOfView, where nothing is stored).
  std::uint32_t raw_at(const CellKey& k) const;
  /// What the map says at a point of the world (unknown where nothing is stored).
  Occupancy occupancy_at(const Eigen::Vector3d& p_W) const;
  Occupancy occupancy_of_raw(std::uint32_t raw) const {
    return cell::occupancy(raw, options_.p_thd_pct);
  }
  /// Counts over the stored cells.
  MapStats stats() const;
  /// Centres [m, world] of the occupied cells.
  void for_each_occupied(const std::function<void(const Eigen::Vector3d&)>& visit) const;
  /// Centres of cells the map knows (free or occupied), with their occupancy.
  void for_each_known(const std::function<void(const Eigen::Vector3d&, Occupancy)>& visit) const;

 protected:
  GridMap() = default;
  GridMap(double resolution, const MapOptions& options)
      : resolution_(resolution), options_(options) {}
  double resolution_ = 0.02;
  MapOptions options_;
  std::int64_t frames_ = 0;
  std::int64_t last_updated_ = 0;
};

/// Reads a native map file of either layout.
/// @throws InputError naming the file: missing, truncated, another format or version, bad CRC.
std::unique_ptr<GridMap> load_grid_map(const std::string& path);

/// Cell reads through a cache of the last block (one reader per thread).
class CellReader {
 public:
  explicit CellReader(const GridMap& map) : map_(map) {}
  std::uint32_t raw(const CellKey& k) {
    if (!cached_.contains(k)) {
      if (!map_.find_block(k, &cached_)) {
        cached_ = CellBlockView();
        return 0;
      }
    }
    return cached_.at(k);
  }

 private:
  const GridMap& map_;
  CellBlockView cached_;
};

}  // namespace gridwalk::map
