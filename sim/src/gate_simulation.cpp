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
#include "gridwalk/estimate/leg_kinematics.hpp"
#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/loco/silhouette.hpp"
#include "gridwalk/map/map_builder.hpp"
#include "gridwalk/map/view_gain.hpp"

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

// A planar rigid motion (x, y, yaw) applied to a pose (x, y, yaw), and its inverse.
Eigen::Vector3d apply_2d(const Eigen::Vector3d& D, const Eigen::Vector3d& p) {
  const double c = std::cos(D.z()), s = std::sin(D.z());
  return Eigen::Vector3d(D.x() + c * p.x() - s * p.y(), D.y() + s * p.x() + c * p.y(),
                         p.z() + D.z());
}
Eigen::Vector3d inverse_2d(const Eigen::Vector3d& D) {
  const double c = std::cos(D.z()), s = std::sin(D.z());
  return Eigen::Vector3d(-(c * D.x() + s * D.y()), -(-s * D.x() + c * D.y()), -D.z());
}
// The planar motion that takes the pair of soles `a` (left, right) onto `b`: their mid points
// onto each other, turned by the mean of their yaw differences.
Eigen::Vector3d pair_motion(const Eigen::Vector3d a[2], const Eigen::Vector3d b[2]) {
  const double yaw = std::atan2(std::sin(b[0].z() - a[0].z()) + std::sin(b[1].z() - a[1].z()),
                                std::cos(b[0].z() - a[0].z()) + std::cos(b[1].z() - a[1].z()));
  const Eigen::Vector2d ma = 0.5 * (a[0].head<2>() + a[1].head<2>()),
                        mb = 0.5 * (b[0].head<2>() + b[1].head<2>());
  const Eigen::Vector2d t = mb - Eigen::Rotation2Dd(yaw) * ma;
  return Eigen::Vector3d(t.x(), t.y(), yaw);
}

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

PoseSource parse_pose_source(const std::string& name) {
  for (PoseSource s : {PoseSource::kEstimated, PoseSource::kOdometry, PoseSource::kTruth})
    if (name == pose_source_name(s)) return s;
  throw InputError("pose source = " + name + " (expected estimated, odometry or truth)");
}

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

