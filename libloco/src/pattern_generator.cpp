#include "gridwalk/loco/pattern_generator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/silhouette.hpp"
#include "gridwalk/loco/view_control.hpp"

namespace gridwalk::loco {
namespace {

// Quintic blend 0 -> 1 with zero velocity and acceleration at both ends, and its derivatives.
inline double blend(double s) {
  return s <= 0 ? 0 : s >= 1 ? 1 : s * s * s * (10 - 15 * s + 6 * s * s);
}
inline double blend_dd(double s) {
  return s <= 0 || s >= 1 ? 0 : 60 * s - 180 * s * s + 120 * s * s * s;
}

Eigen::Isometry3d sole_pose(const Eigen::Vector3d& xyyaw, double z = 0) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(xyyaw.z(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(xyyaw.x(), xyyaw.y(), z);
  return X;
}

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// One phase of the timeline.
struct Phase {
  double t0, t1;
  int step;  // -1: standing
  Support support;
  Eigen::Vector2d zmp0, zmp1;                    // ZMP moves linearly from zmp0 to zmp1
  Eigen::Vector3d left0, left1, right0, right1;  // soles at the start and end (x, y, yaw)
  double z0, z1;    // mass-point height over the whole step (ds + ss): set on both phases
  double zt0, zt1;  // the span of the height change
};

Eigen::Vector3d log_rotation(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (const auto& q : p) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], q) <= 0) --k;
    h[k++] = q;
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h;  // counter-clockwise
}

LegGeometry read_leg_of(const RobotModel& model, const LegJoints& leg, const std::string& what) {
  std::string sole = leg.sole_link;
  if (sole.empty()) {
    const int j = model.joint_index(leg.joints[5]);
    if (j < 0)
      throw InputError("robot " + model.source() + ": " + what + ": no joint " + leg.joints[5] +
                       " in the robot");
    sole = model.joints()[j].child_link;
  }
  return read_leg(model, leg.joints, sole, leg.X_LinkSole, what);
}

}  // namespace

PatternGenerator::PatternGenerator(const RobotModel& model, const PatternOptions& options)
    : model_(model),
      state_(model),
      options_(options),
      left_(read_leg_of(model, options.left_leg, "left leg")),
      right_(read_leg_of(model, options.right_leg, "right leg")) {
  options_.preview.validate();
  view_camera_ = model.link_index(options_.camera_link);
  view_neck_ = model.joint_index(options_.neck_pitch_joint);
  view_chest_p_ = model.joint_index(options_.chest_pitch_joint);
  view_neck_y_ = model.joint_index(options_.neck_yaw_joint);
  view_chest_y_ = model.joint_index(options_.chest_yaw_joint);
  {
    FieldErrors e;
    if (!(options_.view_nod_rad >= 0 && options_.view_nod_rad <= 0.6))
      e.add("view nod", format_number(options_.view_nod_rad), "0 to 0.6 rad");
    if (!(options_.view_nod_period_s > 0) || !std::isfinite(options_.view_nod_period_s))
      e.add("view nod period", format_number(options_.view_nod_period_s), "> 0 s");
    if (!(options_.view_gaze_max_rad >= 0 && options_.view_gaze_max_rad <= 1.0))
      e.add("view gaze max", format_number(options_.view_gaze_max_rad), "0 to 1 rad");
    if (!(options_.view_lift_distance_m >= 0) || !std::isfinite(options_.view_lift_distance_m))
      e.add("view lift distance", format_number(options_.view_lift_distance_m), ">= 0 m");
    if (!(options_.view_gaze_nod_rad >= 0 && options_.view_gaze_nod_rad <= 0.6))
      e.add("view gaze nod", format_number(options_.view_gaze_nod_rad), "0 to 0.6 rad");
    e.throw_if_any("bad pattern options");
  }
  // The sole's contact rectangle: the footprint of the foot's collision boxes in the sole frame.
  state_.set_posture(model_.zero_posture());
  const int foot = model_.link_index(model_.joints()[left_.joints[5]].child_link);
  const Eigen::Isometry3d X_SW = state_.link_pose(left_.sole_link).inverse();
  bool found = false;
  SoleShape s{1e9, -1e9, 1e9, -1e9};
  for (const LinkBox& b : model_.collision_boxes()) {
    if (b.link != foot) continue;
    const Eigen::Isometry3d X = X_SW * state_.link_pose(foot) * b.X_LG;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d p = X * Eigen::Vector3d(((c & 1) ? 0.5 : -0.5) * b.size.x(),
                                                    ((c & 2) ? 0.5 : -0.5) * b.size.y(),
                                                    ((c & 4) ? 0.5 : -0.5) * b.size.z());
      s.x_min = std::min(s.x_min, p.x()), s.x_max = std::max(s.x_max, p.x());
      s.y_min = std::min(s.y_min, p.y()), s.y_max = std::max(s.y_max, p.y());
    }
    found = true;
  }
  if (found) sole_ = s;
  // Contact bricks given (a robot whose feet are meshes): the sole is the brick's face.
  if (options_.sole_half_size.minCoeff() > 0)
    sole_ = SoleShape{-options_.sole_half_size.x(), options_.sole_half_size.x(),
                      -options_.sole_half_size.y(), options_.sole_half_size.y()};
  // The standard walking posture's upper body.
  for (const auto& [name, v] : options_.standard_upper) {
    if (model_.joint_index(name) >= 0) standard_upper_[name] = v;
  }
  // The root's height over the sole with the legs straight (the zero posture), and the camera's
  // mounting pitch there, to a micro-radian (URDF angles have six digits).
  {
    Posture z = model_.zero_posture();
    state_.set_posture(z);
    if (view_camera_ >= 0) {
      const Eigen::Vector3d axis = state_.link_pose(view_camera_).linear().col(2);
      view_mount_pitch_ =
          std::round(std::atan2(-axis.z(), std::hypot(axis.x(), axis.y())) * 1e6) / 1e6;
    }
    const Eigen::Isometry3d X_WS = state_.link_pose(left_.sole_link) * left_.X_LinkSole;
    straight_waist_z_ =
        -(state_.link_pose(model_.link_index(model_.root_link())).inverse() * X_WS.translation())
             .z();
  }
  if (view_camera_ >= 0 && options_.view_lift_distance_m > 0) {
    state_.set_posture(standard_posture());
    view_lift_standard_ = upper_edge_lift(state_.link_pose(view_camera_).translation().z());
  }
}

