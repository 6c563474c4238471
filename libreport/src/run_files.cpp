#include "gridwalk/report/run_files.hpp"

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"

namespace gridwalk::report {
namespace fs = std::filesystem;
namespace {

double yaw_of(const Eigen::Isometry3d& X) { return std::atan2(X.linear()(1, 0), X.linear()(0, 0)); }

double rounded(double v, double unit) { return std::round(v / unit) * unit; }

}  // namespace

void write_pattern_files(const std::string& dir, const loco::Pattern& pattern,
                         const loco::SoleShape& sole, int every) {
  if (every < 1) throw InputError("pattern files: every = " + std::to_string(every) + " (>= 1)");
  std::ostringstream csv;
  csv << std::setprecision(7)
      << "t_s,zmp_ref_x_m,zmp_ref_y_m,com_x_m,com_y_m,com_z_m,support,left_x_m,left_y_m,"
         "left_yaw_rad,right_x_m,right_y_m,right_yaw_rad,com_error_x_m,com_error_y_m\n";
  std::ostringstream steps;
  steps << std::setprecision(7)
        << "left,t_s,x_m,y_m,yaw_rad,sole_x_min_m,sole_x_max_m,sole_y_min_m,sole_y_max_m\n";
  Eigen::Vector3d last[2];
  bool placed[2] = {false, false};
  for (std::size_t i = 0; i < pattern.samples.size(); ++i) {
    const loco::PatternSample& s = pattern.samples[i];
    if (i % static_cast<std::size_t>(every) == 0 || i + 1 == pattern.samples.size()) {
      csv << s.t << ',' << s.zmp_ref.x() << ',' << s.zmp_ref.y() << ',' << s.com_plan.x.x() << ','
          << s.com_plan.y.x() << ',' << s.z << ',' << static_cast<int>(s.support) << ','
          << s.X_WLsole.translation().x() << ',' << s.X_WLsole.translation().y() << ','
          << yaw_of(s.X_WLsole) << ',' << s.X_WRsole.translation().x() << ','
          << s.X_WRsole.translation().y() << ',' << yaw_of(s.X_WRsole) << ',' << s.com_error.x()
          << ',' << s.com_error.y() << '\n';
    }
    // A sole is placed when it bears weight somewhere it has not stood before.
    for (int foot = 0; foot < 2; ++foot) {
      const bool left = foot == 0;
      const bool loaded = s.support == loco::Support::kDouble ||
                          s.support == (left ? loco::Support::kLeft : loco::Support::kRight);
      const Eigen::Isometry3d& X = left ? s.X_WLsole : s.X_WRsole;
      if (!loaded || (placed[foot] && (X.translation() - last[foot]).norm() < 1e-3)) continue;
      placed[foot] = true;
      last[foot] = X.translation();
      steps << (left ? 1 : 0) << ',' << s.t << ',' << X.translation().x() << ','
            << X.translation().y() << ',' << yaw_of(X) << ',' << sole.x_min << ',' << sole.x_max
            << ',' << sole.y_min << ',' << sole.y_max << '\n';
    }
  }
  write_bytes_atomically((fs::path(dir) / "pattern.csv").string(), csv.str());
  write_bytes_atomically((fs::path(dir) / "footsteps.csv").string(), steps.str());
}

void write_postures(const std::string& dir, const sim::WalkResult& walk) {
  nlohmann::json links = nlohmann::json::array();
  for (std::size_t i = 0; i < walk.box_links.size(); ++i) {
    const Eigen::Vector3d& h = walk.box_half_sizes[i];
    links.push_back({{"name", walk.box_links[i]},
                     {"half", {rounded(h.x(), 1e-5), rounded(h.y(), 1e-5), rounded(h.z(), 1e-5)}}});
  }
  nlohmann::json times = nlohmann::json::array(), poses = nlohmann::json::array();
  for (const sim::PostureSample& p : walk.postures) {
    times.push_back(rounded(p.t, 1e-6));
    nlohmann::json boxes = nlohmann::json::array();
    for (const Eigen::Isometry3d& X : p.boxes) {
      const Eigen::Quaterniond q(X.linear());
      const Eigen::Vector3d& o = X.translation();
      boxes.push_back({rounded(o.x(), 1e-4), rounded(o.y(), 1e-4), rounded(o.z(), 1e-4),
                       rounded(q.x(), 1e-5), rounded(q.y(), 1e-5), rounded(q.z(), 1e-5),
                       rounded(q.w(), 1e-5)});
    }
    poses.push_back(std::move(boxes));
  }
  const nlohmann::json j = {{"links", links},
                            {"times", times},
                            {"poses", poses},
                            {"pose_format", "x y z qx qy qz qw (box centre, world frame)"}};
  write_bytes_atomically((fs::path(dir) / "postures.json").string(), j.dump() + "\n");
}

void write_trace(const std::string& dir, const sim::WalkResult& walk) {
  std::ostringstream trace;
  trace << std::setprecision(9)
        << "t,base_x,base_y,base_z,trunk_roll_deg,trunk_pitch_deg,cop_x,cop_y,cop_margin_m,"
           "normal_force_left_n,normal_force_right_n,slip_m,scene_contact,floor_contact_other\n";
  for (const sim::TraceRow& t : walk.trace) {
    trace << t.t << ',' << t.base.x() << ',' << t.base.y() << ',' << t.base.z() << ','
          << t.trunk_roll_deg << ',' << t.trunk_pitch_deg << ',' << t.cop.x() << ',' << t.cop.y()
          << ',' << t.cop_margin_m << ',' << t.normal_force_left << ',' << t.normal_force_right
          << ',' << t.slip_m << ',' << (t.scene_contact ? 1 : 0) << ','
          << (t.floor_contact_other ? 1 : 0) << '\n';
  }
  write_bytes_atomically((fs::path(dir) / "trace.csv").string(), trace.str());
}

}  // namespace gridwalk::report
