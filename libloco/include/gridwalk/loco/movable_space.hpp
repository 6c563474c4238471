#pragma once
/// @file
/// The movable space (paper IV-B): from a grid of cells known to be free, the free height and
/// width across the walking path, slice by slice along it.

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

namespace gridwalk::loco {

/// Cells known to be free, on a grid in the world frame (x forward along the path, y left, z up).
/// A map decides which cells are free (observed often enough, below p_thd); every other cell
/// (occupied, hidden, never observed) is not. Space outside the grid is not free, except the
/// space known a priori to be empty: x below `prior_free_below_x` within the grid's y and z span
/// (paper: nothing within 3.5 m of the start).
struct FreeSpaceGrid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  //!< centre of cell (0, 0, 0) [m]
  Eigen::Vector3i size = Eigen::Vector3i::Zero();
  double resolution = 0.02;
  std::vector<std::uint8_t> free;  //!< 1 free, 0 not; index i + size.x (j + size.y k)
  double prior_free_below_x = -std::numeric_limits<double>::infinity();

  /// Whether the cell containing the point is free.
  bool free_at(const Eigen::Vector3d& p) const;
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

/// Every maximal free interval (left_y, right_y) of the slice at x up to `height`, right to left.
std::vector<std::pair<double, double>> free_intervals(const FreeSpaceGrid& grid,
                                                      const SpaceQuery& q, double x, double height);

/// Where across the slice at x a band of `width` fits best near `y`: the point closest to y that
/// centres the band inside a free interval up to `height` (the middle of the nearest interval
/// when none holds the band). Returns false when the slice has no free interval.
bool best_center(const FreeSpaceGrid& grid, const SpaceQuery& q, double x, double y, double width,
                 double height, double* center);

}  // namespace gridwalk::loco
