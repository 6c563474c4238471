// gridwalk simulate: the closed-loop gate simulation.
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "cli_util.hpp"
#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/movable_space.hpp"
#include "gridwalk/loco/step_planner.hpp"
#include "gridwalk/map/map_export.hpp"
#include "gridwalk/map/octomap_layer.hpp"
#include "gridwalk/report/report.hpp"
#include "gridwalk/report/run_files.hpp"
#include "gridwalk/sim/gate_simulation.hpp"
#include "gridwalk/sim/scene.hpp"

namespace gridwalk::tools {
namespace {

namespace fs = std::filesystem;

struct SimulateArgs {
  std::string scene, out, robot, robot_config;
  double max_time = 300;
  double noise = 1.0;
  int seed = 1;
  int threads = 2;
  int frames_per_step = sim::GateSimOptions().frames_per_step;
  double transition_velocity = sim::GateSimOptions().physics.transition_velocity;
  std::string scheme = sim::GateSimOptions().physics.scheme;
  double step = sim::GateSimOptions().physics.fixed_step_s;
  int fill_gaps = sim::GateSimOptions().fill_gaps;
  std::optional<double> map_end, map_width;  // none: the default box, or a growing map
  std::string map_layout = "auto";
  std::vector<double> goal;  // x[, y]
  std::string band;          // near:far (empty: the paper's)
  std::optional<double> friction;
  double view_nod = sim::GateSimOptions().pattern.view_nod_rad;
  double view_lift = sim::GateSimOptions().pattern.view_lift_distance_m;
  double gaze = sim::GateSimOptions().gaze.max_rad;
  double gaze_nod = sim::GateSimOptions().pattern.view_gaze_nod_rad;
  double gaze_step = sim::GateSimOptions().gaze_step_rad;
  int gaze_max_duck = sim::GateSimOptions().gaze_max_duck;
  bool lead_route = sim::GateSimOptions().lead_route;
  bool gaze_swath = sim::GateSimOptions().gaze_swath;
  bool gaze_block = sim::GateSimOptions().gaze_block;
  double observe_margin = sim::GateSimOptions().observe_margin_m;
  double clearance = sim::GateSimOptions().planner.clearance_m;
  bool occlusion_free = sim::GateSimOptions().stereo.occlusion_free_space;
  bool check_start_posture = sim::GateSimOptions().planner.check_start_posture;
  double silhouette_bin = sim::GateSimOptions().planner.profile_bin_m;
  bool check_transitions = sim::GateSimOptions().planner.check_transitions;
  std::string pose_source = "estimated";
  std::string depth_source = "stereo";
  bool no_stabilizer = false;
  bool no_report = false;
  bool dry_run = false;
};

constexpr const char* kSilhouetteBinHelp =
    "the planner's silhouettes: where no box as high as the head over the whole length fits, "
    "their height along the path in bins this long [m], each part fitted under the space it "
    "covers (0: the boxes only; else 0.005 to 1)";

constexpr const char* kCheckTransitionsHelp =
    "true: a step that goes down as it advances also checks the postures on the way (at each "
    "quarter), going down in place first where they do not fit; false: only the posture it ends "
    "in, over the whole step";

double round_to(double v, double unit) { return std::round(v / unit) * unit; }

int run_simulate(const SimulateArgs& a) {
  const sim::Scene scene = a.scene.empty() ? sim::paper_gate_room() : sim::load_scene(a.scene);
  sim::GateSimOptions o;
  o.robot_urdf = a.robot;
  o.max_time_s = a.max_time;
  o.render.noise_sigma = a.noise;
  o.render.noise_seed = static_cast<std::uint32_t>(a.seed);
  o.render.threads = a.threads;
  o.stereo.matcher.threads = a.threads;
  o.physics.stabilizer = !a.no_stabilizer;
  o.frames_per_step = a.frames_per_step;
  if (!a.band.empty()) parse_pair("--band", a.band, &o.map.band_near_m, &o.map.band_far_m);
  o.physics.transition_velocity = a.transition_velocity;
  o.physics.scheme = a.scheme;
  o.physics.fixed_step_s = a.step;
  if (a.friction) o.physics.set_friction(*a.friction);
  o.pattern.view_nod_rad = a.view_nod;
  o.pattern.view_lift_distance_m = a.view_lift;
  o.gaze.max_rad = a.gaze;
  o.pattern.view_gaze_nod_rad = a.gaze_nod;
  o.gaze_step_rad = a.gaze_step;
  o.gaze_max_duck = a.gaze_max_duck;
  o.lead_route = a.lead_route;
  o.gaze_swath = a.gaze_swath;
  o.gaze_block = a.gaze_block;
  o.observe_margin_m = a.observe_margin;
  o.planner.clearance_m = a.clearance;
  o.stereo.occlusion_free_space = a.occlusion_free;
  o.planner.check_start_posture = a.check_start_posture;
  o.planner.profile_bin_m = a.silhouette_bin;
  o.planner.check_transitions = a.check_transitions;
  o.pose_source = sim::parse_pose_source(a.pose_source);
  o.depth_source = sim::parse_depth_source(a.depth_source);
  o.fill_gaps = a.fill_gaps;
  // The map: the paper's box where one is given (or the paper's gates are walked), else one that
  // grows with what the views reach.
  const bool box = a.map_end || a.map_width;
  if (a.map_layout == "auto") {
    o.map_layout = box || a.scene.empty() ? map::MapLayout::kDense : map::MapLayout::kSparse;
  } else if (a.map_layout == "dense" || a.map_layout == "sparse") {
    o.map_layout = a.map_layout == "dense" ? map::MapLayout::kDense : map::MapLayout::kSparse;
  } else {
    throw InputError("--map-layout = " + a.map_layout + " (auto, dense or sparse)");
  }
  if (a.map_width && (!(*a.map_width > 0) || !std::isfinite(*a.map_width)))
    throw InputError("--map-width = " + format_number(*a.map_width) + " (> 0 m)");
  if (o.map_layout == map::MapLayout::kSparse && !box) {
    o.map_min.x() = o.map_min.y() = -std::numeric_limits<double>::infinity();
    o.map_max.x() = o.map_max.y() = std::numeric_limits<double>::infinity();
  }
  if (a.map_end) o.map_max.x() = *a.map_end;
  if (a.map_width) {
    o.map_min.y() = -0.5 * *a.map_width;
    o.map_max.y() = 0.5 * *a.map_width;
  }
  if (!a.goal.empty()) {  // CLI11 takes one or two numbers
    o.planner.goal_x_m = a.goal[0];
    if (a.goal.size() == 2) o.planner.goal_y_m = a.goal[1];
  }
  if (!a.robot_config.empty()) {
    loco::RobotModel model =
        loco::RobotModel::load(a.robot.empty() ? loco::default_robot_path() : a.robot);
    sim::apply_robot_config(loco::RobotConfig::load(a.robot_config), model, &o);
  }
  sim::GateSimulation simulation(scene, o);  // checks everything before anything is written
  if (a.dry_run) {
    print_json({{"scene", a.scene.empty() ? std::string("(the paper's gates)") : a.scene},
                {"gates", scene.gates.size()},
                {"boxes", scene.boxes.size()},
                {"goal_x_m", simulation.goal_follows_map()
                                 ? nlohmann::json()
                                 : nlohmann::json(simulation.planner().options().goal_x_m)},
                {"goal_rule", simulation.goal_rule()},
                {"map_layout", map::map_layout_name(o.map_layout)},
                {"out", a.out},
                {"dry_run", true}});
    return 0;
  }
  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (!fs::is_directory(a.out, ec))
    throw InputError("--out = " + a.out + " (cannot create the folder)");
  const fs::path out(a.out);
  if (simulation.goal_follows_map())
    std::cerr << "gridwalk simulate: " << scene.gates.size()
              << " gates, walking past the last obstacle the map shows (a "
              << map::map_layout_name(o.map_layout) << " map)" << std::endl;
  else
    std::cerr << "gridwalk simulate: " << scene.gates.size() << " gates, walking to x = "
              << format_number(round_to(simulation.planner().options().goal_x_m, 0.01))
              << " m (a " << map::map_layout_name(o.map_layout) << " map)" << std::endl;
  const double wall0 = now_s();
  double last_print = -1;
  const sim::GateSimResult r = simulation.run([&](double t, double x, const std::string& what) {
    if (interrupted()) return false;
    const double now = now_s();
    if (now - last_print < 0.5) return true;
    last_print = now;
    // Toward the goal as it stands (it moves on where it follows the map).
    const double goal = simulation.planner().options().goal_x_m;
    const double done = std::clamp(x / std::max(goal, 1e-9), 0.0, 1.0);
    const double left = done > 0.02 ? (now - wall0) * (1 - done) / done : -1;
    std::cerr << "gridwalk simulate: t " << std::fixed << std::setprecision(1) << t << " s, x "
              << std::setprecision(2) << x << " m (" << std::setprecision(0) << 100 * done
              << " %), " << what;
    if (left >= 0) std::cerr << ", about " << std::setprecision(0) << left << " s left";
    std::cerr << std::defaultfloat << std::endl;
    return true;
  });
  if (r.interrupted)
    std::cerr << "gridwalk simulate: interrupted; writing what there is" << std::endl;

  const nlohmann::json summary = report::write_gate_run(
      a.out, simulation, scene, o, r,
      a.scene.empty() ? std::string("(the paper's gates, back wall at 13 m)") : a.scene);
  nlohmann::json brief = summary;
  brief.erase("steps");
  brief["steps"] = r.steps.size();
  brief["out"] = a.out;
  if (!a.no_report) {
    std::cerr << "gridwalk simulate: writing the report" << std::endl;
    const report::ReportResult rep = report::write_gate_report(a.out);
    brief["report"] = rep.index_html;
    brief["report_figures"] = rep.figures.size();
    brief["report_failures"] = rep.failures;
    for (const std::string& f : rep.failures)
      std::cerr << "gridwalk simulate: report: not made: " << f << std::endl;
  }
  print_json(brief);
  if (r.interrupted) return kInterruptedExit;
  return brief.contains("report_failures") && !brief["report_failures"].empty() ? 1 : 0;
}

int run_report(const std::string& dir) {
  const report::ReportResult rep = report::write_gate_report(dir);
  nlohmann::json j = {{"report", rep.index_html},   {"figures", nlohmann::json::array()},
                      {"failures", rep.failures},   {"viewer", rep.viewer},
                      {"map_cells", rep.map_cells}, {"postures", rep.postures}};
  for (const report::Figure& f : rep.figures) j["figures"].push_back(f.stem);
  print_json(j);
  for (const std::string& f : rep.failures)
    std::cerr << "gridwalk report: not made: " << f << std::endl;
  return rep.failures.empty() ? 0 : 1;
}

struct SpaceArgs {
  std::string map, robot, robot_config;
  double from = std::nan(""), to = std::nan(""), y = 0, width = 0.45, height = 1.2, plan_from = -1;
  int plan_duck = 0, plan_narrow = 0;
  std::vector<double> plan_feet;  // xl, yl, xr, yr
  std::string plan_next = "right";
  std::vector<double> plan_goal;  // x[, y]
  int min_observations = 1;
  int fill_gaps = 3;
  double p_thd = -1;
  double silhouette_bin = sim::GateSimOptions().planner.profile_bin_m;
  bool check_transitions = sim::GateSimOptions().planner.check_transitions;
};

int run_space(const SpaceArgs& a) {
  map::DenseGridMap m = map::DenseGridMap::load(a.map);
  if (a.p_thd >= 0) m.set_p_thd(a.p_thd);
  if (a.min_observations < 1)
    throw InputError("--min-observations = " + std::to_string(a.min_observations) + " (>= 1)");
  const loco::FreeSpaceGrid g = sim::free_space_of(m, a.min_observations, a.fill_gaps);
  const loco::SpaceQuery q;
  const double x0 = std::isnan(a.from) ? m.spec().min_corner().x() : a.from;
  const double x1 = std::isnan(a.to) ? m.spec().max_corner().x() : a.to;
  if (!(x1 >= x0))
    throw InputError("--to = " + format_number(x1) + " (>= --from " + format_number(x0) + ")");
  std::ostringstream csv;
  csv << std::setprecision(6) << "x_m,free_height_m,left_y_m,right_y_m,free_width_m\n";
  for (double x = x0; x <= x1 + 1e-9; x += g.resolution) {
    const double h = loco::free_height(g, q, x, a.y, a.width);
    const auto [left, right] = loco::free_interval(g, q, x, a.y, a.height);
    csv << x << ',' << h << ',' << left << ',' << right << ',' << std::max(0.0, left - right)
        << '\n';
  }
  std::cout << csv.str();
  if (a.plan_from >= 0) {
    loco::RobotModel model =
        loco::RobotModel::load(a.robot.empty() ? loco::default_robot_path() : a.robot);
    // The gate simulation's pattern and planner options, for this robot.
    sim::GateSimOptions o;
    if (!a.robot_config.empty())
      sim::apply_robot_config(loco::RobotConfig::load(a.robot_config), model, &o);
    o.planner.profile_bin_m = a.silhouette_bin;
    o.planner.check_transitions = a.check_transitions;
    if (!a.plan_goal.empty()) {
      o.planner.goal_x_m = a.plan_goal[0];
      if (a.plan_goal.size() == 2) o.planner.goal_y_m = a.plan_goal[1];
    }
    loco::PatternGenerator generator(model, o.pattern);
    const loco::StepPlanner planner(generator, o.planner);
    loco::PlannerState s;
    s.left.x() = s.right.x() = a.plan_from;
    s.left.y() += a.y;
    s.right.y() += a.y;
    if (a.plan_duck < 0 || a.plan_duck > planner.levels() || a.plan_narrow < 0 ||
        a.plan_narrow > planner.levels())
      throw InputError("--plan-levels = " + std::to_string(a.plan_duck) + "," +
                       std::to_string(a.plan_narrow) + " (0 to " +
                       std::to_string(planner.levels()) + ")");
    s.duck = a.plan_duck;
    s.narrow = a.plan_narrow;
    if (!a.plan_feet.empty()) {
      if (a.plan_feet.size() != 4)
        throw InputError("--plan-feet: " + std::to_string(a.plan_feet.size()) +
                         " values (4: left x, y, right x, y)");
      s.left = Eigen::Vector3d(a.plan_feet[0], a.plan_feet[1], 0);
      s.right = Eigen::Vector3d(a.plan_feet[2], a.plan_feet[3], 0);
    }
    if (a.plan_next != "left" && a.plan_next != "right")
      throw InputError("--plan-next = " + a.plan_next + " (left or right)");
    s.next_foot = a.plan_next == "left" ? loco::Foot::kLeft : loco::Foot::kRight;
    const loco::StepPlan p = planner.plan(s, g);
    for (const loco::PathStation& st : p.path.stations)
      std::cerr << "path at x " << st.x << " y " << st.y << ": "
                << (st.fit.fits ? "levels " + std::to_string(st.fit.duck) + "/" +
                                      std::to_string(st.fit.narrow) + ", slack " +
                                      format_number(st.fit.slack) + " m"
                                : std::string("no posture fits"))
                << std::endl;
    if (p.path.blocked) std::cerr << "path blocked at x " << p.path.block_x << std::endl;
    for (const loco::PlannedStep& st : p.steps) {
      std::cerr << "step to x " << st.x << " y " << st.y << ": robot " << st.robot_width << " x "
                << st.robot_height << " m in " << st.free_width << " x " << st.free_height
                << " m, levels " << st.duck << "/" << st.narrow << ", "
                << (st.spec.foot == loco::Foot::kLeft ? "left" : "right") << " sole to "
                << st.spec.to.x() << ", " << st.spec.to.y() << std::endl;
    }
    if (p.stop) std::cerr << "stop: " << p.stop_reason << std::endl;
    if (p.goal_reached) std::cerr << "goal reached" << std::endl;
  }
  return 0;
}

}  // namespace

void add_sim_commands(CLI::App& app) {
  {
    auto a = std::make_shared<SpaceArgs>();
    CLI::App* sub = app.add_subcommand(
        "space", "the movable space along the path in a map (.gwm): CSV of free height and width");
    sub->add_option("--map", a->map, "map file (.gwm)")->required();
    sub->add_option("--from", a->from, "first x [m] (default: the map's)");
    sub->add_option("--to", a->to, "last x [m]");
    sub->add_option("--y", a->y, "the path's y [m]")->capture_default_str();
    sub->add_option("--width", a->width, "band width the free height is found over [m]")
        ->capture_default_str();
    sub->add_option("--height", a->height, "height the free width is found up to [m]")
        ->capture_default_str();
    sub->add_option("--min-observations", a->min_observations,
                    "views a cell needs to count as free")
        ->capture_default_str();
    sub->add_option("--p-thd", a->p_thd, "occupancy threshold [%] (default: the map's)");
    sub->add_option("--fill-gaps", a->fill_gaps,
                    "cells without a range flanked by free ones within this many cells count as "
                    "free (0: off)")
        ->capture_default_str();
    sub->add_option("--plan-from", a->plan_from,
                    "also plan steps from feet side by side at this x, about --y (printed on "
                    "stderr)");
    sub->add_option("--plan-duck", a->plan_duck, "the posture's height level there")
        ->capture_default_str();
    sub->add_option("--plan-narrow", a->plan_narrow, "the posture's width level there")
        ->capture_default_str();
    sub->add_option("--plan-feet", a->plan_feet,
                    "the soles instead: left x y right x y [m] (with --plan-from any value)")
        ->expected(4);
    sub->add_option("--plan-next", a->plan_next, "the foot that steps first: left or right")
        ->capture_default_str();
    sub->add_option("--plan-goal", a->plan_goal,
                    "where the planned walk ends: X or X,Y [m] (default: none, it goes on)")
        ->delimiter(',')
        ->expected(1, 2);
    sub->add_option("--silhouette-bin", a->silhouette_bin, kSilhouetteBinHelp)
        ->capture_default_str();
    sub->add_option("--check-transitions", a->check_transitions, kCheckTransitionsHelp)
        ->capture_default_str();
    sub->add_option("--robot", a->robot,
                    "robot URDF the steps are planned for (default: the project's gridwalker)");
    sub->add_option("--robot-config", a->robot_config,
                    "its configuration (YAML: legs, cameras, trunk, neck, postures; see "
                    "datasets/robots/)");
    set_command(sub, [a] { return run_space(*a); });
  }
  auto a = std::make_shared<SimulateArgs>();
  CLI::App* sub = app.add_subcommand(
      "simulate",
      "the gate simulation: rendered stereo -> map -> movable space -> steps -> pattern -> "
      "Simbody walk, in a closed loop");
  sub->add_option("--scene", a->scene, "scene YAML (default: the paper's three gates)");
  sub->add_option("--out", a->out,
                  "output folder: summary.json, map.bt, occupied.pcd, map.gwm, trace.csv, "
                  "pattern.csv, footsteps.csv, postures.json, fig13_*.csv, truth.tum, "
                  "estimate.tum, report/index.html")
      ->required();
  sub->add_option("--robot", a->robot, "robot URDF (default: the project's gridwalker)");
  sub->add_option("--robot-config", a->robot_config,
                  "its configuration (YAML: legs, soles, cameras, trunk, neck, postures, servos; "
                  "see datasets/robots/)");
  sub->add_option("--max-time", a->max_time, "simulated time limit [s]")->capture_default_str();
  sub->add_option("--noise", a->noise, "image noise [grey levels]")->capture_default_str();
  sub->add_option("--seed", a->seed, "image noise seed")->capture_default_str();
  sub->add_option("--threads", a->threads,
                  "threads for rendering and stereo (the physics runs on one; the results do not "
                  "depend on it)")
      ->capture_default_str();
  sub->add_option("--frames-per-step", a->frames_per_step,
                  "stereo views mapped per step (one where it is planned, the others during it)")
      ->capture_default_str();
  sub->add_option("--map-end", a->map_end,
                  "far end of the map [m] (default 12 with the paper's box); the walk's goal is "
                  "short of it by the robot's front and the safe distance");
  sub->add_option("--map-width", a->map_width,
                  "width of the map across the path [m], centred on it (default 2 with the "
                  "paper's box; boards wider than it are cut at its sides)");
  sub->add_option("--map-layout", a->map_layout,
                  "dense (the paper's box, 3.5 m to --map-end, --map-width across) or sparse "
                  "(cells where the views reach: within the box where one is given, else "
                  "growing without one); auto: dense where a box is given or the paper's gates "
                  "are walked, else sparse")
      ->capture_default_str();
  sub->add_option("--goal", a->goal,
                  "where the walk ends: X or X,Y [m] (default: the map's far end less the "
                  "robot's front and the safe distance, on the path; a map without a far end: "
                  "past the last obstacle the map shows, moving on as it grows)")
      ->delimiter(',')
      ->expected(1, 2);
  sub->add_option("--scheme", a->scheme,
                  "physics: fixed-step (anchored friction, fixed steps) or simbody (Simbody's "
                  "compliant contact, error-controlled steps)")
      ->capture_default_str();
  sub->add_option("--step", a->step, "the fixed-step scheme's step [s]")->capture_default_str();
  sub->add_option("--transition-velocity", a->transition_velocity,
                  "simbody scheme: friction's stick-slip regularisation [m/s]: smaller slips "
                  "less, runs slower")
      ->capture_default_str();
  sub->add_option("--fill-gaps", a->fill_gaps,
                  "Unknown streaks up to this many cells between free cells count as free (0: off)")
      ->capture_default_str();
  sub->add_option("--pose-source", a->pose_source,
                  "where the robot thinks it is, for the map's views and the plans: estimated "
                  "(legs + IMU + stereo odometry), odometry (legs + IMU) or truth")
      ->capture_default_str();
  sub->add_option("--depth-source", a->depth_source,
                  "where the map's depths come from: stereo (the matched pair) or truth (the "
                  "renderer's depth at every pixel: the loop with perception taken out)")
      ->capture_default_str();
  sub->add_option("--friction", a->friction,
                  "the soles' friction coefficient MU: static MU, dynamic 0.8 MU (default 1.0)");
  sub->add_option("--band", a->band,
                  "NEAR:FAR: the camera depths [m] whose cells a view labels (default 1.7:4; "
                  "the paper's 2:4)");
  sub->add_option("--view-nod", a->view_nod,
                  "the head nods down by up to this much every 1.6 s, so that the views sweep "
                  "the floor nearer than the paper's view direction shows [rad] (0: the paper's)")
      ->capture_default_str();
  sub->add_option("--view-lift", a->view_lift,
                  "a camera lower than standing also nods up, so that the view's upper edge "
                  "reaches the standard height this far ahead [m] (0: off)")
      ->capture_default_str();
  sub->add_option("--gaze", a->gaze,
                  "at each step the head turns from the path by up to this much, toward the first "
                  "place within the depth band not seen free on an optimistic route to the goal "
                  "(where the plan starts at most --gaze-max-duck levels ducked) [rad] (0: it "
                  "looks along the path, the paper's)")
      ->capture_default_str();
  sub->add_option("--gaze-nod", a->gaze_nod,
                  "while the head is turned by the gaze, its nod goes this much deeper (in "
                  "proportion to the turn) [rad]")
      ->capture_default_str();
  sub->add_option("--gaze-step", a->gaze_step,
                  "the gaze turns by at most this much from one step to the next [rad]")
      ->capture_default_str();
  sub->add_option("--gaze-max-duck", a->gaze_max_duck,
                  "the head turns where the plan starts ducked this many levels at most (0: "
                  "upright only)")
      ->capture_default_str();
  sub->add_option("--gaze-swath", a->gaze_swath,
                  "true: the gaze's target is the first place not seen free across the route, "
                  "out to the room the standard posture needs either side; false: on the "
                  "route's line")
      ->capture_default_str();
  sub->add_option("--gaze-block", a->gaze_block,
                  "true: where the way is blocked, the head turns toward what the blocked place "
                  "lacks and was never seen (holding short of it, at any posture); false: along "
                  "the route alone")
      ->capture_default_str();
  sub->add_option("--lead-route", a->lead_route,
                  "true: the lateral path leads along the gaze's optimistic route to the goal "
                  "(over space not seen yet, kept from surfaces); false: along the goal's line")
      ->capture_default_str();
  sub->add_option("--clearance", a->clearance,
                  "the planner keeps this between the robot and the free space's bounds, above "
                  "and each side (with the sway) [m]")
      ->capture_default_str();
  sub->add_option("--occlusion-free", a->occlusion_free,
                  "true: the background the right camera cannot see beside a nearer surface's "
                  "left edge is free up to that background (an opening's right edge true to a "
                  "cell)")
      ->capture_default_str();
  sub->add_option("--check-start-posture", a->check_start_posture,
                  "true: a step that changes the posture also checks the posture half way over "
                  "the first half of the step, changing in place first where it does not stand")
      ->capture_default_str();
  sub->add_option("--observe-margin", a->observe_margin,
                  "where the way is blocked ahead, the robot first holds this much further from "
                  "the blocked place than the depth band's near end, looking at it, before it "
                  "walks up to it [m] (negative: it walks up at once)")
      ->capture_default_str();
  sub->add_option("--silhouette-bin", a->silhouette_bin, kSilhouetteBinHelp)->capture_default_str();
  sub->add_option("--check-transitions", a->check_transitions, kCheckTransitionsHelp)
      ->capture_default_str();
  sub->add_flag("--no-stabilizer", a->no_stabilizer, "switch the ankle stabilizer off");
  sub->add_flag("--no-report", a->no_report,
                "do not write report/ (gridwalk report makes it later)");
  sub->add_flag("--dry-run", a->dry_run,
                "check the scene, the robot and every option, print the goal, and write nothing");
  set_command(sub, [a] { return run_simulate(*a); });
  {
    auto dir = std::make_shared<std::string>();
    CLI::App* rep = app.add_subcommand(
        "report",
        "rebuild DIR/report/ (index.html, figures, 3D view) from a gate simulation's run folder");
    rep->add_option("dir", *dir, "the run folder (gridwalk simulate --out)")->required();
    set_command(rep, [dir] { return run_report(*dir); });
  }
}

}  // namespace gridwalk::tools