struct GateSimulation::Impl {
  Scene scene;
  GateSimOptions o;
  std::string urdf;
  std::optional<loco::RobotModel> model;
  std::optional<loco::PatternGenerator> generator;
  std::optional<loco::PatternGenerator> ahead_generator;  // the head not turned by a gaze
  std::optional<loco::StepPlanner> planner;
  std::optional<loco::StepPlanner> gaze_planner;  // the head turned by the gaze either way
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
  // The head turns by the gaze: the view control lets it, and the planner's silhouettes cover it.
  m.o.pattern.view_gaze_max_rad = options.gaze.max_rad;
  m.urdf = options.robot_urdf.empty() ? loco::default_robot_path() : options.robot_urdf;
  m.model.emplace(loco::RobotModel::load(m.urdf));
  m.generator.emplace(*m.model, m.o.pattern);
  // The planner's silhouettes of the head looking along the path; with a gaze, a second
  // planner's of the head turned either way, used where the steps planned turn it.
  loco::PatternOptions ahead = m.o.pattern;
  ahead.view_gaze_max_rad = 0;
  m.ahead_generator.emplace(*m.model, ahead);
  m.planner.emplace(*m.ahead_generator, options.planner);
  // The goal: by default the map's far end less the robot's front and the safe distance; a goal
  // given must be one the robot can stand at inside the map.
  // With a gaze, the robot's front is the further of the two planners' (the head turned).
  if (m.o.gaze.max_rad > 0) m.gaze_planner.emplace(*m.generator, options.planner);
  const double front =
      std::max(m.planner->front(), m.gaze_planner ? m.gaze_planner->front() : m.planner->front());
  const double goal_x_max = options.map_max.x() - front - m.o.planner.safe_distance_m - 0.05;
  FieldErrors goal_errors;
  if (m.o.planner.goal_x_m < 0 || m.o.planner.goal_x_m >= 1e9) {
    m.o.planner.goal_x_m = goal_x_max;
    m.planner.emplace(*m.ahead_generator, m.o.planner);
    if (m.gaze_planner) m.gaze_planner.emplace(*m.generator, m.o.planner);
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
  PhysicsOptions po = o.physics;
  po.sensors.enabled = true;  // the estimates are made (and reported) whatever the source
  WalkSimulator physics(*m.model, m.scene, po);
  physics.start(pattern);
  const int camera = physics.link_index(o.camera_link);
  r.pose_source = pose_source_name(o.pose_source);
  // The pattern's sample at time t.
  auto sample_at = [&](double t) {
    return std::min(pattern.samples.size() - 1,
                    static_cast<std::size_t>(std::max(
                        0L, std::lround(t / dt) - static_cast<long>(pattern.first_index))));
  };

  // The robot's own estimate: legs + IMU, with vision (ekf) and without (ekf_odometry), fed with
  // the sensors as the physics goes on; a state of its own for the kinematics.
  const estimate::LegKinematics kin(*m.model, o.pattern.left_leg, o.pattern.right_leg);
  loco::RobotState kin_state(*m.model);
  const int camera_link = m.model->require_link(o.camera_link);
  estimate::EkfOptions eo = o.estimator;
  eo.gyro_noise_density = po.sensors.gyro_noise_density;
  eo.gyro_random_walk = po.sensors.gyro_random_walk;
  eo.accel_noise_density = po.sensors.accel_noise_density;
  eo.accel_random_walk = po.sensors.accel_random_walk;
  eo.gravity = po.gravity;
  // The soles' compliance (the fixed-step contact: four loaded corners, each half the material's
  // stiffness), unless the caller gave one.
  if (std::isinf(eo.sole_stiffness_n_per_m) && po.scheme == "fixed-step")
    eo.sole_stiffness_n_per_m = 4 * 0.5 * po.contact_stiffness;
  estimate::LegImuEkf ekf(eo), ekf_odometry(eo);
  std::size_t next_sensor = 0;
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();  // the camera in the root, now
  estimate::SolesInBase soles_now;                         // the soles in the root, now
  auto feed = [&] {
    const std::vector<SensorSample>& S = physics.result().sensors;
    for (; next_sensor < S.size(); ++next_sensor) {
      const SensorSample& sm = S[next_sensor];
      const estimate::SolesInBase soles = kin.soles(sm.joints);
      soles_now = soles;
      if (next_sensor == 0) {  // the robot starts where it is told it stands
        const BaseTruth& t0 = physics.result().truth.front();
        ekf.reset(sm.t, t0.X_WB, t0.v_WB, soles);
        ekf_odometry.reset(sm.t, t0.X_WB, t0.v_WB, soles);
        continue;
      }
      for (estimate::LegImuEkf* e : {&ekf, &ekf_odometry}) {
        e->predict(sm.t, sm.gyro, sm.accel, {sm.force_left_n, sm.force_right_n});
        e->update_kinematics(soles);
      }
    }
    if (!S.empty()) {
      loco::Posture p = m.model->zero_posture();
      p.X_WB = Eigen::Isometry3d::Identity();
      p.q = S.back().joints;
      kin_state.set_posture(p);
      X_BC = kin_state.link_pose(camera_link);
    }
  };
  const bool on_estimate = o.pose_source != PoseSource::kTruth;
  estimate::LegImuEkf& used = o.pose_source == PoseSource::kOdometry ? ekf_odometry : ekf;
  // Vision: stereo odometry on every view; its motion between two views corrects the estimate
  // (applied on the main thread when the estimate is at the later view's time).
  std::optional<odometry::StereoOdometry> vo;
  if (o.pose_source == PoseSource::kEstimated)
    vo.emplace(o.camera.calibration().rectified_geometry(), o.vision);
  std::optional<odometry::OdometryFrame> vo_pending;
  Eigen::Isometry3d vo_previous_0C = Eigen::Isometry3d::Identity(), previous_BC = X_BC;
  Eigen::Isometry3d view_BC = X_BC;  // the camera in the root at the pending view
  // The camera's motion between the previous view (whose pose the estimate cloned) and this
  // one, through the encoders' camera in the root at each: the root's motion, weighed by the
  // odometry's covariance moved into the root's frame.
  auto apply_vision = [&] {
    if (!vo_pending) return;
    const odometry::OdometryFrame fr = *vo_pending;
    vo_pending.reset();
    if (!fr.tracked) {
      ++r.vision_lost;
      ekf.drop_clone();
      return;
    }
    if (ekf.has_clone()) {
      const Eigen::Isometry3d step_C = vo_previous_0C.inverse() * fr.X_0C;
      const Eigen::Isometry3d X_B0B1 = previous_BC * step_C * view_BC.inverse();
      // A perturbation of the camera on the right, exp(xi), is one of the root by Ad(X_BC) xi.
      const Eigen::Matrix3d R_BC = view_BC.linear();
      Eigen::Matrix<double, 6, 6> Ad = Eigen::Matrix<double, 6, 6>::Zero();
      Ad.block<3, 3>(0, 0) = R_BC;
      Ad.block<3, 3>(3, 3) = R_BC;
      Ad.block<3, 3>(3, 0) = skew3(view_BC.translation()) * R_BC;
      Eigen::Matrix<double, 6, 6> cov = Ad * fr.covariance * Ad.transpose() * o.vision_scale;
      cov.block<3, 3>(0, 0).diagonal().array() += o.vision_floor_rad * o.vision_floor_rad;
      cov.block<3, 3>(3, 3).diagonal().array() += o.vision_floor_m * o.vision_floor_m;
      if (ekf.update_motion(X_B0B1, cov, o.vision_gate) >= 0)
        ++r.vision_updates;
      else
        ++r.vision_rejected;
    }
    ekf.clone_pose();
    vo_previous_0C = fr.X_0C;
    previous_BC = view_BC;
  };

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
  // Sideways progress in place: across from where the robot last got further along.
  double y_last_further = 0.5 * (start.left_start.y() + start.right_start.y()), widest_aside = 0;
  double nearest_goal_y = std::numeric_limits<double>::infinity();
  Eigen::Isometry3d last_X_WC_map = Eigen::Isometry3d::Identity();  // the last view's, as mapped
  // The gaze's route: over the heights of the lowest posture, half the narrowest one's width
  // and the clearance from surfaces.
  map::GazeQuery gaze_query = o.gaze;
  // A robot whose neck does not turn (no yaw joint named, or none such) keeps looking ahead.
  if (m.model->joint_index(o.pattern.neck_yaw_joint) < 0) gaze_query.max_rad = 0;
  {
    const int L = m.planner->levels();
    gaze_query.band_near_m = o.map.band_near_m;
    gaze_query.band_far_m = o.map.band_far_m;
    gaze_query.z_low_m = o.planner.space.floor_clearance_m;
    gaze_query.z_high_m = m.planner->level(L, 0).height + o.planner.clearance_m;
    gaze_query.half_width_m = 0.5 * m.planner->level(0, L).width + o.planner.clearance_m;
  }
  double gaze = 0;         // this plan's
  double walked_gaze = 0;  // the last steps walked turn the head so (at their end)
  // See: the head cameras' pair rendered at the camera's pose, stereo, the map. The views during
  // a step run on a worker while the physics goes on to the next one (one view at a time, in
  // order, so the map is the same as run in line); a plan waits for every view before it.
  std::future<void> pending;
  auto wait_for_views = [&] {
    if (pending.valid()) pending.get();  // (rethrows what the worker threw)
  };
  // One view: rendered at the camera's true pose, mapped at the pose the robot thinks it has.
  struct View {
    std::uint64_t index = 0;
    double t = 0;
    Eigen::Isometry3d X_WC, X_WC_map, X_WB_estimate, X_WB_odometry, X_WB_truth;
  };
  auto see = [&](const View& v) {
    double t0 = now_s();
    const RenderedFrame f = m.renderer->render_stereo(v.X_WC, v.index);
    double t1 = now_s();
    r.times.render_s += t1 - t0;
    if (vo) vo_pending = vo->track(f.left, f.right);
    double t_vo = now_s();
    r.times.vision_s += t_vo - t1;
    map::DepthFrame frame;
    const Status status = m.stereo->compute(f.left, f.right, v.X_WC_map, &frame);
    double t2 = now_s();
    r.times.stereo_s += t2 - t_vo;
    if (status && m.map->add(frame)) {
      ++r.frames;
      r.cameras.push_back({v.t, v.X_WC});
      r.camera_estimates.push_back({v.t, v.X_WC_map});
      r.base_estimates.push_back({v.t, v.X_WB_estimate});
      r.base_odometry.push_back({v.t, v.X_WB_odometry});
      r.base_truth.push_back({v.t, v.X_WB_truth});
    }
    r.times.map_s += now_s() - t2;
  };
  // The view now (after the estimate took the last view's vision and the sensors since).
  auto view_now = [&] {
    apply_vision();
    feed();
    View v;
    v.index = frame_index++;
    v.t = physics.time();
    v.X_WC = physics.link_pose(camera);
    v.X_WC_map = on_estimate ? used.pose() * X_BC : v.X_WC;
    last_X_WC_map = v.X_WC_map;
    v.X_WB_estimate = ekf.pose();
    v.X_WB_odometry = ekf_odometry.pose();
    v.X_WB_truth = physics.result().truth.back().X_WB;
    view_BC = X_BC;
    return v;
  };
  auto perceive = [&](std::uint64_t /*decision*/) {
    wait_for_views();
    see(view_now());
  };
  auto perceive_later = [&] {
    wait_for_views();
    const View v = view_now();
    pending = std::async(std::launch::async, [&see, v] { see(v); });
  };
  for (std::uint64_t decision = 0;; ++decision) {
    // See: the head cameras' pair from the simulated robot, stereo, the map.
    perceive(decision);

    // Plan from T on: the soles and posture the pattern has there.
    const double t3 = now_s();
    free = free_space_of(*m.map->dense(), o.min_observations, o.fill_gaps);
    // The first plan continues from the start, so that the standing before the first step is
    // the preview of it; later ones from T.
    const std::size_t k = decision == 0 ? 0 : sample_at(T);
    const loco::PatternSample& at = pattern.samples[k];
    const Eigen::Vector3d pattern_soles[2] = {xy_yaw(at.X_WLsole), xy_yaw(at.X_WRsole)};
    // On the estimate: the planner starts from the soles where the robot thinks they will be
    // (the pattern's at T, moved by the planar motion between the pattern's soles now and the
    // estimated ones: the estimated root through the encoders' kinematics); its steps go back
    // into the pattern's frame by the inverse motion.
    Eigen::Vector3d to_world(0, 0, 0);
    if (on_estimate) {
      const Eigen::Vector3d estimated[2] = {xy_yaw(used.pose() * soles_now[0]),
                                            xy_yaw(used.pose() * soles_now[1])};
      const loco::PatternSample& now = pattern.samples[sample_at(physics.time())];
      const Eigen::Vector3d pattern_now[2] = {xy_yaw(now.X_WLsole), xy_yaw(now.X_WRsole)};
      to_world = pair_motion(pattern_now, estimated);
    }
    state.left = apply_2d(to_world, pattern_soles[0]);
    state.right = apply_2d(to_world, pattern_soles[1]);
    // Look: toward the first place not seen free on the optimistic route to the goal.
    // The steps planned turn the head from where the last steps left it to this gaze: planned
    // with the head turned either way where either is not along the path.
    gaze = 0;
    if (gaze_query.max_rad > 0 && state.duck <= o.gaze_max_duck) {
      map::GazeQuery q = gaze_query;
      q.camera = last_X_WC_map.translation();
      q.heading_rad = std::atan2(std::sin(state.left.z()) + std::sin(state.right.z()),
                                 std::cos(state.left.z()) + std::cos(state.right.z()));
      q.start = 0.5 * (state.left.head<2>() + state.right.head<2>());
      q.goal = Eigen::Vector2d(m.o.planner.goal_x_m, m.o.planner.goal_y_m);
      gaze = map::choose_gaze(*m.map->dense(), q).yaw_rad;
    }
    const loco::StepPlanner& planner = gaze != 0 || walked_gaze != 0 ? *m.gaze_planner : *m.planner;
    const loco::StepPlan plan = planner.plan(state, free);
    const Eigen::Vector3d to_pattern = inverse_2d(to_world);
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
      const bool further = s.x > furthest_x + o.min_progress_m;
      // Sideways from where the robot last got further: further across than ever since.
      const double across = std::abs(s.y - y_last_further);
      const bool aside = !further && across > widest_aside + o.min_progress_m;
      stalled = further || closer || aside ? 0 : stalled + 1;
      if (further || closer) furthest_x = std::max(furthest_x, s.x);
      if (further) {
        y_last_further = s.y;
        widest_aside = 0;
      } else if (aside) {
        widest_aside = across;
      }
      if (s.x >= m.o.planner.goal_x_m - m.o.planner.goal_tolerance_m)
        nearest_goal_y = std::min(nearest_goal_y, off_goal);
      if (stalled >= o.max_stalled_steps) {
        stalled_out = true;
        r.stop_reason =
            "no progress for " + std::to_string(stalled) + " steps (none " +
            format_number(o.min_progress_m) +
            " m past x = " + format_number(std::round(furthest_x * 1000) / 1000) +
            " m, nor further across) at x = " + format_number(std::round(s.x * 1000) / 1000) +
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
    if (!stalled_out) {
      for (const loco::PlannedStep& s : plan.steps) {
        loco::StepSpec spec = s.spec;
        spec.to = apply_2d(to_pattern, spec.to);
        if (gaze_query.max_rad > 0) spec.upper_body[o.pattern.neck_yaw_joint] = gaze;
        rest.steps.push_back(spec);
      }
    }
    const loco::Continuation from{&pattern, k};
    loco::Pattern cont;
    bool unwalkable = stalled_out;
    // A later step beyond the legs' range (the preview of later steps shapes the earlier ones)
    // ends the steps walked before it: the next plan starts from there. Where the first cannot
    // be walked, the robot stops where it is and says why (the steps stay in the result).
    for (;;) {
      try {
        cont = m.generator->generate(rest, &from);
        break;
      } catch (const InputError& e) {
        if (rest.steps.size() > 1) {
          rest.steps.pop_back();
          continue;
        }
        unwalkable = true;
        r.stop_reason = std::string("at t = ") + format_number(std::round(T * 1000) / 1000) +
                        " s the planned steps cannot be walked: " + e.what();
        rest.steps.clear();
        cont = m.generator->generate(rest, &from);
        break;
      }
    }
    loco::splice(&pattern, cont);
    if (!rest.steps.empty() && !unwalkable) walked_gaze = gaze;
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
      rec.gaze_rad = gaze;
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
      if (plan.stop) r.stop_x_m = plan.path.block_x;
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
  r.final_rear_x_m = lo.x();
  r.final_front_x_m = hi.x();
  for (const Gate& g : m.scene.gates) {
    if (lo.x() > g.x + g.thickness) ++r.gates_passed;
  }
  feed();
  const Eigen::Isometry3d X_WB_end = physics.result().truth.back().X_WB;
  r.final_position_error_m = (ekf.pose().translation() - X_WB_end.translation()).norm();
  r.odometry_final_position_error_m =
      (ekf_odometry.pose().translation() - X_WB_end.translation()).norm();
  if (o.pose_source == PoseSource::kOdometry)
    r.final_position_error_m = r.odometry_final_position_error_m;
  double sq = 0;
  for (std::size_t k = 0; k < r.cameras.size(); ++k) {
    const Eigen::Isometry3d &a = r.cameras[k].X_WS, &b = r.camera_estimates[k].X_WS;
    sq += (a.translation() - b.translation()).squaredNorm();
    const double yaw = std::remainder(yaw_of(b.linear()) - yaw_of(a.linear()), 2 * M_PI);
    r.camera_yaw_error_max_deg = std::max(r.camera_yaw_error_max_deg, std::abs(yaw) * 180 / M_PI);
  }
  if (!r.cameras.empty()) r.camera_position_rmse_m = std::sqrt(sq / r.cameras.size());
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
