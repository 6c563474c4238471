#include "gridwalk/sim/gate_simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <future>
#include <limits>
#include <map>
#include <optional>

#include "gridwalk/core/error.hpp"
#include "gridwalk/estimate/leg_kinematics.hpp"
#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/loco/silhouette.hpp"
#include "gridwalk/map/map_builder.hpp"
#include "gridwalk/map/view_gain.hpp"
#include "gridwalk/sim/loop_stages.hpp"

namespace gridwalk::sim {
namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double yaw_of(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

Eigen::Matrix3d skew3(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return S;
}

Eigen::Vector3d xy_yaw(const Eigen::Isometry3d& X) {
  return Eigen::Vector3d(X.translation().x(), X.translation().y(), yaw_of(X.linear()));
}

double round_down_to_cm(double v) { return std::floor(v * 100.0) / 100.0; }

}  // namespace

const char* pose_source_name(PoseSource s) {
  switch (s) {
    case PoseSource::kEstimated:
      return "estimated";
    case PoseSource::kOdometry:
      return "odometry";
    case PoseSource::kTruth:
      return "truth";
  }
  return "?";
}

const char* depth_source_name(DepthSource s) {
  return s == DepthSource::kTruth ? "truth" : "stereo";
}

DepthSource parse_depth_source(const std::string& name) {
  for (DepthSource s : {DepthSource::kStereo, DepthSource::kTruth})
    if (name == depth_source_name(s)) return s;
  throw InputError("depth source = " + name + " (expected stereo or truth)");
}

PoseSource parse_pose_source(const std::string& name) {
  for (PoseSource s : {PoseSource::kEstimated, PoseSource::kOdometry, PoseSource::kTruth})
    if (name == pose_source_name(s)) return s;
  throw InputError("pose source = " + name + " (expected estimated, odometry or truth)");
}

loco::FreeSpaceGrid free_space_of(const map::DenseGridMap& m, int min_observations, int fill_gaps,
                                  double unseen_free_below_x) {
  loco::FreeSpaceGrid out;
  loco::FreeSpaceGrid* g = &out;
  const map::GridSpec& spec = m.spec();
  g->origin = spec.origin;
  g->size = spec.size;
  g->resolution = spec.resolution;
  g->prior_free_below_x = spec.min_corner().x();
  const std::int64_t n = spec.cell_count();
  // The cells along x nearer than unseen_free_below_x (their far faces at it or before).
  const std::int64_t prior_columns =
      unseen_free_below_x > spec.min_corner().x()
          ? std::min<std::int64_t>(
                spec.size.x(),
                static_cast<std::int64_t>(std::floor(
                    (unseen_free_below_x - spec.min_corner().x()) / spec.resolution + 1e-9)))
          : 0;
  g->free.assign(static_cast<std::size_t>(n), 0);
  g->evidence.assign(static_cast<std::size_t>(n),
                     static_cast<std::uint8_t>(loco::CellEvidence::kUnseen));
  for (std::int64_t i = 0; i < n; ++i) {
    const map::CellState st = m.state(i);
    std::uint8_t& ev = g->evidence[static_cast<std::size_t>(i)];
    if (st == map::CellState::kHidden) ev = static_cast<std::uint8_t>(loco::CellEvidence::kHidden);
    if (prior_columns > 0 && i % spec.size.x() < prior_columns &&
        (st == map::CellState::kOutOfView || st == map::CellState::kUnknown)) {
      g->free[static_cast<std::size_t>(i)] = 1;
      ev = static_cast<std::uint8_t>(loco::CellEvidence::kFree);
      continue;
    }
    if (st != map::CellState::kObserved) continue;
    ev = static_cast<std::uint8_t>(loco::CellEvidence::kOccupied);
    if (static_cast<int>(m.cnt_o(i) + m.cnt_v(i)) < min_observations) continue;
    if (m.occupancy(i) == map::Occupancy::kFree) {
      g->free[static_cast<std::size_t>(i)] = 1;
      ev = static_cast<std::uint8_t>(loco::CellEvidence::kFree);
    }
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
    // A growing map may be unbounded across and along the way, not in height.
    const bool unbounded_ok = map_layout == map::MapLayout::kSparse && a < 2;
    const bool finite = std::isfinite(map_max[a]) && std::isfinite(map_min[a]);
    if (!(map_max[a] > map_min[a]) || (!finite && !unbounded_ok))
      e.add(
          std::string("map-end ") + "xyz"[a], format_number(map_max[a]),
          "> the map's near end " + format_number(map_min[a]) +
              (unbounded_ok ? "" : ", both finite (only a sparse map's x and y may be unbounded)"));
  }
  if (!(goal_corridor_m >= 0 && goal_corridor_m <= 10))
    e.add("goal-corridor", format_number(goal_corridor_m), "0 to 10 m");
  if (!(goal_past_m >= 0 && goal_past_m <= 10))
    e.add("goal-past", format_number(goal_past_m), "0 to 10 m");
  if (!(resolution_m > 0)) e.add("resolution", format_number(resolution_m), "> 0");
  if (min_observations < 1) e.add("min-observations", std::to_string(min_observations), ">= 1");
  if (!(stand_before_s >= pattern.preview.dt))
    e.add("stand-before", format_number(stand_before_s), ">= one control period");
  if (!(stand_after_s >= 0)) e.add("stand-after", format_number(stand_after_s), ">= 0");
  if (!(max_time_s > 0)) e.add("max-time", format_number(max_time_s), "> 0");
  if (fill_gaps < 0 || fill_gaps > 10)
    e.add("fill-gaps", std::to_string(fill_gaps), "0 to 10 cells");
  if (max_stalled_steps < 1) e.add("max-stalled-steps", std::to_string(max_stalled_steps), ">= 1");
  if (!(min_progress_m > 0 && min_progress_m < 1))
    e.add("min-progress", format_number(min_progress_m), "0 to 1 m");
  if (frames_per_step < 1 || frames_per_step > 10)
    e.add("frames-per-step", std::to_string(frames_per_step), "1 to 10");
  if (!(vision_gate > 0)) e.add("vision-gate", format_number(vision_gate), "> 0");
  if (!(vision_scale > 0) || !std::isfinite(vision_scale))
    e.add("vision-scale", format_number(vision_scale), "> 0");
  if (!(vision_floor_m > 0) || !(vision_floor_rad > 0))
    e.add("vision-floor",
          format_number(vision_floor_m) + " m, " + format_number(vision_floor_rad) + " rad", "> 0");
  if (map.band_near_m < stereo.depth_near_m - 1e-9)
    e.add("band near", format_number(map.band_near_m),
          ">= the stereo's nearest searched depth " + format_number(stereo.depth_near_m) +
              " m (nothing nearer is ranged)");
  if (gaze_max_duck < 0) e.add("gaze-max-duck", std::to_string(gaze_max_duck), ">= 0");
  if (!std::isfinite(observe_margin_m) || observe_margin_m > 10)
    e.add("observe-margin", format_number(observe_margin_m), "at most 10 m (negative: off)");
  if (max_hold_plans < 0) e.add("max-hold-plans", std::to_string(max_hold_plans), ">= 0");
  if (!(gaze_step_rad > 0 && gaze_step_rad <= 2))
    e.add("gaze-step", format_number(gaze_step_rad), "0 to 2 rad");
  if (!(gaze.max_rad >= 0 && gaze.max_rad <= 1.0))
    e.add("gaze (--gaze)", format_number(gaze.max_rad), "0 (off) to 1 rad");
  e.throw_if_any("bad gate simulation options");
  gaze.validate();
  estimator.validate();
  vision.validate();
  map.validate();
  camera.validate();
  planner.validate();
  physics.validate();
}

void apply_robot_config(const loco::RobotConfig& c, const loco::RobotModel& model,
                        GateSimOptions* o) {
  c.check(model);
  c.apply(&o->pattern);
  c.apply(&o->planner);
  apply_robot_config(c, model, &o->physics);
  o->camera_link = c.camera_left_link;
  if (c.camera_width_px > 0) {
    o->camera.width_px = c.camera_width_px;
    o->camera.height_px = c.camera_height_px;
  }
  if (c.camera_vfov_deg > 0) o->camera.vfov_deg = c.camera_vfov_deg;
  o->pattern.camera_vfov_rad = o->camera.vfov_deg * M_PI / 180;
  // The stereo head: the right camera's frame in the left's, with every joint at 0.
  const loco::RobotState zero(model);
  const Eigen::Isometry3d X_LR = zero.link_pose(model.require_link(c.camera_left_link)).inverse() *
                                 zero.link_pose(model.require_link(c.camera_right_link));
  const Eigen::Vector3d p = X_LR.translation();
  const double turn = Eigen::AngleAxisd(X_LR.linear()).angle();
  FieldErrors e;
  if (!(p.x() > 0.01) || std::hypot(p.y(), p.z()) > 1e-3 * p.x() + 1e-6)
    e.add("cameras.right", c.camera_right_link,
          "beside " + c.camera_left_link +
              " along its x axis (to its right, optical frames: x "
              "right, y down, z forward); it is at [" +
              format_number(p.x()) + ", " + format_number(p.y()) + ", " + format_number(p.z()) +
              "] m in it");
  if (turn > 1e-3)
    e.add("cameras.right", c.camera_right_link,
          "looking the way " + c.camera_left_link + " does (a rectified pair); it is turned " +
              format_number(turn) + " rad from it");
  e.throw_if_any("robot configuration " + c.source + ": cameras");
  o->camera.baseline_m = std::round(p.x() * 1e6) / 1e6;
  // H of the view control: the standard posture's top, 0.15 m over.
  loco::PatternGenerator generator(model, o->pattern);
  const double height = generator.standard_posture_height();
  if (!(height > 0))
    throw InputError("robot " + model.source() +
                     ": no collision geometry the planner can use (boxes, cylinders, spheres or "
                     "meshes it can read)");
  o->pattern.standard_height_m = std::round((height + 0.15) * 100) / 100;
  // The map as high as that, so that its top is no ceiling the standard posture does not fit.
  o->map_max.z() = std::max(o->map_max.z(), o->pattern.standard_height_m);
}

// GateSimResult::goal_rule where the goal follows the map.
constexpr const char* kGoalFollowsMap = "past the last obstacle seen";

struct GateSimulation::Impl {
  Scene scene;
  GateSimOptions o;
  std::string urdf;
  std::optional<loco::RobotModel> model;
  std::optional<loco::PatternGenerator> generator;  // the walk's, every head motion allowed
  // The planners, each with the silhouettes of the head as its steps move it: looking ahead;
  // turned either way by the gaze.
  std::optional<loco::PatternGenerator> ahead_generator;
  std::optional<loco::StepPlanner> planner, gaze_planner;
  // Both planners, made or made again with the options' planner.
  void make_planners() {
    planner.emplace(*ahead_generator, o.planner);
    if (o.gaze.max_rad > 0) gaze_planner.emplace(*generator, o.planner);
  }
  std::optional<map::MapBuilder> map;
  std::string goal_rule;  // GateSimResult::goal_rule
  bool goal_follows_map() const { return goal_rule == kGoalFollowsMap; }
  std::optional<Renderer> renderer;
  std::optional<map::StereoDepth> stereo;
  class Loop;  // GateSimulation::run
};

GateSimulation::GateSimulation(const Scene& scene, const GateSimOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  options.validate();
  m.scene = scene;
  m.o = options;
  // The head turns by the gaze: the view control lets it, and the planner's silhouettes cover it.
  m.o.pattern.view_gaze_max_rad = options.gaze.max_rad;
  m.urdf = options.robot_urdf.empty() ? loco::default_robot_path() : options.robot_urdf;
  m.model.emplace(loco::RobotModel::load(m.urdf));
  m.generator.emplace(*m.model, m.o.pattern);
  // Holding short of a blocked path where the cameras still see the blocked place: in the depth
  // band, and where the view over its nod covers it from the floor's clearance up to the robot's
  // height and clearance.
  if (options.observe_margin_m >= 0 && options.max_hold_plans > 0)
    m.o.planner.observe_distance_m =
        observe_distance(options.map.band_near_m, options.map.band_far_m,
                         m.generator->view_cover_distance(
                             options.planner.space.floor_clearance_m,
                             m.generator->standard_posture_height() + options.planner.clearance_m),
                         options.observe_margin_m);
  // The soles against the robot's weight, as the run's physics checks them when it starts.
  WalkSimulator(*m.model, scene, m.o.physics).check_soles(m.generator->standard_posture());
  // The planner's silhouettes of the head looking along the path; with a gaze, a second
  // planner's of the head turned either way, used where the steps planned turn it.
  loco::PatternOptions ahead = m.o.pattern;
  ahead.view_gaze_max_rad = 0;
  m.ahead_generator.emplace(*m.model, ahead);
  m.make_planners();
  // The goal: by default the map's far end less the robot's front and the safe distance; a goal
  // given must be one the robot can stand at inside the map. The robot's front is the further
  // of the two planners' (the head turned).
  double front = m.planner->front();
  if (m.gaze_planner) front = std::max(front, m.gaze_planner->front());
  const bool far_end = std::isfinite(options.map_max.x());
  const double goal_x_max = far_end
                                ? options.map_max.x() - front - m.o.planner.safe_distance_m - 0.05
                                : std::numeric_limits<double>::infinity();
  FieldErrors goal_errors;
  const bool no_goal = m.o.planner.goal_x_m < 0 || m.o.planner.goal_x_m >= 1e9;
  m.goal_rule = !no_goal ? "given" : far_end ? "the map's far end" : kGoalFollowsMap;
  if (no_goal && far_end) {
    m.o.planner.goal_x_m = goal_x_max;
    m.make_planners();
  } else if (!no_goal && !(m.o.planner.goal_x_m > 0 && m.o.planner.goal_x_m <= goal_x_max + 1e-9)) {
    goal_errors.add("goal x", format_number(m.o.planner.goal_x_m),
                    "in (0, " + format_number(round_down_to_cm(goal_x_max)) +
                        "] m: the map's far end less the robot's front and the safe distance");
  }
  if (!(m.o.planner.goal_y_m > options.map_min.y() && m.o.planner.goal_y_m < options.map_max.y()))
    goal_errors.add("goal y", format_number(m.o.planner.goal_y_m),
                    "inside the map's width (" + format_number(options.map_min.y()) + " to " +
                        format_number(options.map_max.y()) + " m)");
  goal_errors.throw_if_any("bad gate simulation options");
  map::MapBuilderOptions mb;
  mb.resolution_m = options.resolution_m;
  mb.map = options.map;
  if (options.map_layout == map::MapLayout::kDense) {  // the paper's fixed box
    const map::GridSpec spec =
        map::GridSpec::from_bounds(options.map_min, options.map_max, options.resolution_m);
    spec.validate(200'000'000);
    mb.fixed_grid = true;
    mb.grid_min = options.map_min;
    mb.grid_max = options.map_max;
  } else {  // cells stored where views reach, within the bounds given
    for (int a = 0; a < 3; ++a) {
      mb.sparse.clip_min[a] = std::max(options.map_min[a], -1e9);
      mb.sparse.clip_max[a] = std::min(options.map_max[a], 1e9);
    }
  }
  m.map.emplace(mb);
  m.renderer.emplace(scene, options.camera, options.render);
  m.stereo.emplace(options.camera.calibration(), options.stereo);
  m.model->require_link(options.camera_link);
}

GateSimulation::~GateSimulation() = default;

const map::GridMap& GateSimulation::map() const { return impl_->map->map(); }
bool GateSimulation::goal_follows_map() const { return impl_->goal_follows_map(); }
const std::string& GateSimulation::goal_rule() const { return impl_->goal_rule; }
const loco::StepPlanner& GateSimulation::planner() const { return *impl_->planner; }

// --- the loop ----------------------------------------------------------------------------------
//
// GateSimulation::run is the loop of named stages below, each with its own inputs and outputs:
// perceive (Perception: views rendered, stereo, the map), estimate (PoseEstimator: where the
// robot thinks it is; Loop::plan_start: the soles a plan starts from), look (Loop::look: the
// gaze), plan (Loop::plan, with the holds of HoldTracker), check progress (ProgressMonitor),
// continue the pattern (Loop::continue_pattern), record (Loop::record), walk (Loop::walk) and
// score (Loop::finish).

namespace {

// The robot's own estimate: legs + IMU with vision (`ekf`) and without (`odometry`), fed with the
// physics' sensors as it goes on; stereo odometry's motion between two views corrects `ekf` by
// stochastic cloning.
class PoseEstimator {
 public:
  PoseEstimator(const loco::RobotModel& model, const GateSimOptions& o, const PhysicsOptions& po)
      : o_(o),
        kin_(model, o.pattern.left_leg, o.pattern.right_leg),
        kin_state_(model),
        camera_link_(model.require_link(o.camera_link)),
        ekf_(ekf_options(o, po)),
        odometry_(ekf_options(o, po)) {
    if (o.pose_source == PoseSource::kEstimated)
      vo_.emplace(o.camera.calibration().rectified_geometry(), o.vision);
  }
  // The estimator's options: its IMU noise the physics' sensors', the soles' compliance the
  // fixed-step contact's (four loaded corners, each half the material's stiffness) unless the
  // caller gave one.
  static estimate::EkfOptions ekf_options(const GateSimOptions& o, const PhysicsOptions& po) {
    estimate::EkfOptions eo = o.estimator;
    eo.gyro_noise_density = po.sensors.gyro_noise_density;
    eo.gyro_random_walk = po.sensors.gyro_random_walk;
    eo.accel_noise_density = po.sensors.accel_noise_density;
    eo.accel_random_walk = po.sensors.accel_random_walk;
    eo.gravity = po.gravity;
    if (std::isinf(eo.sole_stiffness_n_per_m) && po.scheme == "fixed-step")
      eo.sole_stiffness_n_per_m = 4 * 0.5 * po.contact_stiffness;
    return eo;
  }
  bool on_estimate() const { return o_.pose_source != PoseSource::kTruth; }
  // The estimate the map and the plans take.
  const estimate::LegImuEkf& used() const {
    return o_.pose_source == PoseSource::kOdometry ? odometry_ : ekf_;
  }
  const estimate::LegImuEkf& with_vision() const { return ekf_; }
  const estimate::LegImuEkf& without_vision() const { return odometry_; }
  const Eigen::Isometry3d& X_BC() const { return X_BC_; }        // the camera in the root, now
  const estimate::SolesInBase& soles() const { return soles_; }  // the soles in the root, now

