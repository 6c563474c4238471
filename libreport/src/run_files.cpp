#include "gridwalk/report/run_files.hpp"

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/core/tum.hpp"
#include "gridwalk/loco/preview_control.hpp"
#include "gridwalk/map/map_export.hpp"
#include "gridwalk/map/octomap_layer.hpp"

namespace gridwalk::report {
namespace fs = std::filesystem;
namespace {

double yaw_of(const Eigen::Isometry3d& X) { return std::atan2(X.linear()(1, 0), X.linear()(0, 0)); }

double rounded(double v, double unit) { return std::round(v / unit) * unit; }

}  // namespace

CsvWriter::CsvWriter(std::vector<std::string> columns, int precision)
    : columns_(std::move(columns)), precision_(precision) {
  for (std::size_t c = 0; c < columns_.size(); ++c) out_ += (c ? "," : "") + columns_[c];
  out_ += '\n';
}

void CsvWriter::add(const std::vector<double>& row) {
  if (row.size() != columns_.size())
    throw std::logic_error("csv row of " + std::to_string(row.size()) + " values for " +
                           std::to_string(columns_.size()) + " columns (" + columns_.front() +
                           ", ...)");
  std::ostringstream line;
  line << std::setprecision(precision_);
  for (std::size_t c = 0; c < row.size(); ++c) line << (c ? "," : "") << row[c];
  line << '\n';
  out_ += line.str();
  ++rows_;
}

void CsvWriter::write(const std::string& path) const { write_bytes_atomically(path, out_); }

std::vector<std::string> pattern_columns(const loco::RobotModel* model, bool multibody) {
  std::vector<std::string> c = {"t_s",           "zmp_ref_x_m",   "zmp_ref_y_m",  "com_x_m",
                                "com_y_m",       "com_z_m",       "support",      "left_x_m",
                                "left_y_m",      "left_yaw_rad",  "right_x_m",    "right_y_m",
                                "right_yaw_rad", "com_error_x_m", "com_error_y_m"};
  if (!model) return c;
  for (const char* n :
       {"base_x_m", "base_y_m", "base_z_m", "base_qx", "base_qy", "base_qz", "base_qw"})
    c.emplace_back(n);
  for (const loco::JointInfo& j : model->joints()) c.push_back(j.name + "_rad");
  for (const char* n :
       {"com_model_x_m", "com_model_y_m", "com_model_z_m", "zmp_cart_x_m", "zmp_cart_y_m"})
    c.emplace_back(n);
  if (multibody)
    for (const char* n : {"zmp_multibody_x_m", "zmp_multibody_y_m", "support_margin_m"})
      c.emplace_back(n);
  return c;
}

void write_pattern_csv(const std::string& path, const loco::Pattern& pattern, int every,
                       const PatternDetail& detail) {
  if (every < 1) throw InputError("pattern files: every = " + std::to_string(every) + " (>= 1)");
  if (detail.multibody && detail.multibody->zmp.size() != pattern.samples.size())
    throw std::logic_error("pattern.csv: the multibody ZMP is not the pattern's");
  CsvWriter csv(pattern_columns(detail.model, detail.multibody != nullptr), detail.model ? 9 : 7);
  std::optional<loco::RobotState> state;
  if (detail.model) state.emplace(*detail.model);
  for (std::size_t i = 0; i < pattern.samples.size(); ++i) {
    if (i % static_cast<std::size_t>(every) != 0 && i + 1 != pattern.samples.size()) continue;
    const loco::PatternSample& s = pattern.samples[i];
    std::vector<double> row = {s.t,
                               s.zmp_ref.x(),
                               s.zmp_ref.y(),
                               s.com_plan.x.x(),
                               s.com_plan.y.x(),
                               s.z,
                               static_cast<double>(static_cast<int>(s.support)),
                               s.X_WLsole.translation().x(),
                               s.X_WLsole.translation().y(),
                               yaw_of(s.X_WLsole),
                               s.X_WRsole.translation().x(),
                               s.X_WRsole.translation().y(),
                               yaw_of(s.X_WRsole),
                               s.com_error.x(),
                               s.com_error.y()};
    if (detail.model) {
      const loco::RobotModel& model = *detail.model;
      const Eigen::Quaterniond q(s.posture.X_WB.linear());
      const Eigen::Vector3d b = s.posture.X_WB.translation();
      for (const double v : {b.x(), b.y(), b.z(), q.x(), q.y(), q.z(), q.w()}) row.push_back(v);
      for (int j = 0; j < model.num_joints(); ++j) row.push_back(s.posture.q[j]);
      state->set_posture(s.posture);
      const Eigen::Vector3d c = state->com();
      const double g = detail.gravity;
      for (const double v : {c.x(), c.y(), c.z(),
                             loco::cart_table_zmp(s.com_plan.x[0], s.com_plan.x[2], s.z, s.zdd, g),
                             loco::cart_table_zmp(s.com_plan.y[0], s.com_plan.y[2], s.z, s.zdd, g)})
        row.push_back(v);
      if (detail.multibody) {
        row.push_back(detail.multibody->zmp[i].x());
        row.push_back(detail.multibody->zmp[i].y());
        row.push_back(detail.multibody->margin[i]);
      }
    }
    csv.add(row);
  }
  csv.write(path);
}

void write_pattern_files(const std::string& dir, const loco::Pattern& pattern,
                         const loco::SoleShape& sole, int every) {
  write_pattern_csv((fs::path(dir) / run_file::kPattern).string(), pattern, every);
  CsvWriter steps({"left", "t_s", "x_m", "y_m", "yaw_rad", "sole_x_min_m", "sole_x_max_m",
                   "sole_y_min_m", "sole_y_max_m"});
  Eigen::Vector3d last[2];
  bool placed[2] = {false, false};
  for (const loco::PatternSample& s : pattern.samples) {
    // A sole is placed when it bears weight somewhere it has not stood before.
    for (int foot = 0; foot < 2; ++foot) {
      const bool left = foot == 0;
      const bool loaded = s.support == loco::Support::kDouble ||
                          s.support == (left ? loco::Support::kLeft : loco::Support::kRight);
      const Eigen::Isometry3d& X = left ? s.X_WLsole : s.X_WRsole;
      if (!loaded || (placed[foot] && (X.translation() - last[foot]).norm() < 1e-3)) continue;
      placed[foot] = true;
      last[foot] = X.translation();
      steps.add({left ? 1.0 : 0.0, s.t, X.translation().x(), X.translation().y(), yaw_of(X),
                 sole.x_min, sole.x_max, sole.y_min, sole.y_max});
    }
  }
  steps.write((fs::path(dir) / run_file::kFootsteps).string());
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
  write_bytes_atomically((fs::path(dir) / run_file::kPostures).string(), j.dump() + "\n");
}

void write_trace(const std::string& dir, const sim::WalkResult& walk) {
  CsvWriter trace({"t", "base_x", "base_y", "base_z", "trunk_roll_deg", "trunk_pitch_deg", "cop_x",
                   "cop_y", "cop_margin_m", "normal_force_left_n", "normal_force_right_n", "slip_m",
                   "scene_contact", "floor_contact_other"},
                  9);
  for (const sim::TraceRow& t : walk.trace)
    trace.add({t.t, t.base.x(), t.base.y(), t.base.z(), t.trunk_roll_deg, t.trunk_pitch_deg,
               t.cop.x(), t.cop.y(), t.cop_margin_m, t.normal_force_left, t.normal_force_right,
               t.slip_m, t.scene_contact ? 1.0 : 0.0, t.floor_contact_other ? 1.0 : 0.0});
  trace.write((fs::path(dir) / run_file::kTrace).string());
}

void write_fig13(const std::string& dir, const sim::GateSimResult& r, const sim::Scene& scene) {
  CsvWriter space({"x_m", "y_m", "free_height_m", "free_width_m", "left_y_m", "right_y_m"}, 6);
  for (const sim::SpaceRecord& s : r.space)
    space.add({s.x, s.y, s.free_height_m, s.free_width_m, s.left_y_m, s.right_y_m});
  CsvWriter steps({"t_s", "x_m", "y_m", "waist_height_m", "robot_width_m", "robot_height_m",
                   "free_width_m", "free_height_m", "duck_level", "narrow_level", "free_left_y_m",
                   "free_right_y_m", "gaze_rad"},
                  6);
  for (const sim::StepRecord& s : r.steps)
    steps.add({s.t, s.x, s.y, s.waist_height_m, s.robot_width_m, s.robot_height_m, s.free_width_m,
               s.free_height_m, static_cast<double>(s.duck), static_cast<double>(s.narrow),
               s.free_left_m, s.free_right_m, s.gaze_rad});
  CsvWriter gates({"x_front_m", "x_back_m", "opening_width_m", "opening_height_m",
                   "opening_center_y_m", "opening_bottom_m"},
                  6);
  for (const sim::Gate& g : scene.gates)
    for (const sim::Opening& op : g.openings)  // one row per opening
      gates.add({g.x, g.x + g.thickness, op.width, op.height, op.center_y, op.bottom});
  space.write((fs::path(dir) / run_file::kFig13Space).string());
  steps.write((fs::path(dir) / run_file::kFig13Steps).string());
  gates.write((fs::path(dir) / run_file::kFig13Gates).string());
}

void write_paths(const std::string& dir, const sim::GateSimResult& r) {
  CsvWriter paths(
      {"t_s", "true_x_m", "true_y_m", "true_z_m", "estimate_x_m", "estimate_y_m", "estimate_z_m",
       "odometry_x_m", "odometry_y_m", "odometry_z_m", "estimate_error_m", "odometry_error_m"},
      9);
  for (std::size_t k = 0; k < r.base_truth.size(); ++k) {
    const Eigen::Vector3d t = r.base_truth[k].X_WS.translation(),
                          e = r.base_estimates[k].X_WS.translation(),
                          l = r.base_odometry[k].X_WS.translation();
    paths.add({r.base_truth[k].stamp, t.x(), t.y(), t.z(), e.x(), e.y(), e.z(), l.x(), l.y(), l.z(),
               (e - t).norm(), (l - t).norm()});
  }
  paths.write((fs::path(dir) / run_file::kPaths).string());
}

nlohmann::json walk_summary(const sim::WalkResult& r, const sim::PhysicsOptions& po) {
  nlohmann::json saturated = nlohmann::json::object();
  for (const auto& [name, share] : r.saturated_joints) saturated[name] = share;
  return {{"stabilizer", po.stabilizer},
          {"scheme", po.scheme},
          {"step_s", po.fixed_step_s},
          {"integrator", po.integrator},
          {"accuracy", po.accuracy},
          {"mass_scale", po.mass_scale},
          {"contact_stiffness", po.contact_stiffness},
          {"static_friction", po.static_friction},
          {"dynamic_friction", po.dynamic_friction},
          {"fell", r.fell},
          {"fall_reason", r.fall_reason},
          {"fall_time_s", r.fall_time_s},
          {"max_trunk_tilt_deg", r.max_trunk_tilt_deg},
          {"max_trunk_roll_deg", r.max_trunk_roll_deg},
          {"max_trunk_pitch_deg", r.max_trunk_pitch_deg},
          {"max_slip_m", r.max_slip_m},
          {"scene_contacts", r.scene_contacts},
          {"min_clearance_m", r.min_clearance_m},
          {"min_clearance_link", r.min_clearance_link},
          {"min_clearance_t_s", r.min_clearance_t_s},
          {"scene_contact_links", r.scene_contact_links},
          {"other_body_on_floor", r.other_body_on_floor},
          {"standing_height_m", r.standing_height_m},
          {"min_base_height_m", r.min_base_height_m},
          {"min_cop_margin_m", r.min_cop_margin_m},
          {"sim_time_s", r.sim_time_s},
          {"wall_time_s", r.wall_time_s},
          {"real_time_factor", r.wall_time_s > 0 ? r.sim_time_s / r.wall_time_s : 0.0},
          {"integrator_steps", r.integrator_steps},
          {"force_evaluations", r.force_evaluations},
          {"measured_steps", r.measured_steps},
          {"saturated_joints", saturated}};
}

// A bound of the map, or null where it has none (a growing map).
namespace {
nlohmann::json finite_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}
}  // namespace

