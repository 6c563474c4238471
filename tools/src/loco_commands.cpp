// gridwalk pattern.
#include <cmath>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "cli_util.hpp"
#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/pattern_generator.hpp"
#include "gridwalk/loco/robot_config.hpp"
#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/loco/walk_plan.hpp"
#include "gridwalk/report/figures.hpp"
#include "gridwalk/report/run_files.hpp"
#include "gridwalk/sim/physics.hpp"
#include "gridwalk/sim/scene.hpp"

namespace gridwalk::tools {
namespace {

using namespace gridwalk::loco;

struct PatternArgs {
  std::string steps, out, robot, robot_config, model = "time-varying";
  bool no_compensation = false;
};

// The robot's configuration (--robot-config, checked against its URDF; without one the
// project's defaults, whose joints another robot may lack: the generator names what it needs).
RobotConfig robot_config_for(const std::string& path, const RobotModel& model) {
  if (path.empty()) return RobotConfig::defaults();
  const RobotConfig c = RobotConfig::load(path);
  c.check(model);
  return c;
}

// The configuration into the generator's options; for a robot given by one (`given`), H of the
// view control is its standard posture's height (the project's robot keeps the paper's 1.5 m).
void apply_config(const RobotConfig& c, bool given, const RobotModel& model, PatternOptions* o) {
  if (given) {
    c.apply(o, model);
  } else {
    c.apply(o);
  }
}

PreviewModel parse_model(const std::string& text) {
  if (text == "time-varying") return PreviewModel::kTimeVarying;
  if (text == "fixed") return PreviewModel::kFixedGains;
  if (text == "rescheduled") return PreviewModel::kRescheduled;
  throw InputError("preview-model = " + text + " (expected time-varying, fixed or rescheduled)");
}

int run_pattern(const PatternArgs& a) {
  const WalkPlan plan = load_walk_plan(a.steps);
  if (a.out.size() < 4 || a.out.substr(a.out.size() - 4) != ".csv")
    throw InputError("--out = " + a.out + " (expected a .csv file)");
  RobotModel model = RobotModel::load(a.robot.empty() ? default_robot_path() : a.robot);
  PatternOptions o;
  apply_config(robot_config_for(a.robot_config, model), !a.robot_config.empty(), model, &o);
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

  report::PatternDetail detail;
  detail.model = &model;
  detail.multibody = &mb;
  detail.gravity = o.preview.gravity;
  report::write_pattern_csv(a.out, pattern, 1, detail);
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
  std::string steps, scene, out, robot, robot_config;
  bool no_compensation = false, no_stabilizer = false, compare = false, no_figures = false;
  sim::PhysicsOptions physics;
  std::optional<double> friction;  // --friction MU
  std::optional<double> contact_stiffness;  // --contact-stiffness K (over the configuration's)
};

// One walk into `dir`: trace.csv, pattern.csv, footsteps.csv, postures.json, summary.json.
nlohmann::json walk_once(const WalkArgs& a, const std::string& dir, bool compensation) {
  const WalkPlan plan = load_walk_plan(a.steps);
  const sim::Scene scene = a.scene.empty() ? sim::Scene() : sim::load_scene(a.scene);
  const std::string urdf = a.robot.empty() ? default_robot_path() : a.robot;
  sim::PhysicsOptions po = a.physics;
  if (a.friction) po.set_friction(*a.friction);
  po.stabilizer = !a.no_stabilizer;
  RobotModel model = RobotModel::load(urdf);
  const RobotConfig config = robot_config_for(a.robot_config, model);
  if (!a.robot_config.empty()) sim::apply_robot_config(config, model, &po);
  if (a.contact_stiffness) po.contact_stiffness = *a.contact_stiffness;  // over the configuration's
  po.validate();
  PatternOptions o;
  apply_config(config, !a.robot_config.empty(), model, &o);
  o.com_compensation = compensation;
  PatternGenerator generator(model, o);
  const Pattern pattern = generator.generate(plan);
  sim::WalkSimulator simulator(model, scene, po);
  simulator.check_soles(pattern.samples.front().posture);  // before anything is written
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir, ec))
    throw InputError("--out = " + dir + " (cannot create the folder)");
  std::cerr << "gridwalk walk: simulating "
            << format_number(pattern.samples.back().t + po.extra_stand_s) << " s"
            << (compensation ? "" : " without CoM compensation") << std::endl;
  const sim::WalkResult r = simulator.run(pattern);
  const std::filesystem::path out(dir);
  report::write_trace(dir, r);
  report::write_pattern_files(dir, pattern, generator.sole());
  report::write_postures(dir, r);
  nlohmann::json summary = report::walk_summary(r, po);
  summary["steps"] = a.steps;
  summary["scene"] = a.scene;
  summary["robot"] = urdf;
  summary["com_compensation"] = o.com_compensation;
  write_bytes_atomically((out / report::run_file::kSummary).string(), summary.dump(2) + "\n");
  return summary;
}

