#include "gridwalk/stereo/image_io.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/core/stderr_capture.hpp"

namespace gridwalk::stereo {

cv::Mat decode_image_file(const std::string& path, int flags) {
  // From the file itself: cv::imdecode copies the bytes of a format it has no memory reader for
  // (PFM) to a temporary file, and leaves that file behind when the header is bad.
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) read_file(path);  // missing or not a file: its error names it
  if (size == 0) throw InputError("image file is empty: " + path);
  cv::Mat image;
  std::string decoder;
  {
    const StderrCapture capture;  // libpng complains on stderr; the error quotes it
    try {
      image = cv::imread(path, flags);
    } catch (const cv::Exception&) {
      image.release();
    }
    decoder = capture.text();
  }
  if (image.empty())
    throw InputError("not an image (or truncated): " + path +
                     (decoder.empty() ? std::string() : " (" + decoder + ")"));
  return image;
}

cv::Mat1b read_grey_image(const std::string& path) {
  // Grey as OpenCV converts it, but keeping the depth, so that a deeper image is refused.
  const cv::Mat image = decode_image_file(path, cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
  // 16-bit or float images would lose their precision quietly in a conversion to 8 bits.
  if (image.depth() != CV_8U)
    throw InputError(path + " has " + std::to_string(8 * static_cast<int>(image.elemSize1())) +
                     "-bit samples; the SAD matcher takes 8-bit images (convert it first, e.g. "
                     "with ImageMagick: convert IN -depth 8 OUT.png)");
  return image;
}

cv::Mat1f read_pfm(const std::string& path) {
  const std::string bytes = read_file(path);
  if (bytes.size() < 3 || bytes[0] != 'P' || (bytes[1] != 'f' && bytes[1] != 'F')) {
    throw InputError("not a PFM file: " + path);
  }
  if (bytes[1] == 'F')
    throw InputError("PFM has 3 channels; expected a one-channel (Pf) disparity: " + path);
  // The header checked here first ("Pf", width, height, scale, one whitespace byte each, then
  // width x height floats): OpenCV's reader crashes on some malformed ones.
  {
    std::size_t at = 2;
    auto space = [&] {
      const std::size_t from = at;
      while (at < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[at]))) ++at;
      return at > from;
    };
    auto token = [&] {
      const std::size_t from = at;
      while (at < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[at]))) ++at;
      return bytes.substr(from, at - from);
    };
    auto whole = [](const std::string& t, long long* v) {
      if (t.empty() || t.size() > 9 || t.find_first_not_of("0123456789") != std::string::npos)
        return false;
      *v = std::stoll(t);
      return *v > 0;
    };
    long long w = 0, h = 0;
    bool ok = space() && whole(token(), &w) && space() && whole(token(), &h) && space();
    if (ok) {
      const std::string scale = token();
      char* end = nullptr;
      const double v = scale.empty() ? 0.0 : std::strtod(scale.c_str(), &end);
      ok = !scale.empty() && end == scale.c_str() + scale.size() && std::isfinite(v) && v != 0 &&
           at < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[at]));
      ok = ok && bytes.size() - (at + 1) == static_cast<std::size_t>(w * h * 4);
    }
    if (!ok) throw InputError("truncated or malformed PFM: " + path);
  }
  cv::Mat image;
  try {
    image = decode_image_file(path, cv::IMREAD_UNCHANGED);
  } catch (const InputError&) {  // named below as a PFM
  }
  if (image.empty() || image.type() != CV_32FC1)
    throw InputError("truncated or malformed PFM: " + path);
  return image;
}

void write_image(const std::string& path, const cv::Mat& image) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext.empty()) throw InputError("output file has no extension to choose the format: " + path);
  std::vector<std::uint8_t> buffer;
  bool ok = false;
  try {
    ok = cv::imencode(ext, image, buffer);
  } catch (const cv::Exception& e) {
    throw InputError("cannot encode " + path + ": " + e.err);
  }
  if (!ok) throw InputError("cannot encode " + path);
  write_bytes_atomically(
      path, std::string_view(reinterpret_cast<const char*>(buffer.data()), buffer.size()));
}

void write_pfm(const std::string& path, const cv::Mat1f& image) {
  if (std::filesystem::path(path).extension() != ".pfm") {
    throw InputError("disparity output must end in .pfm: " + path);
  }
  write_image(path, image);
}

cv::Mat1b disparity_to_grey(const cv::Mat1f& disparity_px, double d_min, double d_max) {
  cv::Mat1b out(disparity_px.size(), std::uint8_t{0});
  const double span = d_max > d_min ? d_max - d_min : 1.0;
  for (int y = 0; y < disparity_px.rows; ++y) {
    const float* d = disparity_px[y];
    std::uint8_t* o = out[y];
    for (int x = 0; x < disparity_px.cols; ++x) {
      if (!std::isfinite(d[x])) continue;
      const double t = std::clamp((d[x] - d_min) / span, 0.0, 1.0);
      o[x] = static_cast<std::uint8_t>(std::lround(40 + 215 * t));
    }
  }
  return out;
}

}  // namespace gridwalk::stereo
