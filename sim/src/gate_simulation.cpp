#include "gridwalk/sim/gate_simulation.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <future>
#include <limits>
#include <map>
#include <optional>

#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/map/map_builder.hpp"

namespace gridwalk::sim {
namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Eigen::Vector3d xy_yaw(const Eigen::Isometry3d& X) {
  return Eigen::Vector3d(X.translation().x(), X.translation().y(),
                         std::atan2(X.linear()(1, 0), X.linear()(0, 0)));
}

double round_down_to_cm(double v) { return std::floor(v * 100.0) / 100.0; }

}  // namespace

loco::FreeSpaceGrid free_space_of(const map::DenseGridMap& m, int min_observations, int fill_gaps) {
  loco::FreeSpaceGrid out;
  loco::FreeSpaceGrid* g = &out;
  const map::GridSpec& spec = m.spec();
  g->origin = spec.origin;
  g->size = spec.size;
  g->resolution = spec.resolution;
  g->prior_free_below_x = spec.min_corner().x();
  const std::int64_t n = spec.cell_count();
  g->free.assign(static_cast<std::size_t>(n), 0);
  for (std::int64_t i = 0; i < n; ++i) {
    if (m.state(i) != map::CellState::kObserved) continue;
    if (static_cast<int>(m.cnt_o(i) + m.cnt_v(i)) < min_observations) continue;
    if (m.occupancy(i) == map::Occupancy::kFree) g->free[static_cast<std::size_t>(i)] = 1;
  }
  if (fill_gaps <= 0) return out;
  const int nx = spec.size.x(), ny = spec.size.y(), nz = spec.size.z();
  auto at = [&](int i, int j, int k) {
    return static_cast<std::int64_t>(i) + static_cast<std::int64_t>(nx) * (j + ny * k);
  };
  std::vector<std::uint8_t> filled = g->free;
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const std::int64_t c = at(i, j, k);
        if (g->free[static_cast<std::size_t>(c)]) continue;
        // Only cells without evidence: Unknown (in view, never a range), or observed free too
        // rarely; not Hidden (behind a surface) nor never in view.
        const map::CellState st = m.state(c);
        const bool no_evidence =
            st == map::CellState::kUnknown ||
            (st == map::CellState::kObserved && m.occupancy(c) == map::Occupancy::kFree);
        if (!no_evidence) continue;
        bool left = false, right = false, above = false, below = false;
        for (int s = 1; s <= fill_gaps && !left; ++s)
          left = j + s < ny && g->free[static_cast<std::size_t>(at(i, j + s, k))];
        for (int s = 1; s <= fill_gaps && !right; ++s)
          right = j - s >= 0 && g->free[static_cast<std::size_t>(at(i, j - s, k))];
        for (int s = 1; s <= fill_gaps && !above; ++s)
          above = k + s < nz && g->free[static_cast<std::size_t>(at(i, j, k + s))];
        for (int s = 1; s <= fill_gaps && !below; ++s)
          below = k - s >= 0 && g->free[static_cast<std::size_t>(at(i, j, k - s))];
        if (!(left && right) && !(above && below)) continue;
        bool touches_occupied = false;
        for (int dk = -1; dk <= 1 && !touches_occupied; ++dk) {
          for (int dj = -1; dj <= 1 && !touches_occupied; ++dj) {
            for (int di = -1; di <= 1 && !touches_occupied; ++di) {
              const int a = i + di, b = j + dj, e = k + dk;
              if (a < 0 || b < 0 || e < 0 || a >= nx || b >= ny || e >= nz) continue;
              touches_occupied = m.occupancy(at(a, b, e)) == map::Occupancy::kOccupied;
            }
          }
        }
        if (!touches_occupied) filled[static_cast<std::size_t>(c)] = 1;
      }
    }
  }
  g->free.swap(filled);
  return out;
}

void GateSimOptions::validate() const {
  FieldErrors e;
  for (int a = 0; a < 3; ++a) {
    if (!(map_max[a] > map_min[a]) || !std::isfinite(map_max[a]) || !std::isfinite(map_min[a]))
      e.add(std::string("map-end ") + "xyz"[a], format_number(map_max[a]),
            "> the map's near end " + format_number(map_min[a]));
  }
  if (!(resolution_m > 0)) e.add("resolution", format_number(resolution_m), "> 0");
  if (min_observations < 1) e.add("min-observations", std::to_string(min_observations), ">= 1");
  if (!(stand_before_s >= pattern.preview.dt))
    e.add("stand-before", format_number(stand_before_s), ">= one control period");
  if (!(stand_after_s >= 0)) e.add("stand-after", format_number(stand_after_s), ">= 0");
  if (!(max_time_s > 0)) e.add("max-time", format_number(max_time_s), "> 0");
  if (fill_gaps < 0 || fill_gaps > 10)
    e.add("fill-gaps", std::to_string(fill_gaps), "0 to 10 cells");
  if (max_stalled_steps < 1) e.add("max-stalled-steps", std::to_string(max_stalled_steps), ">= 1");
  if (frames_per_step < 1 || frames_per_step > 10)
    e.add("frames-per-step", std::to_string(frames_per_step), "1 to 10");
  e.throw_if_any("bad gate simulation options");
  map.validate();
  camera.validate();
  planner.validate();
  physics.validate();
}

