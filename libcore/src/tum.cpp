#include "gridwalk/core/tum.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"

namespace gridwalk {

std::vector<StampedPose> parse_tum(const std::string& text, const std::string& source) {
  std::vector<StampedPose> poses;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  static const char* kNames[8] = {"timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
  while (std::getline(in, line)) {
    ++number;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream fields(line);
    double v[8];
    int n = 0;
    std::string token;
    const std::string where = source + " line " + std::to_string(number);
    while (fields >> token) {
      if (n == 8)
        throw InputError(where + ": more than 8 fields (expected timestamp tx ty tz qx qy qz qw)");
      char* end = nullptr;
      v[n] = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0')
        throw InputError(where + ": " + kNames[n] + " = " + token + " (not a number)");
      if (!std::isfinite(v[n]))
        throw InputError(where + ": " + kNames[n] + " = " + token + " (not finite)");
      ++n;
    }
    if (n == 0) continue;
    if (n != 8)
      throw InputError(where + ": " + std::to_string(n) +
                       " fields (expected timestamp tx ty tz qx qy qz qw)");
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      throw InputError(where + ": quaternion norm = " + format_number(q.norm()) + " (expected 1)");
    }
    StampedPose p;
    p.stamp = v[0];
    p.X_WS = Eigen::Isometry3d::Identity();
    p.X_WS.linear() = q.normalized().toRotationMatrix();
    p.X_WS.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    poses.push_back(p);
  }
  return poses;
}

std::vector<StampedPose> read_tum(const std::string& path) {
  std::vector<StampedPose> poses = parse_tum(read_file(path), path);
  if (poses.empty()) throw InputError("no poses in " + path);
  return poses;
}

std::string format_tum(const std::vector<StampedPose>& poses) {
  std::ostringstream out;
  out << "# timestamp tx ty tz qx qy qz qw\n" << std::setprecision(17);
  for (const StampedPose& p : poses) {
    const Eigen::Quaterniond q(p.X_WS.linear());
    const Eigen::Vector3d t = p.X_WS.translation();
    out << p.stamp << ' ' << t.x() << ' ' << t.y() << ' ' << t.z() << ' ' << q.x() << ' ' << q.y()
        << ' ' << q.z() << ' ' << q.w() << '\n';
  }
  return out.str();
}

void write_tum(const std::string& path, const std::vector<StampedPose>& poses) {
  write_bytes_atomically(path, format_tum(poses));
}

}  // namespace gridwalk
