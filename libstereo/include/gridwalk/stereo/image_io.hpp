#pragma once
/// @file
/// Reading images and writing disparity files. Every writer is atomic.

#include <opencv2/core.hpp>
#include <string>

namespace gridwalk::stereo {

/// Decodes an image file with OpenCV's `flags` (cv::IMREAD_*), from the file itself (no copy in
/// the temp folder). @throws InputError naming the file when it is missing, empty or not an image.
cv::Mat decode_image_file(const std::string& path, int flags);

/// Reads an image as 8-bit grey. @throws InputError naming the file when it is missing or not an
/// image.
cv::Mat1b read_grey_image(const std::string& path);

/// Reads a one-channel float PFM (Middlebury: rows bottom to top; inf = invalid).
/// @throws InputError naming the file when it is missing, truncated or not a grey PFM.
cv::Mat1f read_pfm(const std::string& path);

/// Writes a one-channel float PFM as Middlebury does (little-endian, rows bottom to top).
void write_pfm(const std::string& path, const cv::Mat1f& image);

/// Writes any OpenCV-encodable image (format from the extension of `path`).
void write_image(const std::string& path, const cv::Mat& image);

/// A disparity rendered for people: grey, light near and dark far as in the paper's figures,
/// scaled over [d_min, d_max]; invalid pixels black.
cv::Mat1b disparity_to_grey(const cv::Mat1f& disparity_px, double d_min, double d_max);

}  // namespace gridwalk::stereo