  // The sensor samples the physics recorded since the last call.
  void feed(const WalkResult& physics) {
    const std::vector<SensorSample>& S = physics.sensors;
    for (; next_sensor_ < S.size(); ++next_sensor_) {
      const SensorSample& sm = S[next_sensor_];
      const estimate::SolesInBase soles = kin_.soles(sm.joints);
      soles_ = soles;
      if (next_sensor_ == 0) {  // the robot starts where it is told it stands
        const BaseTruth& t0 = physics.truth.front();
        ekf_.reset(sm.t, t0.X_WB, t0.v_WB, soles);
        odometry_.reset(sm.t, t0.X_WB, t0.v_WB, soles);
        continue;
      }
      for (estimate::LegImuEkf* e : {&ekf_, &odometry_}) {
        e->predict(sm.t, sm.gyro, sm.accel, {sm.force_left_n, sm.force_right_n});
        e->update_kinematics(soles);
      }
    }
    if (!S.empty()) {
      loco::Posture p = kin_state_.model().zero_posture();
      p.X_WB = Eigen::Isometry3d::Identity();
      p.q = S.back().joints;
      kin_state_.set_posture(p);
      X_BC_ = kin_state_.link_pose(camera_link_);
    }
  }
  // Stereo odometry on a view's pair (on the views' worker); apply_vision takes it.
  void track(const cv::Mat& left, const cv::Mat& right, double* seconds) {
    if (!vo_) return;
    const double t0 = now_s();
    pending_ = vo_->track(left, right);
    *seconds += now_s() - t0;
  }
  // A view is taken now: the camera in the root at it, for the vision of that view.
  void mark_view() { view_BC_ = X_BC_; }
  // The camera's motion between the previous view (whose pose the estimate cloned) and the
  // last one, through the encoders' camera in the root at each: the root's motion, weighed by
  // the odometry's covariance moved into the root's frame.
  void apply_vision(GateSimResult* r) {
    if (!pending_) return;
    const odometry::OdometryFrame fr = *pending_;
    pending_.reset();
    if (!fr.tracked) {
      ++r->vision_lost;
      ekf_.drop_clone();
      return;
    }
    if (ekf_.has_clone()) {
      const Eigen::Isometry3d step_C = previous_0C_.inverse() * fr.X_0C;
      const Eigen::Isometry3d X_B0B1 = previous_BC_ * step_C * view_BC_.inverse();
      // A perturbation of the camera on the right, exp(xi), is one of the root by Ad(X_BC) xi.
      const Eigen::Matrix3d R_BC = view_BC_.linear();
      Eigen::Matrix<double, 6, 6> Ad = Eigen::Matrix<double, 6, 6>::Zero();
      Ad.block<3, 3>(0, 0) = R_BC;
      Ad.block<3, 3>(3, 3) = R_BC;
      Ad.block<3, 3>(3, 0) = skew3(view_BC_.translation()) * R_BC;
      Eigen::Matrix<double, 6, 6> cov = Ad * fr.covariance * Ad.transpose() * o_.vision_scale;
      cov.block<3, 3>(0, 0).diagonal().array() += o_.vision_floor_rad * o_.vision_floor_rad;
      cov.block<3, 3>(3, 3).diagonal().array() += o_.vision_floor_m * o_.vision_floor_m;
      if (ekf_.update_motion(X_B0B1, cov, o_.vision_gate) >= 0)
        ++r->vision_updates;
      else
        ++r->vision_rejected;
    }
    ekf_.clone_pose();
    previous_0C_ = fr.X_0C;
    previous_BC_ = view_BC_;
  }