double PatternGenerator::upper_edge_lift(double camera_height_m) const {
  const double H = options_.standard_height_m;
  const double Hc = std::min(camera_height_m, H - 0.01);
  if (!(options_.view_lift_distance_m > 0) || !(Hc > 0)) return 0.0;
  return lift_over(Hc, view_direction(H, Hc, options_.camera_vfov_rad).distance);
}

double PatternGenerator::lift_over(double Hc, double eq9_distance_m) const {
  const double H = options_.standard_height_m;
  if (!(options_.view_lift_distance_m > 0)) return 0.0;
  return std::max(0.0, std::atan((H - Hc) / options_.view_lift_distance_m) -
                           std::atan((H - Hc) / eq9_distance_m));
}

Posture PatternGenerator::posture_at(double waist_z, const Eigen::Vector3d& left,
                                     const Eigen::Vector3d& right,
                                     const std::map<std::string, double>& upper,
                                     std::string* why) const {
  Posture p = model_.zero_posture();
  for (const auto& [name, v] : upper) p.q[model_.require_joint(name)] = v;
  const double yaw = 0.5 * (left.z() + right.z());
  p.X_WB = sole_pose(
      Eigen::Vector3d(0.5 * (left.x() + right.x()), 0.5 * (left.y() + right.y()), yaw), waist_z);
  std::array<double, 6> q;
  std::string w;
  const bool ok_l = solve_leg(left_, state_, p.X_WB, sole_pose(left), &q, &w);
  for (int i = 0; i < 6; ++i) p.q[left_.joints[i]] = q[i];
  if (!ok_l && why) *why = w;
  const bool ok_r = solve_leg(right_, state_, p.X_WB, sole_pose(right), &q, &w);
  for (int i = 0; i < 6; ++i) p.q[right_.joints[i]] = q[i];
  if (!ok_r && why) *why = w;
  return p;
}

Posture PatternGenerator::standard_posture() const {
  const Eigen::Vector3d l(0, left_.hip_in_root.y(), 0), r(0, right_.hip_in_root.y(), 0);
  std::string why;
  // Knees bent so that the waist is 0.06 m below its straight-leg height.
  return posture_at(straight_waist_z_ - 0.06, l, r, standard_upper_, &why);
}

double PatternGenerator::standard_waist_height() const {
  state_.set_posture(standard_posture());
  return state_.com().z();
}

double PatternGenerator::standard_posture_height() const {
  if (model_.collision_boxes().empty()) return 0.0;
  state_.set_posture(standard_posture());
  return silhouette(state_, 0.0).height;
}

double PatternGenerator::view_cover_distance(double z_low_m, double z_high_m) const {
  if (view_camera_ < 0 || view_neck_ < 0) return 0.0;
  // The standard posture's soles stand at x = 0 (standard_posture): the camera's x is how far
  // ahead of the mid-soles point it is.
  const Posture standard = standard_posture();
  // The camera's height, its distance ahead of the mid-soles point and the elevation of an edge
  // of its view, nodded by `nod` (0 to 1).
  struct Edge {
    double z, ahead, elevation;
  };
  const auto edge = [&](double nod, double side) {
    Posture p = standard;
    apply_view_control(&p, nod);
    state_.set_posture(p);
    const Eigen::Isometry3d X = state_.link_pose(view_camera_);
    const Eigen::Vector3d axis = X.linear().col(2);
    const double elevation = std::atan2(axis.z(), std::hypot(axis.x(), axis.y()));
    return Edge{X.translation().z(), X.translation().x(),
                elevation + side * 0.5 * options_.camera_vfov_rad};
  };
  const Edge low = edge(1.0, -1.0), high = edge(0.0, 1.0);
  double d = 0;
  if (z_low_m < low.z) {
    if (!(low.elevation < 0)) return std::numeric_limits<double>::infinity();
    d = std::max(d, low.ahead + (low.z - z_low_m) / std::tan(-low.elevation));
  }
  if (z_high_m > high.z) {
    if (!(high.elevation > 0)) return std::numeric_limits<double>::infinity();
    d = std::max(d, high.ahead + (z_high_m - high.z) / std::tan(high.elevation));
  }
  return d;
}

