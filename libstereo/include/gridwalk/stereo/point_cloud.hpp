#pragma once
/// @file
/// The PCL adapter: range images to organized point clouds and PCD files. The only stereo header
/// that includes PCL.

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <string>

#include "gridwalk/stereo/range_image.hpp"

namespace gridwalk::stereo {

/// An organized cloud (width x height as the image), in the camera frame; invalid points are NaN
/// as PCL expects, and `is_dense` is false when any point is invalid.
pcl::PointCloud<pcl::PointXYZ> to_point_cloud(const RangeImage& range);

/// Writes a binary PCD atomically. @throws InputError naming the file when it cannot be written.
void write_pcd_binary(const std::string& path, const pcl::PointCloud<pcl::PointXYZ>& cloud);

/// Reads a PCD file. @throws InputError naming the file when it is missing or malformed.
pcl::PointCloud<pcl::PointXYZ> read_pcd(const std::string& path);

}  // namespace gridwalk::stereo