 private:
  const GateSimOptions& o_;
  const estimate::LegKinematics kin_;
  loco::RobotState kin_state_;
  int camera_link_;
  estimate::LegImuEkf ekf_, odometry_;
  std::size_t next_sensor_ = 0;
  Eigen::Isometry3d X_BC_ = Eigen::Isometry3d::Identity();
  estimate::SolesInBase soles_;
  std::optional<odometry::StereoOdometry> vo_;
  std::optional<odometry::OdometryFrame> pending_;
  Eigen::Isometry3d previous_0C_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d previous_BC_ = Eigen::Isometry3d::Identity(), view_BC_ = previous_BC_;
};

// See: the head cameras' pair rendered at the camera's true pose, stereo, the map at the pose
// the robot thinks it has. The views during a step run on a worker while the physics goes on to
// the next one (one view at a time, in order, so the map is the same as run in line); a plan
// waits for every view before it.
class Perception {
 public:
  Perception(const Renderer& renderer, map::StereoDepth* stereo, map::MapBuilder* map,
             PoseEstimator* estimate, GateSimResult* r, bool true_depth, double far_m)
      : renderer_(renderer),
        stereo_(stereo),
        map_(map),
        estimate_(estimate),
        r_(r),
        true_depth_(true_depth),
        far_m_(static_cast<float>(far_m)) {}
  ~Perception() {
    if (pending_.valid()) pending_.wait();
  }
  // A view now, in line.
  void see_now(const WalkSimulator& physics, int camera) {
    wait();
    see(view_now(physics, camera));
  }
  // A view now, on the worker.
  void see_later(const WalkSimulator& physics, int camera) {
    wait();
    const View v = view_now(physics, camera);
    pending_ = std::async(std::launch::async, [this, v] { see(v); });
  }
  // Every view taken is in the map (rethrows what the worker threw).
  void wait() {
    if (pending_.valid()) pending_.get();
  }
  // The last view's camera, as mapped.
  const Eigen::Isometry3d& last_camera() const { return last_X_WC_map_; }

