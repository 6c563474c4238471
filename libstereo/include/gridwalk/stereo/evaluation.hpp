#pragma once
/// @file
/// The Middlebury v2 evaluation protocol.

#include <opencv2/core.hpp>
#include <string>

namespace gridwalk::stereo {

/// A Middlebury v2 folder: imL.png, imR.png, groundtruth.png (disparity x scale, 0 unknown),
/// nonocc.png, all.png, disc.png (255 = in the region) and info.txt (scale, max disparity).
struct MiddleburyDataset {
  std::string name;
  cv::Mat1b left, right;        //!< grey
  cv::Mat1f ground_truth_px;    //!< NaN where unknown
  cv::Mat1b nonocc, all, disc;  //!< 255 in the region
  int scale = 1;
  int max_disparity = 0;
};

/// @throws InputError naming the missing or malformed file.
MiddleburyDataset load_middlebury(const std::string& dir);

/// Scores over one region. "valid" pixels have a finite disparity.
struct RegionScores {
  long pixels = 0;
  long valid = 0;
  double density_pct = 0;
  double bad0_5_valid_pct = 0;
  double bad1_valid_pct = 0;
  double bad2_valid_pct = 0;
  double bad1_all_pct = 0;  //!< invalid counted as bad
  double rms_px = 0;        //!< over valid pixels
  double mean_abs_px = 0;   //!< over valid pixels
};

struct MiddleburyScores {
  RegionScores nonocc, all, disc;
};

/// Scores a left-view disparity (invalid = not finite): a pixel is bad when |d - gt| > T.
/// @throws InputError when the sizes differ.
MiddleburyScores evaluate_middlebury(const cv::Mat1f& disparity_px,
                                     const MiddleburyDataset& dataset);

/// Scores over an arbitrary mask against a dense ground truth (NaN = unknown).
RegionScores evaluate_region(const cv::Mat1f& disparity_px, const cv::Mat1f& ground_truth_px,
                             const cv::Mat1b& mask);

}  // namespace gridwalk::stereo