nlohmann::json gate_summary(const sim::GateSimResult& r, const sim::GateSimOptions& o,
                            double goal_x_m, double goal_y_m, const std::string& scene_label) {
  const double total = r.wall_time_s > 0 ? r.wall_time_s : 1;
  // What the stages do not account for: free space, bookkeeping, progress.
  const sim::StageTimes& st = r.times;
  const double staged =
      st.render_s + st.vision_s + st.stereo_s + st.map_s + st.plan_s + st.pattern_s + st.physics_s;
  const double other_s = std::max(0.0, total - staged);
  // The views during a step overlap the physics: shares are of the stages' sum (with other).
  const double share_of = std::max(1e-9, staged + other_s);
  nlohmann::json stage_wall = st;
  stage_wall["other"] = other_s;
  nlohmann::json share = nlohmann::json::object();
  for (const auto& [name, v] : stage_wall.items()) share[name] = v.get<double>() / share_of;
  return {{"scene", scene_label},
          {"gates_total", r.gates_total},
          {"gates_passed", r.gates_passed},
          {"stopped", r.stopped},
          {"interrupted", r.interrupted},
          {"stop_reason", r.stop_reason},
          {"stop_x_m", std::isfinite(r.stop_x_m) ? nlohmann::json(r.stop_x_m) : nlohmann::json()},
          {"goal_reached", r.goal_reached},
          {"goal_x_m", goal_x_m},
          {"goal_y_m", goal_y_m},
          {"goal_rule", r.goal_rule},
          {"map_layout", map::map_layout_name(o.map_layout)},
          {"map_width_m", finite_or_null(o.map_max.y() - o.map_min.y())},
          {"map_end_m", finite_or_null(o.map_max.x())},
          {"prior_free_x_m", r.prior_free_x_m},
          {"fell", r.fell},
          {"fall_reason", r.fall_reason},
          {"scene_contacts", r.scene_contacts},
          {"scene_contact_links", r.physics.scene_contact_links},
          {"min_clearance_m", r.min_clearance_m},
          {"min_clearance_link", r.physics.min_clearance_link},
          {"min_clearance_t_s", r.physics.min_clearance_t_s},
          {"final_x_m", r.final_x_m},
          {"final_rear_x_m", r.final_rear_x_m},
          {"final_front_x_m", r.final_front_x_m},
          {"max_trunk_tilt_deg", r.physics.max_trunk_tilt_deg},
          {"max_slip_m", r.physics.max_slip_m},
          {"stabilizer", o.physics.stabilizer},
          {"physics_scheme", o.physics.scheme},
          {"static_friction", o.physics.static_friction},
          {"dynamic_friction", o.physics.dynamic_friction},
          {"map_band_m", {o.map.band_near_m, o.map.band_far_m}},
          {"view_nod_rad", o.pattern.view_nod_rad},
          {"pose_source", r.pose_source},
          {"depth_source", sim::depth_source_name(o.depth_source)},
          {"camera_position_rmse_m", r.camera_position_rmse_m},
          {"camera_yaw_error_max_deg", r.camera_yaw_error_max_deg},
          {"final_position_error_m", r.final_position_error_m},
          {"odometry_final_position_error_m", r.odometry_final_position_error_m},
          {"vision_updates", r.vision_updates},
          {"vision_rejected", r.vision_rejected},
          {"vision_lost", r.vision_lost},
          {"frames", r.frames},
          {"sim_time_s", r.sim_time_s},
          {"wall_time_s", r.wall_time_s},
          {"real_time_factor", r.sim_time_s / total},
          {"stage_wall_s", stage_wall},
          {"stage_overlap_s", std::max(0.0, staged - total)},
          {"stage_share", share},
          {"steps", r.steps}};
}