 private:
  struct View {
    std::uint64_t index = 0;
    double t = 0;
    Eigen::Isometry3d X_WC, X_WC_map, X_WB_estimate, X_WB_odometry, X_WB_truth;
  };
  // The view now (after the estimate took the last view's vision and the sensors since).
  View view_now(const WalkSimulator& physics, int camera) {
    estimate_->apply_vision(r_);
    estimate_->feed(physics.result());
    View v;
    v.index = frame_index_++;
    v.t = physics.time();
    v.X_WC = physics.link_pose(camera);
    v.X_WC_map = estimate_->on_estimate() ? estimate_->used().pose() * estimate_->X_BC() : v.X_WC;
    last_X_WC_map_ = v.X_WC_map;
    v.X_WB_estimate = estimate_->with_vision().pose();
    v.X_WB_odometry = estimate_->without_vision().pose();
    v.X_WB_truth = physics.result().truth.back().X_WB;
    estimate_->mark_view();
    return v;
  }
  void see(const View& v) {
    double t0 = now_s();
    const RenderedFrame f = renderer_.render_stereo(v.X_WC, v.index);
    double t1 = now_s();
    r_->times.render_s += t1 - t0;
    estimate_->track(f.left, f.right, &r_->times.vision_s);
    double t_vo = now_s();
    map::DepthFrame frame;
    const Status status = stereo_->compute(f.left, f.right, v.X_WC_map, &frame);
    if (status && true_depth_) {  // the same camera and pose, the renderer's depths
      f.depth_m.copyTo(frame.depth_m);
      for (int y = 0; y < frame.depth_m.rows; ++y) {
        float* z = frame.depth_m[y];
        for (int x = 0; x < frame.depth_m.cols; ++x)
          if (!std::isfinite(z[x])) z[x] = -far_m_;  // nothing hit: free up to the far limit
      }
    }
    double t2 = now_s();
    r_->times.stereo_s += t2 - t_vo;
    if (status && map_->add(frame)) {
      ++r_->frames;
      r_->cameras.push_back({v.t, v.X_WC});
      r_->camera_estimates.push_back({v.t, v.X_WC_map});
      r_->base_estimates.push_back({v.t, v.X_WB_estimate});
      r_->base_odometry.push_back({v.t, v.X_WB_odometry});
      r_->base_truth.push_back({v.t, v.X_WB_truth});
    }
    r_->times.map_s += now_s() - t2;
  }
  const Renderer& renderer_;
  map::StereoDepth* stereo_;
  map::MapBuilder* map_;
  PoseEstimator* estimate_;
  GateSimResult* r_;
  bool true_depth_ = false;
  float far_m_ = 0;
  std::future<void> pending_;
  std::uint64_t frame_index_ = 0;
  Eigen::Isometry3d last_X_WC_map_ = Eigen::Isometry3d::Identity();
};

// The gaze's route: over the heights of the lowest posture, half the narrowest one's width and
// the clearance from surfaces, seen up to the narrowest one's height, across the swath the
// standard posture needs; a robot whose neck does not turn (no yaw joint named, or none such)
// keeps looking ahead.
map::GazeQuery gaze_query_of(const GateSimOptions& o, const loco::RobotModel& model,
                             const loco::StepPlanner& planner) {
  map::GazeQuery q = o.gaze;
  if (model.joint_index(o.pattern.neck_yaw_joint) < 0) q.max_rad = 0;
  const int L = planner.levels();
  q.band_near_m = o.map.band_near_m;
  q.band_far_m = o.map.band_far_m;
  q.z_low_m = o.planner.space.floor_clearance_m;
  q.z_high_m = planner.level(L, 0).height + o.planner.clearance_m;
  q.half_width_m = 0.5 * planner.level(0, L).width + o.planner.clearance_m;
  // The swath: the room the standard posture needs either side, its clearance and sway included.
  if (o.gaze_swath) {
    const loco::PostureLevel& standard = planner.level(0, 0);
    q.swath_half_width_m = 0.5 * standard.width + planner.lateral_margin(standard);
  }
  // So narrow, the posture stands this high: where the route is seen free low, the gaze goes
  // where it is not seen up to there.
  q.z_seen_m = planner.level(0, L).height + o.planner.clearance_m;
  return q;
}

// A blocked place's look place counts as in view up to this far beyond the depth band [m].
constexpr double kLookPastBand = 0.5;

std::string mm_text(double v) { return format_number(std::round(v * 1000) / 1000); }

}  // namespace

class GateSimulation::Impl::Loop {
 public:
  Loop(Impl& m, const GateProgress& progress)
      : m_(m), o_(m.o), progress_(progress), wall0_(now_s()) {}
  GateSimResult run();

