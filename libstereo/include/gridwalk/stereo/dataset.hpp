#pragma once
/// @file
/// A stereo sequence on disk, as `gridwalk render` writes it and `gridwalk map` reads it:
///   DIR/calib.yaml        OpenCV FileStorage calibration of the rig
///   DIR/poses.txt         TUM lines: the left camera in the world frame (x right, y down, z
///   forward) DIR/left/NNNNNN.png   frame N of the left camera (N from 000000, in the order of
///   poses.txt) DIR/right/NNNNNN.png DIR/depth/NNNNNN.pfm  optional: true depth of the left camera
///   along its axis [m], inf = none

#include <string>
#include <vector>

#include "gridwalk/core/tum.hpp"
#include "gridwalk/stereo/calibration.hpp"

namespace gridwalk::stereo {

struct StereoDataset {
  std::string dir;
  StereoCalibration calibration;
  std::vector<StampedPose> poses;

  std::size_t size() const { return poses.size(); }
  std::string left_path(std::size_t frame) const;
  std::string right_path(std::size_t frame) const;
  std::string depth_path(std::size_t frame) const;
};

/// Frame file name: 000042.
std::string frame_name(std::size_t frame);

/// Opens a dataset folder (the calibration and the poses; frames are read one at a time).
/// @throws InputError naming the folder or the file that is missing or malformed.
StereoDataset open_dataset(const std::string& dir);

/// Creates DIR, DIR/left, DIR/right and DIR/depth. @throws InputError when it cannot.
void create_dataset_folders(const std::string& dir);

}  // namespace gridwalk::stereo