Posture PatternGenerator::balanced_posture(double waist_height,
                                           const std::map<std::string, double>& upper) const {
  std::map<std::string, double> all = standard_upper_;
  for (const auto& [name, v] : upper) all[name] = v;
  const Eigen::Vector3d l(0, left_.hip_in_root.y(), 0), r(0, right_.hip_in_root.y(), 0);
  Posture p;
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();  // waist position relative to the CoM target
  std::string why;
  for (int it = 0; it < 4; ++it) {
    p = posture_at(waist_height, l, r, all, &why);  // legs solved for the waist placed below
    p.X_WB.translation() = Eigen::Vector3d(0, 0, waist_height) + shift;
    stand_on_soles(&p, waist_height, "standing");
    state_.set_posture(p);
    shift -= state_.com() - Eigen::Vector3d(0, 0, waist_height);
  }
  return p;
}

Posture PatternGenerator::walked_posture(double waist_height,
                                         const std::map<std::string, double>& upper) const {
  Posture p = balanced_posture(waist_height, upper);
  const Posture standard = standard_posture();
  state_.set_posture(standard);
  const double offset = state_.com().z() - standard.X_WB.translation().z();
  p.X_WB.translation().z() = waist_height - offset;
  stand_on_soles(&p, waist_height, "walking");
  return p;
}

void PatternGenerator::stand_on_soles(Posture* p, double waist_height, const char* doing) const {
  std::array<double, 6> q;
  std::string why;
  for (const auto* leg : {&left_, &right_}) {
    const Eigen::Vector3d foot(0, leg->hip_in_root.y(), 0);
    if (!solve_leg(*leg, state_, p->X_WB, sole_pose(foot), &q, &why)) {
      throw InputError(std::string(doing) + " with the mass point at " +
                       format_number(waist_height) + " m: " +
                       (leg == &left_ ? "left" : "right") + " leg: " + why);
    }
    for (int i = 0; i < 6; ++i) p->q[leg->joints[i]] = q[i];
  }
}

Posture PatternGenerator::staggered_posture(const Posture& p, double ahead, double sway) const {
  Posture out = p;
  out.X_WB.translation().x() += sway;
  state_.set_posture(p);
  Eigen::Isometry3d soles[2] = {state_.link_pose(left_.sole_link) * left_.X_LinkSole,
                                state_.link_pose(right_.sole_link) * right_.X_LinkSole};
  soles[0].translation().x() += ahead;
  soles[1].translation().x() -= ahead;
  std::array<double, 6> q;
  std::string why;
  for (const auto* leg : {&left_, &right_}) {
    if (!solve_leg(*leg, state_, out.X_WB, soles[leg == &left_ ? 0 : 1], &q, &why)) {
      throw InputError("the soles " + format_number(2 * std::abs(ahead)) + " m apart along the " +
                       "path, the waist at " + format_number(p.X_WB.translation().z()) + " m" +
                       (sway != 0 ? " and " + format_number(sway) + " m along" : std::string()) +
                       ": " + (leg == &left_ ? "left" : "right") + " leg: " + why);
    }
    for (int i = 0; i < 6; ++i) out.q[leg->joints[i]] = q[i];
  }
  return out;
}

void PatternGenerator::apply_view_control(Eigen::VectorXd* q, double camera_height_m,
                                          double nod) const {
  const int neck = view_neck_, chest_p = view_chest_p_, neck_y = view_neck_y_,
            chest_y = view_chest_y_;
  if (neck < 0 || view_camera_ < 0) return;
  // Eq. 9 needs the camera below H; one at or above it looks as it would 1 cm below (with the
  // trunk bending it then turns smoothly, instead of switching on as the camera goes below H).
  const double H = options_.standard_height_m;
  const double Hc = std::min(camera_height_m, H - 0.01);
  const bool turns = neck_y >= 0 && chest_y >= 0;
  const double gaze =
      turns ? std::clamp((*q)[neck_y], -options_.view_gaze_max_rad, options_.view_gaze_max_rad)
            : 0.0;
  if (Hc > 0) {
    const ViewDirection v = view_direction(H, Hc, options_.camera_vfov_rad);
    const double chest = chest_p >= 0 ? (*q)[chest_p] : 0.0;
    const JointInfo& nj = model_.joints()[neck];
    const double depth =
        options_.view_nod_rad +
        (options_.view_gaze_max_rad > 0
             ? options_.view_gaze_nod_rad * std::abs(gaze) / options_.view_gaze_max_rad
             : 0.0);
    const double lift = std::max(0.0, lift_over(Hc, v.distance) - view_lift_standard_);
    (*q)[neck] = std::clamp(
        v.neck_pitch - chest - view_mount_pitch_ + nod * depth - (1 - nod) * lift, nj.lower,
        nj.upper);
  }
  if (turns) {
    const JointInfo& yj = model_.joints()[neck_y];
    (*q)[neck_y] = std::clamp(gaze - (*q)[chest_y], yj.lower, yj.upper);
  }
}