// The figures of a walk folder into dir/figures; the failures are returned.
std::vector<std::string> walk_figures(const std::string& dir, nlohmann::json* made) {
  const std::string figures = (std::filesystem::path(dir) / "figures").string();
  std::vector<std::string> failures;
  for (const auto& [name, make] :
       std::vector<std::pair<std::string, std::function<report::Figure()>>>{
           {"attitude", [&] { return report::plot_attitude(dir, figures); }},
           {"zmp_com", [&] { return report::plot_zmp_com(dir, figures); }},
           {"snapshots", [&] { return report::plot_snapshots(dir, figures, 8); }}}) {
    try {
      const report::Figure f = make();
      made->push_back((std::filesystem::path(figures) / (f.stem + ".png")).string());
    } catch (const std::exception& e) {
      failures.push_back(name + ": " + e.what());
    }
  }
  return failures;
}

int run_walk(const WalkArgs& a) {
  // The scene the snapshots draw (an empty one: the floor).
  const auto save_scene = [&](const std::string& dir) {
    const sim::Scene scene = a.scene.empty() ? sim::Scene() : sim::load_scene(a.scene);
    write_bytes_atomically((std::filesystem::path(dir) / "scene.yaml").string(),
                           sim::format_scene(scene));
  };
  nlohmann::json figures = nlohmann::json::array();
  std::vector<std::string> failures;
  if (!a.compare) {
    nlohmann::json summary = walk_once(a, a.out, !a.no_compensation);
    save_scene(a.out);
    if (!a.no_figures) failures = walk_figures(a.out, &figures);
    summary["figures"] = figures;
    summary["figure_failures"] = failures;
    print_json(summary);
  } else {
    const std::string with = (std::filesystem::path(a.out) / "with_compensation").string();
    const std::string without = (std::filesystem::path(a.out) / "without_compensation").string();
    const nlohmann::json s1 = walk_once(a, with, true);
    const nlohmann::json s2 = walk_once(a, without, false);
    save_scene(with);
    save_scene(without);
    if (!a.no_figures) {
      try {
        const report::Figure f =
            report::plot_fig9(with, without, (std::filesystem::path(a.out) / "figures").string());
        figures.push_back((std::filesystem::path(a.out) / "figures" / (f.stem + ".png")).string());
        std::cerr << "gridwalk walk: " << f.caption << std::endl;
      } catch (const std::exception& e) {
        failures.push_back(std::string("fig9: ") + e.what());
      }
    }
    print_json({{"with_compensation", s1},
                {"without_compensation", s2},
                {"figures", figures},
                {"figure_failures", failures}});
  }
  for (const std::string& f : failures) std::cerr << "gridwalk walk: not made: " << f << std::endl;
  return failures.empty() ? 0 : 1;
}

// --- gridwalk bench walk -------------------------------------------------------------------
struct BenchWalkArgs {
  std::string steps, robot;
  int runs = 3;
  double extra_stand = 3.0;
  sim::PhysicsOptions physics;
  bool reference = true;
  double reference_transition_velocity = 1e-3;
};

// The largest distance between two runs' base positions at the same record times [m].
double max_base_deviation(const sim::WalkResult& a, const sim::WalkResult& b) {
  double d = 0;
  const std::size_t n = std::min(a.trace.size(), b.trace.size());
  for (std::size_t i = 0; i < n; ++i) d = std::max(d, (a.trace[i].base - b.trace[i].base).norm());
  return d;
}

