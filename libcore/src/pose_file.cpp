#include "gridwalk/core/pose_file.hpp"

#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <sstream>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"

namespace gridwalk {
namespace {

// The whitespace-separated numbers of a line without its comment; false (and `bad` set to the
// offending token) when a token is not a finite number.
bool numbers_of(std::string line, std::vector<double>* out, std::string* bad) {
  const auto hash = line.find('#');
  if (hash != std::string::npos) line.resize(hash);
  out->clear();
  std::istringstream fields(line);
  std::string token;
  while (fields >> token) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(v)) {
      *bad = token;
      return false;
    }
    out->push_back(v);
    if (out->size() > 64) break;
  }
  return true;
}

}  // namespace

const char* pose_file_format_name(PoseFileFormat f) {
  return f == PoseFileFormat::kTum ? "tum" : "kitti";
}

std::vector<StampedPose> parse_kitti_poses(const std::string& text, const std::string& source) {
  std::vector<StampedPose> poses;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  std::vector<double> v;
  while (std::getline(in, line)) {
    ++number;
    const std::string where = source + " line " + std::to_string(number);
    std::string bad;
    if (!numbers_of(line, &v, &bad))
      throw InputError(where + ": " + bad + " (not a finite number)");
    if (v.empty()) continue;
    if (v.size() != 12)
      throw InputError(where + ": " + std::to_string(v.size()) +
                       " fields (expected 12: a KITTI row r11 r12 r13 tx r21 ... tz)");
    Eigen::Matrix3d R;
    R << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
    const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (!(err < 1e-3) || !(R.determinant() > 0)) {
      throw InputError(where + ": the rotation is not orthonormal (|R^T R - I| = " +
                       format_number(err) + ", det " + format_number(R.determinant()) + ")");
    }
    StampedPose p;
    p.stamp = static_cast<double>(poses.size());
    p.X_WS = Eigen::Isometry3d::Identity();
    p.X_WS.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
    p.X_WS.translation() = Eigen::Vector3d(v[3], v[7], v[11]);
    poses.push_back(p);
  }
  return poses;
}

PoseFile parse_pose_file(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::string line;
  std::vector<double> v;
  int number = 0;
  PoseFile f;
  while (std::getline(in, line)) {
    ++number;
    std::string bad;
    if (!numbers_of(line, &v, &bad))
      throw InputError(source + " line " + std::to_string(number) + ": " + bad +
                       " (not a finite number)");
    if (v.empty()) continue;
    if (v.size() == 8) {
      f.format = PoseFileFormat::kTum;
      f.poses = parse_tum(text, source);
    } else if (v.size() == 12) {
      f.format = PoseFileFormat::kKitti;
      f.poses = parse_kitti_poses(text, source);
    } else {
      throw InputError(source + " line " + std::to_string(number) + ": " +
                       std::to_string(v.size()) +
                       " fields (expected 8, TUM: timestamp tx ty tz qx qy qz qw; or 12, a KITTI "
                       "row)");
    }
    break;
  }
  if (f.poses.empty()) throw InputError("no poses in " + source);
  return f;
}

PoseFile read_pose_file(const std::string& path) { return parse_pose_file(read_file(path), path); }

std::string format_kitti_poses(const std::vector<StampedPose>& poses) {
  std::ostringstream out;
  out << std::setprecision(12);
  for (const StampedPose& p : poses) {
    const Eigen::Matrix4d m = p.X_WS.matrix();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) out << (r || c ? " " : "") << m(r, c);
    out << '\n';
  }
  return out.str();
}

}  // namespace gridwalk