void PatternGenerator::apply_view_control(Posture* posture, double nod) const {
  if (view_camera_ < 0) return;
  state_.set_posture(*posture);
  apply_view_control(&posture->q, state_.link_pose(view_camera_).translation().z(), nod);
}

double PatternGenerator::lateral_reach(double waist_height) const {
  const Posture p = balanced_posture(waist_height, {});
  double reach = std::numeric_limits<double>::infinity();
  for (int side = 0; side < 2; ++side) {  // the left sole stepping out, then the right
    const LegGeometry& support = side == 0 ? right_ : left_;
    const LegGeometry& swing = side == 0 ? left_ : right_;
    const double out = side == 0 ? 1.0 : -1.0;
    const double hip_y = swing.hip_in_root.y() - support.hip_in_root.y();
    std::array<double, 6> q;
    std::string why;
    // Landing: the swing sole `d` further out than its hip's standard place, the waist halfway
    // between the soles (double support, the mass point moving across).
    auto ok = [&](double d) {
      Eigen::Isometry3d X_WB = p.X_WB;
      X_WB.translation().x() = 0;
      X_WB.translation().y() = 0.5 * (hip_y + out * d);
      return solve_leg(support, state_, X_WB, sole_pose(Eigen::Vector3d::Zero()), &q, &why) &&
             solve_leg(swing, state_, X_WB, sole_pose(Eigen::Vector3d(0, hip_y + out * d, 0)), &q,
                       &why);
    };
    double lo = 0, hi = 1.0;
    if (!ok(lo)) return 0.0;
    while (hi - lo > 1e-3) {
      const double mid = 0.5 * (lo + hi);
      (ok(mid) ? lo : hi) = mid;
    }
    reach = std::min(reach, lo);
  }
  return reach;
}

// One pattern's generation, stage by stage: the timeline of phases, the references every dt,
// the preview control's mass point, the initial posture, the upper body's motions, the
// whole-body postures, and Kajita's multibody correction.
class PatternGenerator::Build {
 public:
  Build(const PatternGenerator& generator, const WalkPlan& plan, const Continuation* from);
  Pattern run();

 private:
  // An upper-body joint's motion in time.
  struct Segment {
    double t0, t1;
    int joint;
    double target, from;
    bool started;
  };
  // The sample a continuation starts from (checked: in double support with the height at
  // rest), and the index of the first sample.
  void start_from();
  // The upper-body joints: the standard posture, then the plan's (every joint named exists).
  void set_upper();
  void lay_timeline();
  void sample_references();
  // The mass point's offset from the waist in the initial posture (c_i).
  void set_initial();
  void collect_segments();
  void build_postures();
  // The upper body where the postures start: a continuation's, with the motions under way there
  // taking their start values from where they are now.
  Eigen::VectorXd upper_at_start();
  void move_upper(double t, Eigen::VectorXd* q_upper);
  // c_err: the CoM of the initial posture with its upper body replaced by q_upper; and the
  // camera's height above the waist (recomputed only where the upper body moved).
  void update_upper_com(const Eigen::VectorXd& q_upper);
  void pose_sample(PatternSample* s, const Eigen::VectorXd& q_upper) const;
  // Kajita's second stage: the ZMP error of the multibody model, fed back through the same
  // preview controller, corrects the mass point (and so the waist).
  void correct_by_multibody();

  const PatternGenerator& g_;
  const WalkPlan& plan_;
  const Continuation* from_;
  double dt_ = 0;
  const PatternSample* s0_ = nullptr;  // the sample a continuation starts from
  std::size_t k0_ = 0;                 // the index of the first sample (t = k0 dt)
  std::map<std::string, double> upper_;
  double z_start_ = 0;
  std::vector<Phase> phases_;
  double t_first_ = 0, t_end_ = 0;
  std::size_t K_ = 0;
  Pattern pattern_;
  std::vector<Eigen::Vector2d> ref_;
  std::vector<double> zs_, zdds_;
  std::vector<CartState> com_used_;
  std::vector<Segment> segments_;
  std::vector<bool> is_leg_;
  int camera_ = -1;
  Eigen::VectorXd last_upper_;
  Eigen::Vector3d c_err_local_ = Eigen::Vector3d::Zero();
  double camera_above_waist_ = 0;
};

Pattern PatternGenerator::generate(const WalkPlan& plan, const Continuation* from) const {
  return Build(*this, plan, from).run();
}