nlohmann::json walk_json(const sim::WalkResult& r, double wall_s) {
  return {{"scheme", r.scheme},
          {"fell", r.fell},
          {"fall_reason", r.fall_reason},
          {"max_trunk_tilt_deg", r.max_trunk_tilt_deg},
          {"max_slip_m", r.max_slip_m},
          {"min_cop_margin_m", r.min_cop_margin_m},
          {"sim_time_s", r.sim_time_s},
          {"wall_time_s", wall_s},
          {"real_time_factor", wall_s > 0 ? r.sim_time_s / wall_s : 0.0},
          {"integrator_steps", r.integrator_steps},
          {"force_evaluations", r.force_evaluations}};
}

int run_bench_walk(const BenchWalkArgs& a) {
  if (a.runs < 1) throw InputError("--runs = " + std::to_string(a.runs) + " (expected >= 1)");
  sim::PhysicsOptions po = a.physics;
  po.extra_stand_s = a.extra_stand;
  po.posture_dt_s = 0;
  po.validate();
  RobotModel model = RobotModel::load(a.robot.empty() ? default_robot_path() : a.robot);
  PatternGenerator generator(model, PatternOptions());
  const Pattern pattern = generator.generate(load_walk_plan(a.steps));
  std::vector<double> wall;
  sim::WalkResult r;
  for (int i = 0; i < a.runs; ++i) {
    sim::WalkSimulator simulator(model, sim::Scene(), po);
    r = simulator.run(pattern);
    wall.push_back(r.wall_time_s);
    std::cerr << "bench walk: run " << i + 1 << "/" << a.runs << ": " << r.wall_time_s << " s"
              << std::endl;
  }
  nlohmann::json out = {{"steps", a.steps},
                        {"sim_time_s", r.sim_time_s},
                        {"runs", a.runs},
                        {"run", walk_json(r, median(wall))},
                        {"wall_time_s_all", wall},
                        {"options",
                         {{"scheme", po.scheme},
                          {"step_s", po.fixed_step_s},
                          {"friction_stiffness", po.friction_stiffness},
                          {"friction_damping", po.friction_damping}}}};
  if (a.reference) {
    // The tight reference: Simbody's compliant contact with friction regularised at 1 mm/s.
    sim::PhysicsOptions ro = po;
    ro.scheme = "simbody";
    ro.transition_velocity = a.reference_transition_velocity;
    std::cerr << "bench walk: the reference (simbody scheme, transition velocity "
              << ro.transition_velocity << " m/s), about 2 min" << std::endl;
    sim::WalkSimulator reference(model, sim::Scene(), ro);
    const sim::WalkResult ref = reference.run(pattern);
    out["reference"] = walk_json(ref, ref.wall_time_s);
    out["reference"]["transition_velocity"] = ro.transition_velocity;
    out["max_base_deviation_m"] = max_base_deviation(r, ref);
    out["speedup_vs_reference"] = ref.wall_time_s / median(wall);
  }
  print_json(out);
  return 0;
}

}  // namespace