 private:
  std::size_t sample_at(double t) const;
  // Estimate: the soles (and posture) the plan starts from at sample k, and the planar motion
  // from the pattern's frame to where the robot thinks it is.
  void plan_start(std::size_t k, Eigen::Vector3d* to_world);
  // Perceive: the part of the map the movable space and the gaze read (the map itself where it
  // is the fixed box; else a window of it within the bounds, as far as it holds cells).
  const map::DenseGridMap& seen();
  // The goal, where it follows the map: past the last obstacle the map shows.
  void follow_goal();
  // Where the first views reach the floor along the way: the space nearer, which no view of a
  // robot walking on will range, is free a priori where it was never seen.
  void first_reach(const map::DenseGridMap& seen);
  // Look: the gaze for the steps planned now and, in *route, the optimistic route to the goal
  // the lateral path leads along (GateSimOptions::lead_route; empty: none).
  double look(std::vector<Eigen::Vector2d>* route) const;
  // Plan: from state_ with the gaze; the planner used (the turned head's where it turns).
  loco::StepPlan plan(double gaze, const loco::StepPlanner** planner);
  // Progress: whether the plan's first step gets further; false and the reason when the robot
  // has stalled.
  bool progresses(const loco::StepPlan& plan, const loco::StepPlanner& planner);
  // Continue the pattern at sample k with the planned steps (none when stalled); false when the
  // first cannot be walked.
  bool continue_pattern(const loco::StepPlan& plan, std::size_t k, bool stalled,
                        const Eigen::Vector3d& to_pattern, double gaze);
  // Record the step walked and where the plan leaves the robot.
  void record(const loco::StepPlan& plan, std::size_t k, double gaze);
  // Walk to t_walk with the views during the step; false when the robot fell.
  bool walk(double t_walk, bool last);
  // Score the run.
  void finish();