PatternGenerator::Build::Build(const PatternGenerator& generator, const WalkPlan& plan,
                               const Continuation* from)
    : g_(generator), plan_(plan), from_(from), dt_(generator.options_.preview.dt) {}

Pattern PatternGenerator::Build::run() {
  start_from();
  set_upper();
  z_start_ = s0_ ? s0_->z : plan_.waist_height > 0 ? plan_.waist_height : g_.standard_waist_height();
  lay_timeline();
  sample_references();
  const std::vector<CartState> com = run_preview_control(g_.options_.preview, ref_, zs_, zdds_,
                                                         s0_ ? &s0_->com_plan : nullptr);
  pattern_.zmp_error_max_m = max_zmp_error(com, ref_, zs_, zdds_, g_.options_.preview.gravity);
  set_initial();
  collect_segments();
  com_used_ = com;
  is_leg_.assign(static_cast<std::size_t>(g_.model_.num_joints()), false);
  for (int j : g_.left_.joints) is_leg_[static_cast<std::size_t>(j)] = true;
  for (int j : g_.right_.joints) is_leg_[static_cast<std::size_t>(j)] = true;
  camera_ = g_.model_.link_index(g_.options_.camera_link);
  build_postures();
  correct_by_multibody();
  return std::move(pattern_);
}

void PatternGenerator::Build::start_from() {
  if (!from_) return;
  if (!from_->pattern || from_->sample >= from_->pattern->samples.size())
    throw InputError("pattern continuation: no sample " + std::to_string(from_->sample));
  if (std::abs(from_->pattern->dt - dt_) > 1e-12)
    throw InputError("pattern continuation: the pattern's period " +
                     format_number(from_->pattern->dt) + " s differs from the generator's");
  const std::vector<PatternSample>& ps = from_->pattern->samples;
  s0_ = &ps[from_->sample];
  k0_ = from_->pattern->first_index + from_->sample;
  // The height's rate from central differences (it is zero at a step's start; the differences
  // see the quintic's jerk: about 1e-6 m for 0.15 m over a step).
  const bool z_at_rest = from_->sample == 0 || from_->sample + 1 >= ps.size() ||
                         std::abs(ps[from_->sample + 1].z - ps[from_->sample - 1].z) < 1e-5;
  if (s0_->support != Support::kDouble || !z_at_rest ||
      std::abs(s0_->X_WLsole.translation().z()) > 1e-9 ||
      std::abs(s0_->X_WRsole.translation().z()) > 1e-9) {
    throw InputError("pattern continuation at t = " + format_number(s0_->t) +
                     " s: not a sample in double support with the height at rest");
  }
}

void PatternGenerator::Build::set_upper() {
  upper_ = g_.standard_upper_;
  for (const auto& [name, v] : plan_.posture) {
    g_.model_.require_joint(name);
    upper_[name] = v;
  }
  for (const StepSpec& s : plan_.steps) {
    for (const auto& kv : s.upper_body) g_.model_.require_joint(kv.first);
  }
  for (const UpperBodyMotion& m : plan_.motions) {
    for (const auto& kv : m.joints) g_.model_.require_joint(kv.first);
  }
}

void PatternGenerator::Build::lay_timeline() {
  auto xy_yaw = [](const Eigen::Isometry3d& X) {
    return Eigen::Vector3d(X.translation().x(), X.translation().y(),
                           std::atan2(X.linear()(1, 0), X.linear()(0, 0)));
  };
  auto middle = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return Eigen::Vector2d(0.5 * (a.x() + b.x()), 0.5 * (a.y() + b.y()));
  };
  Eigen::Vector3d left = s0_ ? xy_yaw(s0_->X_WLsole) : plan_.left_start,
                  right = s0_ ? xy_yaw(s0_->X_WRsole) : plan_.right_start;
  t_first_ = static_cast<double>(k0_) * dt_;
  double t = t_first_, z = z_start_;
  Eigen::Vector2d zmp = s0_ ? s0_->zmp_ref : middle(left, right);
  phases_.push_back({t, t + plan_.stand_before_s, -1, Support::kDouble, zmp, zmp, left, left,
                     right, right, z, z, 0, 1});
  t += plan_.stand_before_s;
  for (std::size_t i = 0; i < plan_.steps.size(); ++i) {
    const StepSpec& s = plan_.steps[i];
    const bool moving_left = s.foot == Foot::kLeft;
    const Eigen::Vector3d& support = moving_left ? right : left;
    const Eigen::Vector2d support_xy = support.head<2>();
    const double z_next = s.waist_height > 0 ? s.waist_height : z;
    const double t_end = t + s.double_support_s + s.single_support_s;
    phases_.push_back({t, t + s.double_support_s, static_cast<int>(i), Support::kDouble, zmp,
                       support_xy, left, left, right, right, z, z_next, t, t_end});
    Eigen::Vector3d to = s.to;
    const Eigen::Vector3d& from_pose = moving_left ? left : right;
    to.z() = from_pose.z() + wrap(to.z() - from_pose.z());  // turn the short way
    phases_.push_back({t + s.double_support_s, t_end, static_cast<int>(i),
                       moving_left ? Support::kRight : Support::kLeft, support_xy, support_xy,
                       left, moving_left ? to : left, right, moving_left ? right : to, z, z_next,
                       t, t_end});
    (moving_left ? left : right) = to;
    zmp = support_xy;
    z = z_next;
    t = t_end;
  }
  const double ds_final = plan_.steps.empty() ? 0.1 : plan_.steps.back().double_support_s;
  const Eigen::Vector2d final_mid = middle(left, right);
  phases_.push_back({t, t + ds_final, -1, Support::kDouble, zmp, final_mid, left, left, right,
                     right, z, z, 0, 1});
  t += ds_final;
  phases_.push_back({t, t + plan_.stand_after_s, -1, Support::kDouble, final_mid, final_mid, left,
                     left, right, right, z, z, 0, 1});
  t_end_ = t + plan_.stand_after_s;
}