struct GateSimulation::Impl {
  Scene scene;
  GateSimOptions o;
  std::string urdf;
  std::optional<loco::RobotModel> model;
  std::optional<loco::PatternGenerator> generator;
  std::optional<loco::StepPlanner> planner;
  std::optional<map::MapBuilder> map;
  std::optional<Renderer> renderer;
  std::optional<map::StereoDepth> stereo;
};

GateSimulation::GateSimulation(const Scene& scene, const GateSimOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  options.validate();
  m.scene = scene;
  m.o = options;
  m.urdf = options.robot_urdf.empty() ? loco::default_robot_path() : options.robot_urdf;
  m.model.emplace(loco::RobotModel::load(m.urdf));
  m.generator.emplace(*m.model, options.pattern);
  m.planner.emplace(*m.generator, options.planner);
  // The goal: by default the map's far end less the robot's front and the safe distance; a goal
  // given must be one the robot can stand at inside the map.
  const double goal_x_max =
      options.map_max.x() - m.planner->front() - m.o.planner.safe_distance_m - 0.05;
  FieldErrors goal_errors;
  if (m.o.planner.goal_x_m < 0 || m.o.planner.goal_x_m >= 1e9) {
    m.o.planner.goal_x_m = goal_x_max;
    m.planner.emplace(*m.generator, m.o.planner);
  } else if (!(m.o.planner.goal_x_m > 0 && m.o.planner.goal_x_m <= goal_x_max + 1e-9)) {
    goal_errors.add("goal x", format_number(m.o.planner.goal_x_m),
                    "in (0, " + format_number(round_down_to_cm(goal_x_max)) +
                        "] m: the map's far end less the robot's front and the safe distance");
  }
  if (!(m.o.planner.goal_y_m > options.map_min.y() && m.o.planner.goal_y_m < options.map_max.y()))
    goal_errors.add("goal y", format_number(m.o.planner.goal_y_m),
                    "inside the map's width (" + format_number(options.map_min.y()) + " to " +
                        format_number(options.map_max.y()) + " m)");
  goal_errors.throw_if_any("bad gate simulation options");
  const map::GridSpec spec =
      map::GridSpec::from_bounds(options.map_min, options.map_max, options.resolution_m);
  spec.validate(200'000'000);
  map::MapBuilderOptions mb;  // the paper's fixed box
  mb.resolution_m = options.resolution_m;
  mb.map = options.map;
  mb.fixed_grid = true;
  mb.grid_min = options.map_min;
  mb.grid_max = options.map_max;
  m.map.emplace(mb);
  m.renderer.emplace(scene, options.camera, options.render);
  m.stereo.emplace(options.camera.calibration(), options.stereo);
  m.model->require_link(options.camera_link);
}

GateSimulation::~GateSimulation() = default;

const map::DenseGridMap& GateSimulation::map() const { return *impl_->map->dense(); }
const loco::StepPlanner& GateSimulation::planner() const { return *impl_->planner; }

