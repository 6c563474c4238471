#pragma once
/// @file
/// Poses of a recorded sequence in the TUM format: one line per pose,
/// `timestamp tx ty tz qx qy qz qw` (the pose of the sensor in the world frame); `#` starts a
/// comment.

#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace gridwalk {

struct StampedPose {
  double stamp = 0;
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();  //!< sensor S in world W
};

/// Parses TUM lines. The quaternion must have a norm within 1e-3 of 1 (it is then normalised).
/// @throws InputError naming `source`, the line number and the bad field.
std::vector<StampedPose> parse_tum(const std::string& text, const std::string& source);

/// Reads a TUM file. @throws InputError naming the file (missing, empty, or a bad line).
std::vector<StampedPose> read_tum(const std::string& path);

/// Formats poses as TUM lines (full double precision).
std::string format_tum(const std::vector<StampedPose>& poses);

/// Writes poses atomically.
void write_tum(const std::string& path, const std::vector<StampedPose>& poses);

}  // namespace gridwalk