void PatternGenerator::Build::sample_references() {
  K_ = static_cast<std::size_t>(std::floor((t_end_ - t_first_) / dt_ + 1e-9)) + 1;
  pattern_.dt = dt_;
  pattern_.first_index = k0_;
  pattern_.samples.resize(K_);
  ref_.resize(K_);
  zs_.resize(K_);
  zdds_.resize(K_);
  std::size_t ph = 0;
  for (std::size_t k = 0; k < K_; ++k) {
    PatternSample& s = pattern_.samples[k];
    s.t = static_cast<double>(k0_ + k) * dt_;
    while (ph + 1 < phases_.size() && s.t >= phases_[ph].t1 - 1e-9) ++ph;
    const Phase& p = phases_[ph];
    const double tau = p.t1 > p.t0 ? std::clamp((s.t - p.t0) / (p.t1 - p.t0), 0.0, 1.0) : 1.0;
    s.zmp_ref = p.zmp0 + (p.zmp1 - p.zmp0) * blend(tau);  // smooth shifts: no corners to chase
    s.support = p.support;
    s.step = p.step;
    const double b = blend(tau);
    const double lift = p.support == Support::kDouble
                            ? 0.0
                            : plan_.step_height * 0.5 * (1 - std::cos(2 * M_PI * tau));
    const Eigen::Vector3d l = p.left0 + (p.left1 - p.left0) * b,
                          r = p.right0 + (p.right1 - p.right0) * b;
    s.X_WLsole = sole_pose(l, p.support == Support::kRight ? lift : 0.0);
    s.X_WRsole = sole_pose(r, p.support == Support::kLeft ? lift : 0.0);
    const double T = p.zt1 - p.zt0, u = T > 0 ? std::clamp((s.t - p.zt0) / T, 0.0, 1.0) : 1.0;
    s.z = p.z0 + (p.z1 - p.z0) * blend(u);
    s.zdd = T > 0 ? (p.z1 - p.z0) * blend_dd(u) / (T * T) : 0.0;
    ref_[k] = s.zmp_ref;
    zs_[k] = s.z;
    zdds_[k] = s.zdd;
  }
}

void PatternGenerator::Build::set_initial() {
  if (from_) {
    pattern_.initial = from_->pattern->initial;
    pattern_.c_i_local = from_->pattern->c_i_local;
    return;
  }
  std::string why;
  double waist_guess = z_start_ - 0.1;
  Eigen::Vector3d offset_i = Eigen::Vector3d::Zero();
  for (int it = 0; it < 3; ++it) {  // the legs' bend moves the CoM a little: settle the waist
    pattern_.initial =
        g_.posture_at(waist_guess, plan_.left_start, plan_.right_start, upper_, &why);
    g_.state_.set_posture(pattern_.initial);
    offset_i = pattern_.initial.X_WB.linear().transpose() *
               (g_.state_.com() - pattern_.initial.X_WB.translation());
    waist_guess = z_start_ - offset_i.z();
  }
  pattern_.c_i_local = offset_i;
}

void PatternGenerator::Build::collect_segments() {
  for (const Phase& p : phases_) {
    if (p.step >= 0 && p.support == Support::kDouble) {
      for (const auto& [name, v] : plan_.steps[static_cast<std::size_t>(p.step)].upper_body)
        segments_.push_back({p.zt0, p.zt1, g_.model_.require_joint(name), v, 0, false});
    }
  }
  for (const UpperBodyMotion& m : plan_.motions) {
    for (const auto& [name, v] : m.joints)
      segments_.push_back(
          {m.start_s, m.start_s + m.duration_s, g_.model_.require_joint(name), v, 0, false});
  }
  std::stable_sort(segments_.begin(), segments_.end(),
                   [](const Segment& a, const Segment& b) { return a.t0 < b.t0; });
}

