#pragma once
/// @file
/// Trajectory files in the two formats people have: TUM lines (`timestamp tx ty tz qx qy qz qw`)
/// and KITTI odometry rows (12 numbers: the 3x4 matrix [R | t] row-major, one row a frame, no
/// timestamps). Which frame the poses are in depends on where they come from (see the dataset
/// readers); a file holds one format, told apart by the number of fields.

#include <string>
#include <vector>

#include "gridwalk/core/tum.hpp"

namespace gridwalk {

enum class PoseFileFormat { kTum, kKitti };
const char* pose_file_format_name(PoseFileFormat f);

struct PoseFile {
  PoseFileFormat format = PoseFileFormat::kTum;
  /// KITTI rows get stamps 0, 1, 2, ... (the row index); their callers put real times in.
  std::vector<StampedPose> poses;
};

/// Parses KITTI rows. The rotation must be orthonormal within 1e-3 (it is then re-orthonormalised).
/// @throws InputError naming `source`, the line number and the bad field.
std::vector<StampedPose> parse_kitti_poses(const std::string& text, const std::string& source);

/// Parses either format (the first non-comment line decides: 8 fields TUM, 12 KITTI).
/// @throws InputError naming `source`, the line and the field; or when there are no poses.
PoseFile parse_pose_file(const std::string& text, const std::string& source);

/// Reads a TUM or KITTI file. @throws InputError naming the file.
PoseFile read_pose_file(const std::string& path);

/// KITTI rows (full double precision) of the poses' matrices.
std::string format_kitti_poses(const std::vector<StampedPose>& poses);

}  // namespace gridwalk