void add_loco_commands(CLI::App& app, CLI::App* bench) {
  {
    auto a = std::make_shared<BenchWalkArgs>();
    CLI::App* sub = bench->add_subcommand(
        "walk",
        "a walk in physics: real-time factor (median of runs), slip, tilt, and the "
        "largest base deviation from a tight reference run");
    sub->add_option("--steps", a->steps, "step file (e.g. datasets/walks/flat_3m_walk.yaml)")
        ->required();
    sub->add_option("--robot", a->robot, "robot URDF (default: the project's gridwalker)");
    sub->add_option("--runs", a->runs, "timed runs")->capture_default_str();
    sub->add_option("--extra-stand", a->extra_stand, "seconds of standing after the pattern")
        ->capture_default_str();
    sub->add_option("--scheme", a->physics.scheme, "fixed-step or simbody")->capture_default_str();
    sub->add_option("--step", a->physics.fixed_step_s, "the fixed-step scheme's step [s]")
        ->capture_default_str();
    sub->add_option("--transition-velocity", a->physics.transition_velocity,
                    "simbody scheme: friction's regularisation [m/s]")
        ->capture_default_str();
    sub->add_option("--reference-transition-velocity", a->reference_transition_velocity,
                    "the reference run's regularisation [m/s]")
        ->capture_default_str();
    sub->add_flag("!--no-reference", a->reference, "skip the reference run");
    set_command(sub, [a] { return run_bench_walk(*a); });
  }
  {
    auto w = std::make_shared<WalkArgs>();
    CLI::App* sub =
        app.add_subcommand("walk", "the walking pattern of a step file in Simbody physics");
    sub->add_option("--steps", w->steps, "step file (YAML)")->required();
    sub->add_option("--scene", w->scene,
                    "scene YAML whose boxes and gates are obstacles (touches are counted)");
    sub->add_option("--out", w->out,
                    "output folder: summary.json, trace.csv, pattern.csv, footsteps.csv, "
                    "postures.json, figures/")
        ->required();
    sub->add_option("--robot", w->robot, "robot URDF (default: the project's gridwalker)");
    sub->add_option("--robot-config", w->robot_config,
                    "the robot's configuration YAML: legs, soles, cameras, trunk, neck, "
                    "postures, gains (default: the project's, datasets/robots/gridwalker.yaml)");
    sub->add_flag("--no-compensation", w->no_compensation,
                  "do not compensate the upper body's CoM shift");
    sub->add_flag("--no-stabilizer", w->no_stabilizer, "switch the ankle stabilizer off");
    sub->add_flag("--compare-compensation", w->compare,
                  "walk twice, with and without CoM compensation (OUT/with_compensation, "
                  "OUT/without_compensation), and draw the paper's Fig. 9 (OUT/figures/fig9)");
    sub->add_flag("--no-figures", w->no_figures, "write the data only");
    sub->add_option("--scheme", w->physics.scheme,
                    "fixed-step (anchored friction, semi-explicit Euler at --step) or simbody "
                    "(Simbody's compliant contact and error-controlled integrators)")
        ->capture_default_str();
    sub->add_option("--step", w->physics.fixed_step_s,
                    "the fixed-step scheme's step [s] (divides the 5 ms records)")
        ->capture_default_str();
    sub->add_option("--contact-stiffness", w->contact_stiffness,
                    "the soles' material stiffness [N/m] (a corner's spring is half of it; "
                    "default: the robot configuration's soles.stiffness, else 100000)");
    sub->add_option("--friction-stiffness", w->physics.friction_stiffness,
                    "fixed-step scheme: the anchored friction spring per sole corner [N/m]")
        ->capture_default_str();
    sub->add_option("--friction-damping", w->physics.friction_damping,
                    "fixed-step scheme: its damper [N s/m]")
        ->capture_default_str();
    CLI::Option* mu_s = sub->add_option("--static-friction", w->physics.static_friction,
                                        "the soles' static friction coefficient")
                            ->capture_default_str();
    CLI::Option* mu_d = sub->add_option("--dynamic-friction", w->physics.dynamic_friction,
                                        "the soles' dynamic friction coefficient")
                            ->capture_default_str();
    sub->add_option("--friction", w->friction,
                    "the soles' friction coefficient MU: static MU, dynamic 0.8 MU (as the "
                    "defaults 1.0 and 0.8)")
        ->excludes(mu_s)
        ->excludes(mu_d);
    sub->add_option("--accuracy", w->physics.accuracy, "simbody scheme: integrator accuracy")
        ->capture_default_str();
    sub->add_option("--integrator", w->physics.integrator,
                    "simbody scheme: semi-explicit-euler2, runge-kutta-merson or cpodes")
        ->capture_default_str();
    sub->add_option("--mass-scale", w->physics.mass_scale, "scale every link's mass")
        ->capture_default_str();
    sub->add_option("--transition-velocity", w->physics.transition_velocity,
                    "simbody scheme: friction's stick-slip regularisation [m/s]: smaller slips "
                    "less, runs slower")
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
  sub->add_option("--robot-config", a->robot_config,
                  "the robot's configuration YAML: legs, soles, cameras, trunk, neck, postures, "
                  "gains (default: the project's, datasets/robots/gridwalker.yaml)");
  sub->add_option("--preview-model", a->model, "time-varying, fixed or rescheduled")
      ->capture_default_str();
  sub->add_flag("--no-compensation", a->no_compensation,
                "do not compensate the upper body's CoM shift");
  set_command(sub, [a] { return run_pattern(*a); });
}

}  // namespace gridwalk::tools