Eigen::VectorXd PatternGenerator::Build::upper_at_start() {
  for (Segment& g : segments_) g.started = false;
  // Only the upper-body entries are used.
  Eigen::VectorXd q_upper = s0_ ? s0_->q_upper : pattern_.initial.q;
  if (!s0_) return q_upper;
  for (Segment& g : segments_) {
    if (g.t0 >= s0_->t - 1e-12) continue;
    const double u = g.t1 > g.t0 ? (s0_->t - g.t0) / (g.t1 - g.t0) : 1.0;
    const double b = blend(u);
    g.started = true;
    g.from = b < 1 ? (q_upper[g.joint] - g.target * b) / (1 - b) : g.target;
  }
  return q_upper;
}

void PatternGenerator::Build::move_upper(double t, Eigen::VectorXd* q_upper) {
  for (Segment& g : segments_) {
    if (t < g.t0) continue;
    if (!g.started) {
      g.from = (*q_upper)[g.joint];
      g.started = true;
    }
    const double u = g.t1 > g.t0 ? (t - g.t0) / (g.t1 - g.t0) : 1.0;
    (*q_upper)[g.joint] = g.from + (g.target - g.from) * blend(u);
  }
}

void PatternGenerator::Build::update_upper_com(const Eigen::VectorXd& q_upper) {
  if (last_upper_.size() != 0 && (q_upper - last_upper_).cwiseAbs().maxCoeff() <= 1e-12) return;
  const Posture& initial = pattern_.initial;
  Posture with_upper = initial;
  for (int j = 0; j < g_.model_.num_joints(); ++j) {
    if (!is_leg_[static_cast<std::size_t>(j)]) with_upper.q[j] = q_upper[j];
  }
  g_.state_.set_posture(with_upper);
  c_err_local_ = initial.X_WB.linear().transpose() *
                     (g_.state_.com() - initial.X_WB.translation()) -
                 pattern_.c_i_local;
  if (camera_ >= 0)
    camera_above_waist_ =
        g_.state_.link_pose(camera_).translation().z() - initial.X_WB.translation().z();
  last_upper_ = q_upper;
}

void PatternGenerator::Build::build_postures() {
  Eigen::VectorXd q_upper = upper_at_start();
  last_upper_.resize(0);
  c_err_local_.setZero();
  camera_above_waist_ = 0;
  for (std::size_t k = 0; k < K_; ++k) {
    PatternSample& s = pattern_.samples[k];
    s.com_plan = com_used_[k];
    move_upper(s.t, &q_upper);
    update_upper_com(q_upper);
    pose_sample(&s, q_upper);
  }
}

void PatternGenerator::Build::pose_sample(PatternSample* s, const Eigen::VectorXd& q_upper) const {
  const double yaw_l = Eigen::AngleAxisd(s->X_WLsole.linear()).angle() *
                       Eigen::AngleAxisd(s->X_WLsole.linear()).axis().z();
  const double yaw_r = Eigen::AngleAxisd(s->X_WRsole.linear()).angle() *
                       Eigen::AngleAxisd(s->X_WRsole.linear()).axis().z();
  const double yaw = yaw_l + 0.5 * wrap(yaw_r - yaw_l);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Vector3d waist(s->com_plan.x[0], s->com_plan.y[0], s->z);
  waist -= R * pattern_.c_i_local;
  if (g_.options_.com_compensation) {
    const Eigen::Vector3d shift = R * Eigen::Vector3d(c_err_local_.x(), c_err_local_.y(), 0);
    waist -= shift;
    s->com_error = shift.head<2>();
  }
  Posture& P = s->posture;
  P.X_WB = Eigen::Isometry3d::Identity();
  P.X_WB.linear() = R;
  P.X_WB.translation() = waist;
  P.q = q_upper;
  s->q_upper = q_upper;
  if (plan_.view_control) {
    const double nod = 0.5 * (1 - std::cos(2 * M_PI * s->t / g_.options_.view_nod_period_s));
    g_.apply_view_control(&P.q, waist.z() + camera_above_waist_, nod);
  }
  std::array<double, 6> q;
  std::string w;
  for (const auto* leg : {&g_.left_, &g_.right_}) {
    const Eigen::Isometry3d& target = leg == &g_.left_ ? s->X_WLsole : s->X_WRsole;
    if (!solve_leg(*leg, g_.state_, P.X_WB, target, &q, &w)) {
      const std::string what =
          s->step >= 0 ? "step " + std::to_string(s->step) : std::string("standing");
      throw InputError("walk plan: " + what +
                       " at t = " + format_number(std::round(s->t * 1000) / 1000) +
                       " s: " + (leg == &g_.left_ ? "left" : "right") + " leg: " + w);
    }
    for (int i = 0; i < 6; ++i) P.q[leg->joints[static_cast<std::size_t>(i)]] = q[static_cast<std::size_t>(i)];
  }
}