GateSimResult GateSimulation::run(const GateProgress& progress) {
  Impl& m = *impl_;
  const GateSimOptions& o = m.o;
  const double wall0 = now_s();
  GateSimResult r;
  r.gates_total = static_cast<int>(m.scene.gates.size());

  // Standing, then the steps as the map shows the way.
  loco::WalkPlan start;
  start.stand_before_s = o.stand_before_s;
  start.stand_after_s = 0;
  loco::Pattern& pattern = r.pattern;
  pattern = m.generator->generate(start);
  const double dt = pattern.dt;
  WalkSimulator physics(*m.model, m.scene, o.physics);
  physics.start(pattern);
  const int camera = physics.link_index(o.camera_link);

  loco::PlannerState state;
  state.left = start.left_start;
  state.right = start.right_start;
  double T = o.stand_before_s;  // where the next plan continues the pattern
  loco::FreeSpaceGrid free;
  std::map<long, SpaceRecord> space;  // by slice
  bool fell = false;
  std::uint64_t frame_index = 0;
  int stalled = 0;  // plans in a row whose first step does not get further
  double furthest_x = -std::numeric_limits<double>::infinity();
  double nearest_goal_y = std::numeric_limits<double>::infinity();
  // See: the head cameras' pair rendered at the camera's pose, stereo, the map. The views during
  // a step run on a worker while the physics goes on to the next one (one view at a time, in
  // order, so the map is the same as run in line); a plan waits for every view before it.
  std::future<void> pending;
  auto wait_for_views = [&] {
    if (pending.valid()) pending.get();  // (rethrows what the worker threw)
  };
  auto see = [&](const Eigen::Isometry3d& X_WC, std::uint64_t index, double t_view) {
    double t0 = now_s();
    const RenderedFrame f = m.renderer->render_stereo(X_WC, index);
    double t1 = now_s();
    r.times.render_s += t1 - t0;
    map::DepthFrame frame;
    const Status status = m.stereo->compute(f.left, f.right, X_WC, &frame);
    double t2 = now_s();
    r.times.stereo_s += t2 - t1;
    if (status && m.map->add(frame)) {
      ++r.frames;
      r.cameras.push_back({t_view, X_WC});
    }
    r.times.map_s += now_s() - t2;
  };
  auto perceive = [&](std::uint64_t /*decision*/) {
    wait_for_views();
    see(physics.link_pose(camera), frame_index++, physics.time());
  };
  auto perceive_later = [&] {
    wait_for_views();
    const Eigen::Isometry3d X_WC = physics.link_pose(camera);
    const std::uint64_t index = frame_index++;
    const double t_view = physics.time();
    pending =
        std::async(std::launch::async, [&see, X_WC, index, t_view] { see(X_WC, index, t_view); });
  };
  for (std::uint64_t decision = 0;; ++decision) {
    // See: the head cameras' pair from the simulated robot, stereo, the map.
    perceive(decision);

    // Plan from T on: the soles and posture the pattern has there.
    const double t3 = now_s();
    free = free_space_of(*m.map->dense(), o.min_observations, o.fill_gaps);
    // The first plan continues from the start, so that the standing before the first step is
    // the preview of it; later ones from T.
    const std::size_t k =
        decision == 0
            ? 0
            : std::min(pattern.samples.size() - 1,
                       static_cast<std::size_t>(std::max(
                           0L, std::lround(T / dt) - static_cast<long>(pattern.first_index))));
    const loco::PatternSample& at = pattern.samples[k];
    state.left = xy_yaw(at.X_WLsole);
    state.right = xy_yaw(at.X_WRsole);
    const loco::StepPlan plan = m.planner->plan(state, free);
    for (const loco::ProfilePoint& pt : plan.profile) {
      const long key = std::lround(pt.x / free.resolution);
      space[key] = SpaceRecord{pt.x, pt.y, pt.free_height, pt.free_width, pt.left, pt.right};
    }
    double t4 = now_s();
    r.times.plan_s += t4 - t3;

    // Continue the pattern there with the planned steps.
    // Stepping without getting anywhere: the planner finds no room to advance into.
    bool stalled_out = false;
    if (!plan.steps.empty() && !plan.stop && !plan.goal_reached) {
      const loco::PlannedStep& s = plan.steps.front();
      // Progress: further along, or closer across to the goal's line at the goal's x.
      const double off_goal = std::abs(s.y - m.o.planner.goal_y_m);
      const bool closer = s.x >= m.o.planner.goal_x_m - m.o.planner.goal_tolerance_m &&
                          off_goal < nearest_goal_y - 1e-3;
      stalled = s.x > furthest_x + 1e-3 || closer ? 0 : stalled + 1;
      furthest_x = std::max(furthest_x, s.x);
      if (s.x >= m.o.planner.goal_x_m - m.o.planner.goal_tolerance_m)
        nearest_goal_y = std::min(nearest_goal_y, off_goal);
      if (stalled >= o.max_stalled_steps) {
        stalled_out = true;
        r.stop_reason = "no progress for " + std::to_string(stalled) +
                        " steps at x = " + format_number(std::round(s.x * 1000) / 1000) +
                        " m: the movable space ahead has no room for any posture to advance into "
                        "(there: free height " +
                        format_number(std::round(s.free_height * 1000) / 1000) + " m, free width " +
                        format_number(std::round(s.free_width * 1000) / 1000) + " m; the robot " +
                        format_number(std::round(s.robot_height * 1000) / 1000) + " x " +
                        format_number(std::round(s.robot_width * 1000) / 1000) + " m)";
      }
    }
    loco::WalkPlan rest;
    rest.stand_before_s = decision == 0 ? o.stand_before_s : 0;
    rest.stand_after_s = o.stand_after_s;
    if (!stalled_out)
      for (const loco::PlannedStep& s : plan.steps) rest.steps.push_back(s.spec);
    const loco::Continuation from{&pattern, k};
    loco::Pattern cont;
    bool unwalkable = stalled_out;
    try {
      cont = m.generator->generate(rest, &from);
    } catch (const InputError& e) {
      // The robot stops where it is and says why (the steps stay in the result).
      unwalkable = true;
      r.stop_reason = std::string("at t = ") + format_number(std::round(T * 1000) / 1000) +
                      " s the planned steps cannot be walked: " + e.what();
      rest.steps.clear();
      cont = m.generator->generate(rest, &from);
    }
    loco::splice(&pattern, cont);
    double t5 = now_s();
    r.times.pattern_s += t5 - t4;
    if (!plan.steps.empty() && !unwalkable) {
      const loco::PlannedStep& s = plan.steps.front();
      StepRecord rec;
      rec.t = decision == 0 ? o.stand_before_s : pattern.samples[k].t;
      rec.x = s.x;
      rec.y = s.y;
      rec.waist_height_m = s.spec.waist_height;
      rec.robot_width_m = s.robot_width;
      rec.robot_height_m = s.robot_height;
      rec.free_width_m = s.free_width;
      rec.free_height_m = s.free_height;
      rec.free_left_m = s.free_left;
      rec.free_right_m = s.free_right;
      rec.duck = s.duck;
      rec.narrow = s.narrow;
      r.steps.push_back(rec);
      state.next_foot = s.spec.foot == loco::Foot::kLeft ? loco::Foot::kRight : loco::Foot::kLeft;
      state.duck = s.duck;
      state.narrow = s.narrow;
    }
    const bool last = unwalkable || plan.steps.empty() ||
                      ((plan.stop || plan.goal_reached) && plan.steps.size() == 1);
    if (unwalkable) {
      r.stopped = true;
    } else if (last) {
      r.stopped = plan.stop;
      r.stop_reason = plan.stop_reason;
      r.goal_reached = plan.goal_reached;
    }
    // Walk: to the next step's start (where the next plan continues), or to the end.
    const double T_next = plan.steps.empty() ? T
                                             : T + plan.steps.front().spec.double_support_s +
                                                   plan.steps.front().spec.single_support_s;
    const double t_walk = last ? pattern.samples.back().t : std::min(T, o.max_time_s);
    // More views during the step (the map only; the next plan uses them all).
    const double t_from = physics.time();
    for (int j = 1; j < o.frames_per_step && !fell && !last; ++j) {
      double tp = now_s();
      fell = !physics.advance_to(t_from + (t_walk - t_from) * j / o.frames_per_step);
      r.times.physics_s += now_s() - tp;
      if (!fell) perceive_later();
    }
    double tp = now_s();
    if (!fell) fell = !physics.advance_to(t_walk);
    r.times.physics_s += now_s() - tp;
    wait_for_views();
    if (progress) {
      std::string what =
          plan.steps.empty()
              ? "standing"
              : "step to x " + format_number(std::round(plan.steps.front().x * 1000) / 1000) +
                    " m, waist " +
                    format_number(std::round(plan.steps.front().spec.waist_height * 1000) / 1000) +
                    " m";
      if (!progress(physics.time(), physics.result().trace.back().base.x(), what) && !last &&
          !fell) {
        r.interrupted = true;
        r.stopped = true;
        r.stop_reason =
            "interrupted at t = " + format_number(std::round(physics.time() * 100) / 100) + " s";
        break;
      }
    }
    if (fell || last || physics.time() >= o.max_time_s - 1e-9) break;
    T = std::max(T_next, T + dt);
  }
  Eigen::Vector3d lo, hi;
  physics.link_bounds(&lo, &hi);
  for (const Gate& g : m.scene.gates) {
    if (lo.x() > g.x + g.thickness) ++r.gates_passed;
  }
  r.physics = physics.finish();
  r.fell = r.physics.fell;
  r.fall_reason = r.physics.fall_reason;
  r.scene_contacts = r.physics.scene_contacts;
  r.min_clearance_m = r.physics.min_clearance_m;
  r.final_x_m = r.physics.trace.empty() ? 0 : r.physics.trace.back().base.x();
  r.sim_time_s = r.physics.sim_time_s;
  for (const auto& kv : space) r.space.push_back(kv.second);
  r.wall_time_s = now_s() - wall0;
  if (!r.stopped && !r.goal_reached && !r.fell) {
    r.stopped = true;
    r.stop_reason = "the simulated time limit of " + format_number(o.max_time_s) + " s";
  }
  return r;
}

}  // namespace gridwalk::sim
