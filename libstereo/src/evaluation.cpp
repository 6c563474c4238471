#include "gridwalk/stereo/evaluation.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/stereo/image_io.hpp"

namespace gridwalk::stereo {
namespace {

cv::Mat read_unchanged(const std::string& path) {
  // Grey (some copies store the maps as RGB with equal channels), keeping 16-bit depth.
  return decode_image_file(path, cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
}

cv::Mat1b read_mask(const std::string& path, cv::Size size) {
  cv::Mat m = read_unchanged(path);
  if (m.size() != size) throw InputError("mask size differs from the images: " + path);
  cv::Mat1b out;
  m.convertTo(out, CV_8U);
  return out == 255;
}

}  // namespace

MiddleburyDataset load_middlebury(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError("dataset folder not found: " + dir);
  MiddleburyDataset d;
  d.name = fs::path(dir).filename().string();
  if (d.name.empty()) d.name = fs::path(dir).parent_path().filename().string();
  const fs::path p(dir);
  d.left = read_grey_image((p / "imL.png").string());
  d.right = read_grey_image((p / "imR.png").string());
  if (d.left.size() != d.right.size())
    throw InputError("imL.png and imR.png differ in size in " + dir);
  {
    std::istringstream info(read_file((p / "info.txt").string()));
    if (!(info >> d.scale) || d.scale <= 0)
      throw InputError("bad GT scale in " + (p / "info.txt").string());
    if (!(info >> d.max_disparity)) d.max_disparity = 0;
  }
  cv::Mat gt = read_unchanged((p / "groundtruth.png").string());
  if (gt.size() != d.left.size())
    throw InputError("groundtruth.png size differs from the images in " + dir);
  gt.convertTo(d.ground_truth_px, CV_32F, 1.0 / d.scale);
  d.ground_truth_px.setTo(std::numeric_limits<float>::quiet_NaN(), gt == 0);
  d.nonocc = read_mask((p / "nonocc.png").string(), d.left.size());
  d.all = read_mask((p / "all.png").string(), d.left.size());
  d.disc = read_mask((p / "disc.png").string(), d.left.size());
  return d;
}

RegionScores evaluate_region(const cv::Mat1f& disparity_px, const cv::Mat1f& gt,
                             const cv::Mat1b& mask) {
  if (disparity_px.size() != gt.size() || mask.size() != gt.size()) {
    throw InputError("disparity is " + std::to_string(disparity_px.cols) + "x" +
                     std::to_string(disparity_px.rows) + ", ground truth is " +
                     std::to_string(gt.cols) + "x" + std::to_string(gt.rows));
  }
  RegionScores s;
  long bad05 = 0, bad1 = 0, bad2 = 0;
  double sq = 0, abs_sum = 0;
  for (int y = 0; y < gt.rows; ++y) {
    for (int x = 0; x < gt.cols; ++x) {
      if (!mask(y, x) || !std::isfinite(gt(y, x))) continue;
      ++s.pixels;
      const float d = disparity_px(y, x);
      if (!std::isfinite(d)) continue;
      ++s.valid;
      const double e = std::abs(static_cast<double>(d) - gt(y, x));
      bad05 += e > 0.5;
      bad1 += e > 1.0;
      bad2 += e > 2.0;
      sq += e * e;
      abs_sum += e;
    }
  }
  if (s.pixels > 0) {
    s.density_pct = 100.0 * s.valid / s.pixels;
    s.bad1_all_pct = 100.0 * (bad1 + (s.pixels - s.valid)) / s.pixels;
  }
  if (s.valid > 0) {
    s.bad0_5_valid_pct = 100.0 * bad05 / s.valid;
    s.bad1_valid_pct = 100.0 * bad1 / s.valid;
    s.bad2_valid_pct = 100.0 * bad2 / s.valid;
    s.rms_px = std::sqrt(sq / s.valid);
    s.mean_abs_px = abs_sum / s.valid;
  }
  return s;
}

MiddleburyScores evaluate_middlebury(const cv::Mat1f& disparity_px, const MiddleburyDataset& d) {
  MiddleburyScores s;
  s.nonocc = evaluate_region(disparity_px, d.ground_truth_px, d.nonocc);
  s.all = evaluate_region(disparity_px, d.ground_truth_px, d.all);
  s.disc = evaluate_region(disparity_px, d.ground_truth_px, d.disc);
  return s;
}

}  // namespace gridwalk::stereo