  Impl& m_;
  const GateSimOptions& o_;
  const GateProgress& progress_;
  double wall0_;
  GateSimResult r_;
  std::optional<WalkSimulator> physics_;
  std::optional<PoseEstimator> estimate_;
  std::optional<Perception> perception_;
  std::optional<ProgressMonitor> monitor_;
  std::optional<HoldTracker> holds_;
  int camera_ = 0;
  double dt_ = 0.005;
  loco::PlannerState state_;
  double T_ = 0;  // where the next plan continues the pattern
  std::uint64_t decision_ = 0;
  loco::FreeSpaceGrid free_;
  std::optional<map::DenseGridMap> window_;  // seen(), for a growing map
  double near_x_ = 0;                        // the window's near end: free a priori before it
  // Never-seen cells nearer than this are free a priori (a growing map: first_reach).
  double unseen_free_x_ = -std::numeric_limits<double>::infinity();
  GoalRule goal_rule_;
  std::map<long, SpaceRecord> space_;  // by slice
  map::GazeQuery gaze_query_;
  double walked_gaze_ = 0;  // the last steps walked turn the head so (at their end)
  // What the last plan's blocked place lacks and was never seen (gaze_block), and whether it held.
  std::optional<Eigen::Vector3d> look_place_;
  bool last_hold_ = false;
  double half_view_rad_ = 0;  // half the camera's horizontal field of view
};

std::size_t GateSimulation::Impl::Loop::sample_at(double t) const {
  const loco::Pattern& p = r_.pattern;
  return std::min(p.samples.size() - 1,
                  static_cast<std::size_t>(
                      std::max(0L, std::lround(t / dt_) - static_cast<long>(p.first_index))));
}

void GateSimulation::Impl::Loop::plan_start(std::size_t k, Eigen::Vector3d* to_world) {
  const loco::PatternSample& at = r_.pattern.samples[k];
  const Eigen::Vector3d pattern_soles[2] = {xy_yaw(at.X_WLsole), xy_yaw(at.X_WRsole)};
  // On the estimate: the planner starts from the soles where the robot thinks they will be
  // (the pattern's at T, moved by the planar motion between the pattern's soles now and the
  // estimated ones: the estimated root through the encoders' kinematics); its steps go back
  // into the pattern's frame by the inverse motion.
  *to_world = Eigen::Vector3d::Zero();
  if (estimate_->on_estimate()) {
    const Eigen::Isometry3d& X_WB = estimate_->used().pose();
    const Eigen::Vector3d estimated[2] = {xy_yaw(X_WB * estimate_->soles()[0]),
                                          xy_yaw(X_WB * estimate_->soles()[1])};
    const loco::PatternSample& now = r_.pattern.samples[sample_at(physics_->time())];
    const Eigen::Vector3d pattern_now[2] = {xy_yaw(now.X_WLsole), xy_yaw(now.X_WRsole)};
    *to_world = soles_motion(pattern_now, estimated);
  }
  state_.left = apply_planar(*to_world, pattern_soles[0]);
  state_.right = apply_planar(*to_world, pattern_soles[1]);
}

const map::DenseGridMap& GateSimulation::Impl::Loop::seen() {
  if (const map::DenseGridMap* dense = m_.map->dense()) return *dense;
  // Within the bounds given; along an unbounded axis, as far as the map holds cells (the near
  // end along x: near_x_).
  const map::GridMap& m = m_.map->map();
  const map::GridSpec b = m.bounds();
  Eigen::Vector3d lo = o_.map_min, hi = o_.map_max;
  lo.x() = near_x_;
  // Without a near end, from a metre behind the robot (the plans and the gaze look ahead; what
  // lies further behind counts as free, as before a box's near end).
  if (!std::isfinite(o_.map_min.x()))
    lo.x() = std::max(near_x_, 0.5 * (state_.left.x() + state_.right.x()) - 1.0);
  if (!std::isfinite(o_.map_max.x())) hi.x() = b.max_corner().x();
  hi.x() = std::max(hi.x(), lo.x() + m.resolution());
  // Unbounded across: as wide as the map holds cells (where the views reached).
  if (!std::isfinite(o_.map_min.y())) lo.y() = b.min_corner().y();
  if (!std::isfinite(o_.map_max.y())) hi.y() = b.max_corner().y();
  hi.y() = std::max(hi.y(), lo.y() + m.resolution());
  window_.emplace(map::DenseGridMap::window(m, map::GridSpec::from_bounds(lo, hi, m.resolution())));
  return *window_;
}

void GateSimulation::Impl::Loop::first_reach(const map::DenseGridMap& seen) {
  // The nearest cell seen (free or occupied) at the floor's clearance within the robot's half
  // width of where it stands.
  const map::GridSpec& g = seen.spec();
  const double y0 = 0.5 * (state_.left.y() + state_.right.y());
  const double half = 0.5 * m_.planner->level(0, 0).width;
  map::CellKey lo, hi;
  const double z = o_.planner.space.floor_clearance_m + 0.5 * g.resolution;
  const bool inside = g.key_of(Eigen::Vector3d(g.origin.x(), y0 - half, z), &lo) &&
                      g.key_of(Eigen::Vector3d(g.origin.x(), y0 + half, z), &hi);
  double reach = 0.5 * (state_.left.x() + state_.right.x()) + o_.map.band_far_m;
  for (int i = 0; inside && i < g.size.x(); ++i) {
    bool seen_here = false;
    for (int j = lo.j; j <= hi.j && !seen_here; ++j)
      seen_here = seen.state(g.index(map::CellKey{i, j, lo.k})) == map::CellState::kObserved;
    if (seen_here) {
      reach = g.center(map::CellKey{i, 0, 0}).x() - 0.5 * g.resolution;
      break;
    }
  }
  unseen_free_x_ = reach;
}

void GateSimulation::Impl::Loop::follow_goal() {
  if (!m_.goal_follows_map()) return;
  const double y = m_.planner->options().goal_y_m;
  const double x = goal_past_obstacles(free_, y, goal_rule_);
  m_.planner->set_goal(x, y);
  if (m_.gaze_planner) m_.gaze_planner->set_goal(x, y);
  monitor_->set_goal(x, y);
}

double GateSimulation::Impl::Loop::look(std::vector<Eigen::Vector2d>* route) const {
  // Toward the first place not seen free on the optimistic route to the goal, where the plan
  // starts upright enough; from where the last steps left the head, step by step. The route
  // itself, for the lateral path to lead along, at any posture.
  route->clear();
  if (!(gaze_query_.max_rad > 0) && !o_.lead_route) return 0;
  map::GazeQuery q = gaze_query_;
  q.camera = perception_->last_camera().translation();
  q.heading_rad = std::atan2(std::sin(state_.left.z()) + std::sin(state_.right.z()),
                             std::cos(state_.left.z()) + std::cos(state_.right.z()));
  const bool turns = q.max_rad > 0 && state_.duck <= o_.gaze_max_duck;
  double gaze = 0;
  if (turns || o_.lead_route) {
    map::GazeQuery r = q;
    if (!turns) r.max_rad = 0;
    r.start = 0.5 * (state_.left.head<2>() + state_.right.head<2>());
    r.goal = Eigen::Vector2d(m_.planner->options().goal_x_m, m_.planner->options().goal_y_m);
    map::GazeChoice c = map::choose_gaze(window_ ? *window_ : *m_.map->dense(), r);
    gaze = c.yaw_rad;
    if (o_.lead_route) *route = std::move(c.route);
  }
  if (!(q.max_rad > 0)) return 0;
  // Where the way is blocked: at what the blocked place lacks and was never seen
  // (gaze_block), where that lies in the depth band (its mean up to kLookPastBand beyond: its
  // nearer cells are in it); while the robot holds there, stepping in place, at any posture.
  // Only where it lies outside the view along the path: a place in view is ranged if it can be.
  if (look_place_ && (turns || last_hold_)) {
    const Eigen::Vector2d to = look_place_->head<2>() - q.camera.head<2>();
    const double d = to.norm();
    const double bearing = std::remainder(std::atan2(to.y(), to.x()) - q.heading_rad, 2 * M_PI);
    if (d >= q.band_near_m && d <= q.band_far_m + kLookPastBand &&
        std::abs(bearing) > half_view_rad_)
      gaze = std::clamp(bearing, -q.max_rad, q.max_rad);  // beyond min_turn_rad: half the view
  }
  return limit_gaze(gaze, walked_gaze_, o_.gaze_step_rad);
}

loco::StepPlan GateSimulation::Impl::Loop::plan(double gaze, const loco::StepPlanner** planner) {
  // The steps turn the head from where the last steps left it to this gaze: planned with the
  // head turned either way where either is not along the path.
  *planner = gaze != 0 || walked_gaze_ != 0 ? &*m_.gaze_planner : &*m_.planner;
  state_.observe = holds_->observe();
  loco::StepPlan plan = (*planner)->plan(state_, free_);
  holds_->update(plan.hold, plan.path.blocked, plan.path.block_x);
  look_place_.reset();
  if (o_.gaze_block) look_place_ = (*planner)->block_look_place(free_, plan.path);
  last_hold_ = plan.hold;
  for (const loco::ProfilePoint& pt : plan.profile) {
    const long key = std::lround(pt.x / free_.resolution);
    space_[key] = SpaceRecord{pt.x, pt.y, pt.free_height, pt.free_width, pt.left, pt.right};
  }
  return plan;
}

bool GateSimulation::Impl::Loop::progresses(const loco::StepPlan& plan,
                                            const loco::StepPlanner& planner) {
  if (plan.steps.empty() || plan.stop || plan.goal_reached) return true;
  // Holding to look is not stalling (HoldTracker bounds the hold).
  if (plan.hold) return true;
  const loco::PlannedStep& s = plan.steps.front();
  const int stalled = monitor_->update(s.x, s.y);
  if (stalled < o_.max_stalled_steps) return true;
  // Stepping without getting anywhere: the planner finds no room to advance into.
  r_.stop_reason = "no progress for " + std::to_string(stalled) + " steps (none " +
                   format_number(o_.min_progress_m) +
                   " m past x = " + mm_text(monitor_->furthest_x()) +
                   " m, nor further across) at x = " + mm_text(s.x) + " m: ";
  if (plan.path.blocked) {  // what fails where the way is blocked
    r_.stop_reason += planner.block_reason(free_, plan.path);
    r_.stop_x_m = plan.path.block_x;
  } else if (!plan.advance_reason.empty()) {  // what fails for the step ahead
    r_.stop_reason += plan.advance_reason;
  } else {
    r_.stop_reason +=
        "the movable space ahead has no room for any posture to advance into (there: free "
        "height " +
        mm_text(s.free_height) + " m, free width " + mm_text(s.free_width) + " m; the robot " +
        mm_text(s.robot_height) + " x " + mm_text(s.robot_width) + " m)";
  }
  return false;
}

bool GateSimulation::Impl::Loop::continue_pattern(const loco::StepPlan& plan, std::size_t k,
                                                  bool stalled, const Eigen::Vector3d& to_pattern,
                                                  double gaze) {
  loco::WalkPlan rest;
  rest.stand_before_s = decision_ == 0 ? o_.stand_before_s : 0;
  rest.stand_after_s = o_.stand_after_s;
  // with_rise: each step asks for its level's z_c itself, not less the walked rise
  // (loco::PostureLevel::walk_height).
  auto lay_steps = [&](bool with_rise) {
    rest.steps.clear();
    if (stalled) return;
    for (const loco::PlannedStep& s : plan.steps) {
      loco::StepSpec spec = s.spec;
      spec.to = apply_planar(to_pattern, spec.to);
      if (with_rise) spec.waist_height = m_.planner->level(s.duck, s.narrow).waist_height;
      if (gaze_query_.max_rad > 0) spec.upper_body[o_.pattern.neck_yaw_joint] = gaze;
      rest.steps.push_back(spec);
    }
  };
  lay_steps(false);
  bool with_rise = false;
  const loco::Continuation from{&r_.pattern, k};
  loco::Pattern cont;
  bool walkable = !stalled;
  // A later step beyond the legs' range (the preview of later steps shapes the earlier ones)
  // ends the steps walked before it: the next plan starts from there. Where the first cannot
  // be walked, the robot stops where it is and says why (the steps stay in the result).
  for (;;) {
    try {
      cont = m_.generator->generate(rest, &from);
      break;
    } catch (const InputError& e) {
      if (rest.steps.size() > 1) {
        rest.steps.pop_back();
        continue;
      }
      // Where even the first step is beyond the legs at the height that walks the silhouette
      // (a step in place, low, from soles far apart), the steps as high as the pattern keeps
      // them by itself.
      if (!with_rise && !stalled) {
        with_rise = true;
        lay_steps(true);
        continue;
      }
      walkable = false;
      r_.stop_reason = std::string("at t = ") + mm_text(T_) +
                       " s the planned steps cannot be walked: " + e.what();
      rest.steps.clear();
      cont = m_.generator->generate(rest, &from);
      break;
    }
  }
  loco::splice(&r_.pattern, cont);
  if (!rest.steps.empty() && walkable) walked_gaze_ = gaze;
  return walkable;
}

void GateSimulation::Impl::Loop::record(const loco::StepPlan& plan, std::size_t k, double gaze) {
  const loco::PlannedStep& s = plan.steps.front();
  StepRecord rec;
  rec.t = decision_ == 0 ? o_.stand_before_s : r_.pattern.samples[k].t;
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
  rec.gaze_rad = gaze;
  r_.steps.push_back(rec);
  state_.next_foot = s.spec.foot == loco::Foot::kLeft ? loco::Foot::kRight : loco::Foot::kLeft;
  state_.duck = s.duck;
  state_.narrow = s.narrow;
}

bool GateSimulation::Impl::Loop::walk(double t_walk, bool last) {
  // More views during the step (the map only; the next plan uses them all).
  bool fell = false;
  const double t_from = physics_->time();
  for (int j = 1; j < o_.frames_per_step && !fell && !last; ++j) {
    double tp = now_s();
    fell = !physics_->advance_to(t_from + (t_walk - t_from) * j / o_.frames_per_step);
    r_.times.physics_s += now_s() - tp;
    if (!fell) perception_->see_later(*physics_, camera_);
  }
  double tp = now_s();
  if (!fell) fell = !physics_->advance_to(t_walk);
  r_.times.physics_s += now_s() - tp;
  perception_->wait();
  return !fell;
}

void GateSimulation::Impl::Loop::finish() {
  WalkSimulator& physics = *physics_;
  Eigen::Vector3d lo, hi;
  physics.link_bounds(&lo, &hi);
  r_.final_rear_x_m = lo.x();
  r_.final_front_x_m = hi.x();
  for (const Gate& g : m_.scene.gates) {
    if (lo.x() > g.x + g.thickness) ++r_.gates_passed;
  }
  estimate_->feed(physics.result());
  const Eigen::Isometry3d X_WB_end = physics.result().truth.back().X_WB;
  r_.final_position_error_m =
      (estimate_->with_vision().pose().translation() - X_WB_end.translation()).norm();
  r_.odometry_final_position_error_m =
      (estimate_->without_vision().pose().translation() - X_WB_end.translation()).norm();
  if (o_.pose_source == PoseSource::kOdometry)
    r_.final_position_error_m = r_.odometry_final_position_error_m;
  double sq = 0;
  for (std::size_t k = 0; k < r_.cameras.size(); ++k) {
    const Eigen::Isometry3d &a = r_.cameras[k].X_WS, &b = r_.camera_estimates[k].X_WS;
    sq += (a.translation() - b.translation()).squaredNorm();
    const double yaw = std::remainder(yaw_of(b.linear()) - yaw_of(a.linear()), 2 * M_PI);
    r_.camera_yaw_error_max_deg = std::max(r_.camera_yaw_error_max_deg, std::abs(yaw) * 180 / M_PI);
  }
  if (!r_.cameras.empty()) r_.camera_position_rmse_m = std::sqrt(sq / r_.cameras.size());
  r_.physics = physics.finish();
  r_.fell = r_.physics.fell;
  r_.fall_reason = r_.physics.fall_reason;
  r_.scene_contacts = r_.physics.scene_contacts;
  r_.min_clearance_m = r_.physics.min_clearance_m;
  r_.final_x_m = r_.physics.trace.empty() ? 0 : r_.physics.trace.back().base.x();
  r_.sim_time_s = r_.physics.sim_time_s;
  for (const auto& kv : space_) r_.space.push_back(kv.second);
  r_.wall_time_s = now_s() - wall0_;
  r_.goal_x_m = m_.planner->options().goal_x_m;
  r_.goal_y_m = m_.planner->options().goal_y_m;
  r_.goal_rule = m_.goal_rule;
  r_.prior_free_x_m = std::isfinite(unseen_free_x_) ? unseen_free_x_ : o_.map_min.x();
  if (!r_.stopped && !r_.goal_reached && !r_.fell) {
    r_.stopped = true;
    r_.stop_reason = "the simulated time limit of " + format_number(o_.max_time_s) + " s";
  }
}

GateSimResult GateSimulation::Impl::Loop::run() {
  r_.gates_total = static_cast<int>(m_.scene.gates.size());
  // Standing, then the steps as the map shows the way.
  loco::WalkPlan start;
  start.stand_before_s = o_.stand_before_s;
  start.stand_after_s = 0;
  r_.pattern = m_.generator->generate(start);
  dt_ = r_.pattern.dt;
  PhysicsOptions po = o_.physics;
  po.sensors.enabled = true;  // the estimates are made (and reported) whatever the source
  physics_.emplace(*m_.model, m_.scene, po);
  physics_->start(r_.pattern);
  camera_ = physics_->link_index(o_.camera_link);
  r_.pose_source = pose_source_name(o_.pose_source);
  estimate_.emplace(*m_.model, o_, po);
  perception_.emplace(*m_.renderer, &*m_.stereo, &*m_.map, &*estimate_, &r_,
                      o_.depth_source == DepthSource::kTruth, o_.stereo.depth_far_m);
  state_.left = start.left_start;
  state_.right = start.right_start;
  T_ = o_.stand_before_s;
  monitor_.emplace(o_.min_progress_m, m_.planner->options().goal_x_m, o_.planner.goal_y_m,
                   o_.planner.goal_tolerance_m,
                   0.5 * (start.left_start.y() + start.right_start.y()));
  holds_.emplace(o_.max_hold_plans);
  gaze_query_ = gaze_query_of(o_, *m_.model, *m_.planner);
  const map::PinholeCamera pinhole = o_.camera.pinhole();
  half_view_rad_ = std::atan(0.5 * pinhole.width_px / pinhole.fx_px);
  // A growing map's window begins behind the robot; what lies before the first views' reach
  // along the floor is free a priori (first_reach). A box's near end is its own.
  const double x_start = 0.5 * (start.left_start.x() + start.right_start.x());
  near_x_ = std::isfinite(o_.map_min.x()) ? o_.map_min.x() : x_start + m_.planner->back() - 0.1;
  goal_rule_.half_width_m = 0.5 * m_.planner->level(0, 0).width + o_.goal_corridor_m;
  goal_rule_.z_low_m = o_.planner.space.floor_clearance_m;
  goal_rule_.z_high_m = o_.map_max.z();
  goal_rule_.rear_m = -m_.planner->back();
  goal_rule_.past_m = o_.goal_past_m;
  goal_rule_.min_x_m = x_start + o_.map.band_far_m;
  if (m_.goal_follows_map()) {
    m_.planner->set_goal(goal_rule_.min_x_m, o_.planner.goal_y_m);
    if (m_.gaze_planner) m_.gaze_planner->set_goal(goal_rule_.min_x_m, o_.planner.goal_y_m);
  }
  for (decision_ = 0;; ++decision_) {
    perception_->see_now(*physics_, camera_);  // see
    const double t3 = now_s();
    const map::DenseGridMap& view = seen();
    if (decision_ == 0 && !std::isfinite(o_.map_min.x())) first_reach(view);
    free_ = free_space_of(view, o_.min_observations, o_.fill_gaps, unseen_free_x_);
    follow_goal();
    // The first plan continues from the start, so that the standing before the first step is
    // the preview of it; later ones from T.
    const std::size_t k = decision_ == 0 ? 0 : sample_at(T_);
    Eigen::Vector3d to_world;
    plan_start(k, &to_world);  // estimate
    std::vector<Eigen::Vector2d> route;
    const double gaze = look(&route);
    m_.planner->set_lead(route);
    if (m_.gaze_planner) m_.gaze_planner->set_lead(route);
    const loco::StepPlanner* planner = nullptr;
    const loco::StepPlan plan = this->plan(gaze, &planner);
    const double t4 = now_s();
    r_.times.plan_s += t4 - t3;
    const bool stalled = !progresses(plan, *planner);
    const bool walkable = continue_pattern(plan, k, stalled, invert_planar(to_world), gaze);
    r_.times.pattern_s += now_s() - t4;
    if (!plan.steps.empty() && walkable) record(plan, k, gaze);
    const bool last = !walkable || plan.steps.empty() ||
                      ((plan.stop || plan.goal_reached) && plan.steps.size() == 1);
    if (!walkable) {
      r_.stopped = true;
    } else if (last) {
      r_.stopped = plan.stop;
      r_.stop_reason = plan.stop_reason;
      if (plan.stop) r_.stop_x_m = plan.path.block_x;
      r_.goal_reached = plan.goal_reached;
    }
    // Walk: to the next step's start (where the next plan continues), or to the end.
    const double T_next = plan.steps.empty() ? T_
                                             : T_ + plan.steps.front().spec.double_support_s +
                                                   plan.steps.front().spec.single_support_s;
    const double t_walk = last ? r_.pattern.samples.back().t : std::min(T_, o_.max_time_s);
    const bool fell = !walk(t_walk, last);
    if (progress_) {
      const std::string what = plan.steps.empty()
                                   ? "standing"
                                   : "step to x " + mm_text(plan.steps.front().x) + " m, waist " +
                                         mm_text(plan.steps.front().spec.waist_height) + " m";
      if (!progress_(physics_->time(), physics_->result().trace.back().base.x(), what) && !last &&
          !fell) {
        r_.interrupted = true;
        r_.stopped = true;
        r_.stop_reason =
            "interrupted at t = " + format_number(std::round(physics_->time() * 100) / 100) + " s";
        break;
      }
    }
    if (fell || last || physics_->time() >= o_.max_time_s - 1e-9) break;
    T_ = std::max(T_next, T_ + dt_);
  }
  finish();
  return std::move(r_);
}

GateSimResult GateSimulation::run(const GateProgress& progress) {
  Impl::Loop loop(*impl_, progress);
  return loop.run();
}

}  // namespace gridwalk::sim
