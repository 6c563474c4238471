#pragma once
/// @file
/// Pictures and point clouds of a map.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gridwalk/map/dense_map.hpp"

namespace gridwalk::map {

/// Colours of the paper's figures (BGR): Occupied red, OutOfView green, Hidden blue; Unknown
/// yellow, Observed-free (Vacant) light grey.
cv::Vec3b occupancy_colour(std::uint32_t raw_cell, double p_thd_pct);
cv::Vec3b frame_label_colour(FrameLabel label);

/// A slice through the map's bounds(), one pixel per cell, scaled up `scale` times. axis 2 (z =
/// index): seen from above, forward (+x) up, left (+y) left; axis 1 (y): seen from the left side,
/// +x right, up up; axis 0 (x): seen from behind the camera, +y left, up up.
cv::Mat3b map_slice(const GridMap& map, int axis, int index, int scale = 2);
cv::Mat3b frame_label_slice(const GridSpec& spec, const std::vector<FrameLabel>& labels, int axis,
                            int index, int scale = 2);

/// Centres of the occupied cells in the world frame, written as a binary PCD (fields x y z).
void write_occupied_pcd(const std::string& path, const GridMap& map);

}  // namespace gridwalk::map