nlohmann::json write_gate_run(const std::string& dir, const sim::GateSimulation& simulation,
                              const sim::Scene& scene, const sim::GateSimOptions& options,
                              const sim::GateSimResult& r, const std::string& scene_label) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir, ec)) throw InputError(dir + ": cannot create the run folder");
  const fs::path out(dir);
  // The map.
  map::write_octree((out / run_file::kOctree).string(), simulation.map());
  map::write_occupied_pcd((out / run_file::kOccupied).string(), simulation.map());
  simulation.map().save((out / run_file::kMap).string());
  // The physics trace, the pattern and the footsteps, the postures (the figures read them).
  write_trace(dir, r.physics);
  write_pattern_files(dir, r.pattern, r.physics.sole);
  write_postures(dir, r.physics);
  write_fig13(dir, r, scene);
  write_bytes_atomically((out / run_file::kScene).string(), sim::format_scene(scene));
  write_tum((out / run_file::kTruth).string(), r.cameras);  // the mapped views' true poses
  write_tum((out / run_file::kEstimate).string(), r.camera_estimates);  // ... and the map's
  write_paths(dir, r);
  const loco::PlannerOptions& p = simulation.planner().options();
  nlohmann::json summary = gate_summary(r, options, p.goal_x_m, p.goal_y_m, scene_label);
  write_bytes_atomically((out / run_file::kSummary).string(), summary.dump(2) + "\n");
  return summary;
}

}  // namespace gridwalk::report

namespace gridwalk::sim {

void to_json(nlohmann::json& j, const StepRecord& s) {
  j = {{"t", s.t},
       {"x", s.x},
       {"y", s.y},
       {"waist_height_m", s.waist_height_m},
       {"robot_width_m", s.robot_width_m},
       {"robot_height_m", s.robot_height_m},
       {"free_width_m", s.free_width_m},
       {"free_height_m", s.free_height_m},
       {"free_left_m", s.free_left_m},
       {"free_right_m", s.free_right_m},
       {"duck", s.duck},
       {"narrow", s.narrow},
       {"gaze_rad", s.gaze_rad}};
}

void to_json(nlohmann::json& j, const StageTimes& t) {
  j = {{"render", t.render_s}, {"vision", t.vision_s},   {"stereo", t.stereo_s},  {"map", t.map_s},
       {"plan", t.plan_s},     {"pattern", t.pattern_s}, {"physics", t.physics_s}};
}

}  // namespace gridwalk::sim
