// gridwalk pattern.
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli_util.hpp"
#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/pattern_generator.hpp"
#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/loco/walk_plan.hpp"
#include "gridwalk/sim/physics.hpp"
#include "gridwalk/sim/scene.hpp"

namespace gridwalk::tools {
namespace {

using namespace gridwalk::loco;

struct PatternArgs {
  std::string steps, out, robot, model = "time-varying";
  bool no_compensation = false;
};

PreviewModel parse_model(const std::string& text) {
  if (text == "time-varying") return PreviewModel::kTimeVarying;
  if (text == "fixed") return PreviewModel::kFixedGains;
  if (text == "rescheduled") return PreviewModel::kRescheduled;
  throw InputError("preview-model = " + text + " (expected time-varying, fixed or rescheduled)");
}

std::string pattern_csv_header(const RobotModel& model) {
  std::ostringstream out;
  out << std::setprecision(9);
  out << "t,base_x,base_y,base_z,base_qx,base_qy,base_qz,base_qw";
  for (const JointInfo& j : model.joints()) out << ',' << j.name;
  out << ",com_x,com_y,com_z,com_plan_x,com_plan_y,com_plan_z,zmp_ref_x,zmp_ref_y,zmp_cart_x,zmp_"
         "cart_y,"
         "zmp_multibody_x,zmp_multibody_y,support_margin_m,support\n";
  return out.str();
}

int run_pattern(const PatternArgs& a) {
  const WalkPlan plan = load_walk_plan(a.steps);
  if (a.out.size() < 4 || a.out.substr(a.out.size() - 4) != ".csv")
    throw InputError("--out = " + a.out + " (expected a .csv file)");
  RobotModel model = RobotModel::load(a.robot.empty() ? default_robot_path() : a.robot);
  PatternOptions o;
  o.preview.model = parse_model(a.model);
  o.com_compensation = !a.no_compensation;
  PatternGenerator generator(model, o);
  const double t0 = now_s();
  const Pattern pattern = generator.generate(plan);
  const double compute_ms = 1000 * (now_s() - t0);
  const double t1 = now_s();
  const MultibodyZmp mb = multibody_zmp(model, pattern, generator.sole());
  const double evaluation_ms = 1000 * (now_s() - t1);

  // The other preview models on the same references, for comparison.
  nlohmann::json by_model;
  for (PreviewModel m :
       {PreviewModel::kFixedGains, PreviewModel::kRescheduled, PreviewModel::kTimeVarying}) {
    if (m == o.preview.model) {
      by_model[preview_model_name(m)] = pattern.zmp_error_max_m;
      continue;
    }
    std::vector<Eigen::Vector2d> ref;
    std::vector<double> z, zdd;
    for (const PatternSample& s : pattern.samples) {
      ref.push_back(s.zmp_ref);
      z.push_back(s.z);
      zdd.push_back(s.zdd);
    }
    PreviewOptions po = o.preview;
    po.model = m;
    by_model[preview_model_name(m)] =
        max_zmp_error(run_preview_control(po, ref, z, zdd), ref, z, zdd, po.gravity);
  }

  const std::string csv = pattern_csv_header(model);
  std::ostringstream rows;
  rows << std::setprecision(9);
  const double g = o.preview.gravity;
  for (std::size_t k = 0; k < pattern.samples.size(); ++k) {
    const PatternSample& s = pattern.samples[k];
    const Eigen::Quaterniond q(s.posture.X_WB.linear());
    const Eigen::Vector3d b = s.posture.X_WB.translation();
    rows << s.t << ',' << b.x() << ',' << b.y() << ',' << b.z() << ',' << q.x() << ',' << q.y()
         << ',' << q.z() << ',' << q.w();
    for (int j = 0; j < model.num_joints(); ++j) rows << ',' << s.posture.q[j];
    model.set_posture(s.posture);
    const Eigen::Vector3d c = model.com();
    rows << ',' << c.x() << ',' << c.y() << ',' << c.z() << ',' << s.com_plan.x[0] << ','
         << s.com_plan.y[0] << ',' << s.z << ',' << s.zmp_ref.x() << ',' << s.zmp_ref.y() << ','
         << cart_table_zmp(s.com_plan.x[0], s.com_plan.x[2], s.z, s.zdd, g) << ','
         << cart_table_zmp(s.com_plan.y[0], s.com_plan.y[2], s.z, s.zdd, g) << ',' << mb.zmp[k].x()
         << ',' << mb.zmp[k].y() << ',' << mb.margin[k] << ','
         << (s.support == Support::kDouble ? "double"
             : s.support == Support::kLeft ? "left"
                                           : "right")
         << '\n';
  }
  write_bytes_atomically(a.out, csv + rows.str());
  print_json({{"steps", a.steps},
              {"out", a.out},
              {"robot", model.source()},
              {"samples", pattern.samples.size()},
              {"dt_s", pattern.dt},
              {"duration_s", pattern.samples.back().t},
              {"preview_model", preview_model_name(o.preview.model)},
              {"com_compensation", o.com_compensation},
              {"zmp_error_max_m", pattern.zmp_error_max_m},
              {"zmp_error_max_m_by_preview_model", by_model},
              {"multibody_zmp_error_max_m", mb.error_max_m},
              {"min_support_margin_m", mb.min_margin_m},
              {"compute_ms", compute_ms},
              {"evaluation_ms", evaluation_ms}});
  return 0;
}

struct WalkArgs {
  std::string steps, scene, out, robot;
  bool no_compensation = false, no_stabilizer = false;
  sim::PhysicsOptions physics;
};

int run_walk(const WalkArgs& a) {
  const WalkPlan plan = load_walk_plan(a.steps);
  const sim::Scene scene = a.scene.empty() ? sim::Scene() : sim::load_scene(a.scene);
  const std::string urdf = a.robot.empty() ? default_robot_path() : a.robot;
  sim::PhysicsOptions po = a.physics;
  po.stabilizer = !a.no_stabilizer;
  po.validate();
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);
  if (!std::filesystem::is_directory(a.out, ec))
    throw InputError("--out = " + a.out + " (cannot create the folder)");
  RobotModel model = RobotModel::load(urdf);
  PatternOptions o;
  o.com_compensation = !a.no_compensation;
  PatternGenerator generator(model, o);
  const Pattern pattern = generator.generate(plan);
  sim::WalkSimulator simulator(urdf, scene, po);
  std::cerr << "gridwalk walk: simulating "
            << format_number(pattern.samples.back().t + po.extra_stand_s) << " s" << std::endl;
  const sim::WalkResult r = simulator.run(pattern);
  std::ostringstream csv;
  csv << std::setprecision(9)
      << "t,base_x,base_y,base_z,trunk_roll_deg,trunk_pitch_deg,cop_x,cop_y,cop_margin_m,normal_"
         "force_left_n,"
         "normal_force_right_n,slip_m,scene_contact,floor_contact_other\n";
  for (const sim::TraceRow& t : r.trace) {
    csv << t.t << ',' << t.base.x() << ',' << t.base.y() << ',' << t.base.z() << ','
        << t.trunk_roll_deg << ',' << t.trunk_pitch_deg << ',' << t.cop.x() << ',' << t.cop.y()
        << ',' << t.cop_margin_m << ',' << t.normal_force_left << ',' << t.normal_force_right << ','
        << t.slip_m << ',' << (t.scene_contact ? 1 : 0) << ',' << (t.floor_contact_other ? 1 : 0)
        << '\n';
  }
  const std::filesystem::path out(a.out);
  write_bytes_atomically((out / "trace.csv").string(), csv.str());
  nlohmann::json summary = {
      {"steps", a.steps},
      {"scene", a.scene},
      {"robot", urdf},
      {"com_compensation", o.com_compensation},
      {"stabilizer", po.stabilizer},
      {"integrator", po.integrator},
      {"accuracy", po.accuracy},
      {"mass_scale", po.mass_scale},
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
      {"measured_steps", r.measured_steps}};
  nlohmann::json saturated = nlohmann::json::object();
  for (const auto& [name, share] : r.saturated_joints) saturated[name] = share;
  summary["saturated_joints"] = saturated;
  write_bytes_atomically((out / "summary.json").string(), summary.dump(2) + "\n");
  print_json(summary);
  return 0;
}

}  // namespace

