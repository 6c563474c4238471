#pragma once
/// @file
/// The movable space (paper IV-B): from a grid of cells known to be free, the free height and
/// width across the walking path, slice by slice along it.

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <map>
#include <utility>
#include <vector>

namespace gridwalk::loco {

/// Cells known to be free, on a grid in the world frame (x forward along the path, y left, z up).
/// A map decides which cells are free (observed often enough, below p_thd); every other cell
/// (occupied, hidden, never observed) is not. Space outside the grid is not free, except the
/// space known a priori to be empty: x below `prior_free_below_x` within the grid's y and z span
/// (paper: nothing within 3.5 m of the start).
/// Why a cell of a FreeSpaceGrid is or is not free, as the map had it.
enum class CellEvidence : std::uint8_t {
  kFree = 0,  //!< observed free
  kOccupied,  //!< observed occupied (or free too rarely)
  kHidden,    //!< only ever behind a surface
  kUnseen,    //!< never in view, or in view without a range
};

struct FreeSpaceGrid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  //!< centre of cell (0, 0, 0) [m]
  Eigen::Vector3i size = Eigen::Vector3i::Zero();
  double resolution = 0.02;
  std::vector<std::uint8_t> free;  //!< 1 free, 0 not; index i + size.x (j + size.y k)
  /// Optional, as `free`: a CellEvidence per cell (empty: not known), for saying why a place
  /// is not free.
  std::vector<std::uint8_t> evidence;
  double prior_free_below_x = -std::numeric_limits<double>::infinity();

  /// Whether the cell containing the point is free.
  bool free_at(const Eigen::Vector3d& p) const;
  /// The evidence of the cell containing the point: kFree where free, kUnseen outside the grid
  /// or without `evidence`.
  CellEvidence evidence_at(const Eigen::Vector3d& p) const;
  /// @throws InputError when the size, resolution or cell count is inconsistent.
  void validate() const;
};

/// The free space in one slice across the path (x fixed).
struct SliceSpace {
  double x = 0;
  /// The height of the free space over [y_center - width / 2, y_center + width / 2] (the lowest
  /// non-free cell's bottom above the floor clearance) [m]; 0 when blocked at the floor clearance.
  double free_height = 0;
  /// The free interval across the path, up to a height, that contains y_center: every cell from
  /// the floor clearance to that height free. Empty (left < right) when y_center is not free.
  double left_y = 0, right_y = 0;
  double free_width() const { return std::max(0.0, left_y - right_y); }
};

struct SpaceQuery {
  double floor_clearance_m = 0.10;  //!< the space below is not checked (the floor, the feet)
  double ceiling_m = 2.0;           //!< heights are not looked for above this
};

/// The free height over a band of the slice at x.
double free_height(const FreeSpaceGrid& grid, const SpaceQuery& q, double x, double y_center,
                   double width);
/// The free interval containing y_center of the slice at x, where every cell from the floor
/// clearance up to `height` is free. Returns (left_y, right_y); left < right when none.
std::pair<double, double> free_interval(const FreeSpaceGrid& grid, const SpaceQuery& q, double x,
                                        double y_center, double height);

/// The free space's ceilings across the path over some slices: per column of the grid across the
/// path, the height up to which every cell from the floor clearance is free, the lowest over the
/// slices (0 where the cell at the floor clearance is not free, and outside the grid). A robot
/// standing over the columns a band touches fits under the band's lowest ceiling.
class ColumnEnvelope {
 public:
  ColumnEnvelope() = default;
  /// `ceilings[j]` for the column centred on y0 + j * resolution.
  ColumnEnvelope(std::vector<double> ceilings, double y0, double resolution);
  int columns() const { return static_cast<int>(ceiling_.size()); }
  double y(int j) const { return y0_ + j * resolution_; }
  /// The column holding y (it may be outside [0, columns), where nothing is free).
  int column(double y) const;
  double ceiling(int j) const;
  /// The lowest ceiling over the columns the band [y_right, y_left] touches (0 when it leaves the
  /// grid or is empty).
  double lowest(double y_right, double y_left) const;
  /// The run of columns free up to `height` that holds the band [y_right, y_left], as its
  /// (left, right) cell edges; empty (left == right) when the band itself is not free up to
  /// `height`.
  std::pair<double, double> run(double y_right, double y_left, double height) const;
  /// Every maximal run free up to `height`, (left, right), right to left.
  std::vector<std::pair<double, double>> runs(double height) const;
  /// The highest ceiling.
  double highest() const;

 private:
  std::vector<double> ceiling_;
  std::vector<std::vector<double>> sparse_;  // sparse_[k][j]: lowest over columns j .. j + 2^k - 1
  double y0_ = 0, resolution_ = 1;
};

/// The free space ahead slice by slice (x = x_first + i * resolution), as column ceilings; the
/// envelopes over ranges of slices (what a robot covering them fits under) made once each.
class SliceProfile {
 public:
  SliceProfile(const FreeSpaceGrid& grid, const SpaceQuery& q, double x_first, double x_last);
  int slices() const { return static_cast<int>(ceilings_.size()); }
  double x(int i) const { return x_first_ + i * resolution_; }
  double resolution() const { return resolution_; }
  /// The slice at or before x (clamped to the profile).
  int slice_before(double x) const;
  /// The slice at or after x (clamped to the profile).
  int slice_after(double x) const;
  /// The envelope over slices i0 to i1 (clamped to the profile). Not thread-safe (a cache).
  const ColumnEnvelope& envelope(int i0, int i1) const;
  /// The envelope over the slices from x0 to x1.
  const ColumnEnvelope& envelope_over(double x0, double x1) const {
    return envelope(slice_before(x0), slice_after(x1));
  }

 private:
  double x_first_ = 0, resolution_ = 0.02, y0_ = 0;
  std::vector<std::vector<double>> ceilings_;  // [slice][column]
  mutable std::map<std::pair<int, int>, ColumnEnvelope> envelopes_;
};

}  // namespace gridwalk::loco
