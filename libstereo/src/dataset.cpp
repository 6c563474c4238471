#include "gridwalk/stereo/dataset.hpp"

#include <cstdio>
#include <filesystem>

#include "gridwalk/core/error.hpp"

namespace gridwalk::stereo {

namespace fs = std::filesystem;

std::string frame_name(std::size_t frame) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%06zu", frame);
  return buf;
}

std::string StereoDataset::left_path(std::size_t f) const {
  return (fs::path(dir) / "left" / (frame_name(f) + ".png")).string();
}
std::string StereoDataset::right_path(std::size_t f) const {
  return (fs::path(dir) / "right" / (frame_name(f) + ".png")).string();
}
std::string StereoDataset::depth_path(std::size_t f) const {
  return (fs::path(dir) / "depth" / (frame_name(f) + ".pfm")).string();
}

StereoDataset open_dataset(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError("dataset folder not found: " + dir);
  StereoDataset d;
  d.dir = dir;
  d.calibration = load_calibration((fs::path(dir) / "calib.yaml").string());
  d.poses = read_tum((fs::path(dir) / "poses.txt").string());
  return d;
}

void create_dataset_folders(const std::string& dir) {
  std::error_code ec;
  for (const char* sub : {"left", "right", "depth"}) {
    fs::create_directories(fs::path(dir) / sub, ec);
    if (!fs::is_directory(fs::path(dir) / sub)) {
      throw InputError("cannot create " + (fs::path(dir) / sub).string() +
                       (ec ? ": " + ec.message() : ""));
    }
  }
}

}  // namespace gridwalk::stereo