void add_loco_commands(CLI::App& app) {
  {
    auto w = std::make_shared<WalkArgs>();
    CLI::App* sub =
        app.add_subcommand("walk", "the walking pattern of a step file in Simbody physics");
    sub->add_option("--steps", w->steps, "step file (YAML)")->required();
    sub->add_option("--scene", w->scene,
                    "scene YAML whose boxes and gates are obstacles (touches are counted)");
    sub->add_option("--out", w->out, "output folder: summary.json, trace.csv")->required();
    sub->add_option("--robot", w->robot, "robot URDF (default: the project's gridwalker)");
    sub->add_flag("--no-compensation", w->no_compensation,
                  "do not compensate the upper body's CoM shift");
    sub->add_flag("--no-stabilizer", w->no_stabilizer, "switch the ankle stabilizer off");
    sub->add_option("--accuracy", w->physics.accuracy, "integrator accuracy")
        ->capture_default_str();
    sub->add_option("--integrator", w->physics.integrator,
                    "semi-explicit-euler2, runge-kutta-merson or cpodes")
        ->capture_default_str();
    sub->add_option("--mass-scale", w->physics.mass_scale, "scale every link's mass")
        ->capture_default_str();
    sub->add_option("--transition-velocity", w->physics.transition_velocity,
                    "friction's stick-slip regularisation [m/s]: smaller slips less, runs slower")
        ->capture_default_str();
    sub->add_option("--extra-stand", w->physics.extra_stand_s,
                    "seconds of standing after the pattern")
        ->capture_default_str();
    set_command(sub, [w] { return run_walk(*w); });
  }
  auto a = std::make_shared<PatternArgs>();
  CLI::App* sub = app.add_subcommand(
      "pattern", "the whole-body walking pattern of a step file, checked on the multibody model");
  sub->add_option("--steps", a->steps, "step file (YAML)")->required();
  sub->add_option("--out", a->out, "whole-body trajectory at 5 ms (CSV)")->required();
  sub->add_option("--robot", a->robot, "robot URDF (default: the project's gridwalker)");
  sub->add_option("--preview-model", a->model, "time-varying, fixed or rescheduled")
      ->capture_default_str();
  sub->add_flag("--no-compensation", a->no_compensation,
                "do not compensate the upper body's CoM shift");
  set_command(sub, [a] { return run_pattern(*a); });
}

}  // namespace gridwalk::tools
