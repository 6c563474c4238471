#pragma once
/// @file
/// The paper's dense 3D grid map (sections III-C and III-D): each cell projected into the depth
/// image of a view, labelled by comparing its depth with the measured one, and accumulated over
/// views with the counters CNT_o and CNT_v.

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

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

/// The pinhole camera of a depth image: u = fx x / z + cx, v = fy y / z + cy (camera frame x
/// right, y down, z forward); pixel (u, v) has its centre at integer coordinates.
struct PinholeCamera {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
};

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

/// Counts of cells by state and occupancy.
struct MapStats {
  std::int64_t cells = 0, out_of_view = 0, observed = 0, hidden = 0, unknown = 0;
  std::int64_t occupied = 0, free = 0;
};

/// The dense grid map: 4 bytes per cell (2 bits of state, 15-bit CNT_o, 15-bit CNT_v). When a
/// counter would pass 32767, both counters of that cell are halved first, so p is kept and the
/// map keeps learning.
class DenseGridMap {
 public:
  static constexpr std::uint32_t kCounterMax = 32767;
  /// Grids larger than this are refused before allocating (2^28 cells = 1 GiB).
  static constexpr std::int64_t kMaxCells = std::int64_t{1} << 28;

  /// @throws InputError when the grid or the options are invalid or the grid is too large.
  DenseGridMap(const GridSpec& spec, const MapOptions& options);

  /// Accumulates one view (III-D). Cells outside the depth band are untouched.
  void integrate(const DepthFrame& frame);

  /// Labels every cell for one view on its own (III-C), with no depth band.
  static void label_frame(const GridSpec& spec, const DepthFrame& frame, double tolerance_m,
                          std::vector<FrameLabel>* labels);

  const GridSpec& spec() const { return spec_; }
  const MapOptions& options() const { return options_; }
  void set_p_thd(double p_thd_pct);
  std::int64_t frames() const { return frames_; }

  CellState state(std::int64_t index) const { return static_cast<CellState>(cells_[index] & 3u); }
  std::uint32_t cnt_o(std::int64_t index) const { return (cells_[index] >> 2) & kCounterMax; }
  std::uint32_t cnt_v(std::int64_t index) const { return cells_[index] >> 17; }
  /// p of eq. 5 [%]; NaN unless the cell is Observed.
  double probability_pct(std::int64_t index) const;
  Occupancy occupancy(std::int64_t index) const;
  MapStats stats() const;

  /// The raw cells (for files and tests).
  const std::vector<std::uint32_t>& raw() const { return cells_; }
  std::size_t bytes_per_cell() const { return sizeof(std::uint32_t); }

  /// The native file: a versioned header (grid, options, frame count) and the raw cells with a
  /// CRC-32, written atomically; load() resumes accumulation exactly where it stopped.
  void save(const std::string& path) const;
  /// @throws InputError naming the file: missing, truncated, another format or version, bad CRC.
  static DenseGridMap load(const std::string& path);

 private:
  DenseGridMap() = default;
  GridSpec spec_;
  MapOptions options_;
  std::vector<std::uint32_t> cells_;
  std::int64_t frames_ = 0;
};

}  // namespace gridwalk::map