void PatternGenerator::Build::correct_by_multibody() {
  for (int pass = 0; pass < (from_ ? 0 : g_.options_.multibody_passes); ++pass) {
    const MultibodyZmp mb = multibody_zmp(g_.model_, pattern_, g_.sole_);
    std::vector<Eigen::Vector2d> dref(K_);
    for (std::size_t k = 0; k < K_; ++k) dref[k] = ref_[k] - mb.zmp[k];
    const std::vector<CartState> dcom =
        run_preview_control(g_.options_.preview, dref, zs_, zdds_);
    for (std::size_t k = 0; k < K_; ++k) {
      com_used_[k].x += dcom[k].x - Eigen::Vector3d(dref[0].x(), 0, 0);
      com_used_[k].y += dcom[k].y - Eigen::Vector3d(dref[0].y(), 0, 0);
    }
    build_postures();
  }
}

void splice(Pattern* base, const Pattern& continuation) {
  if (continuation.first_index < base->first_index ||
      continuation.first_index > base->first_index + base->samples.size() ||
      std::abs(continuation.dt - base->dt) > 1e-12) {
    throw InputError("pattern splice: the continuation starts at sample " +
                     std::to_string(continuation.first_index) + ", outside the pattern's " +
                     std::to_string(base->first_index) + ".." +
                     std::to_string(base->first_index + base->samples.size()));
  }
  base->samples.resize(continuation.first_index - base->first_index);
  base->samples.insert(base->samples.end(), continuation.samples.begin(),
                       continuation.samples.end());
  base->zmp_error_max_m = std::max(base->zmp_error_max_m, continuation.zmp_error_max_m);
}

double support_margin(const std::vector<Eigen::Isometry3d>& soles, const SoleShape& sole,
                      const Eigen::Vector2d& p) {
  std::vector<Eigen::Vector2d> pts;
  for (const Eigen::Isometry3d& X : soles) {
    for (double x : {sole.x_min, sole.x_max}) {
      for (double y : {sole.y_min, sole.y_max})
        pts.push_back((X * Eigen::Vector3d(x, y, 0)).head<2>());
    }
  }
  if (pts.empty()) return -std::numeric_limits<double>::infinity();
  const std::vector<Eigen::Vector2d> h = convex_hull(pts);
  double margin = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < h.size(); ++i) {
    const Eigen::Vector2d a = h[i], b = h[(i + 1) % h.size()];
    const Eigen::Vector2d e = (b - a).normalized();
    const Eigen::Vector2d inward(-e.y(),
                                 e.x());  // counter-clockwise hull: the inside is on the left
    margin = std::min(margin, inward.dot(p - a));
  }
  return margin;
}

double support_margin(const PatternSample& s, const SoleShape& sole, const Eigen::Vector2d& p) {
  std::vector<Eigen::Isometry3d> soles;
  if (s.support != Support::kRight) soles.push_back(s.X_WLsole);
  if (s.support != Support::kLeft) soles.push_back(s.X_WRsole);
  return support_margin(soles, sole, p);
}

MultibodyZmp multibody_zmp(const RobotModel& model, const Pattern& pattern, const SoleShape& sole) {
  RobotState state(model);
  const std::vector<PatternSample>& s = pattern.samples;
  const double dt = pattern.dt;
  MultibodyZmp out;
  out.zmp.resize(s.size(), Eigen::Vector2d::Zero());
  out.margin.resize(s.size(), 0);
  out.min_margin_m = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < s.size(); ++k) {
    const std::size_t a = k > 0 ? k - 1 : 0, c = std::min(k + 1, s.size() - 1);
    const Posture& p0 = s[a].posture;
    const Posture& p1 = s[k].posture;
    const Posture& p2 = s[c].posture;
    PostureRates r;
    if (a == k || c == k) {  // the ends: at rest
      r.qd = r.qdd = Eigen::VectorXd::Zero(p1.q.size());
    } else {
      r.qd = (p2.q - p0.q) / (2 * dt);
      r.qdd = (p2.q - 2 * p1.q + p0.q) / (dt * dt);
      r.v_WB = (p2.X_WB.translation() - p0.X_WB.translation()) / (2 * dt);
      r.vd_WB =
          (p2.X_WB.translation() - 2 * p1.X_WB.translation() + p0.X_WB.translation()) / (dt * dt);
      const Eigen::Vector3d w_plus =
          log_rotation(p2.X_WB.linear() * p1.X_WB.linear().transpose()) / dt;
      const Eigen::Vector3d w_minus =
          log_rotation(p1.X_WB.linear() * p0.X_WB.linear().transpose()) / dt;
      r.w_WB = 0.5 * (w_plus + w_minus);
      r.wd_WB = (w_plus - w_minus) / dt;
    }
    Eigen::Vector3d moment, force;
    state.required_wrench(p1, r, &moment, &force);
    out.zmp[k] = zmp_of_wrench(moment, force);
    out.margin[k] = support_margin(s[k], sole, out.zmp[k]);
    out.error_max_m = std::max(out.error_max_m, (out.zmp[k] - s[k].zmp_ref).norm());
    out.min_margin_m = std::min(out.min_margin_m, out.margin[k]);
  }
  return out;
}

}  // namespace gridwalk::loco
