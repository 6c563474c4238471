#include "gridwalk/loco/step_planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/silhouette.hpp"

namespace gridwalk::loco {
namespace {

std::string mm(double v) { return format_number(std::round(v * 1000) / 1000); }

// The silhouettes are the collision geometry's: all of it, or the robot is not planned for; and
// the joints the postures move.
void require_robot_parts(const RobotModel& model, const PlannerOptions& o) {
  if (!model.missing_collision_geometry().empty()) {
    std::string list;
    for (const std::string& m : model.missing_collision_geometry())
      list += (list.empty() ? "" : "; ") + m;
    throw InputError("robot " + model.source() +
                     ": collision geometry the planner needs cannot be read: " + list);
  }
  if (model.collision_boxes().empty())
    throw InputError("robot " + model.source() +
                     ": no collision geometry (the planner fits its silhouette to the free space)");
  model.require_joint(o.chest_pitch_joint);
  model.require_joint(o.chest_yaw_joint);
  for (const auto& kv : o.folded_arms) model.require_joint(kv.first);
}

// The head as walked: (nod, gaze) without view control (nod -1), and with it at the nod's
// extremes (0, 1), looking along the path and, where the view control may turn the head, turned
// either way.
using View = std::pair<double, double>;
std::vector<View> walked_views(const PatternGenerator& generator) {
  const double gaze_max = generator.options().view_gaze_max_rad;
  const int neck_yaw = generator.model().joint_index(generator.options().neck_yaw_joint);
  std::vector<View> views = {{-1.0, 0.0}, {0.0, 0.0}, {1.0, 0.0}};
  if (gaze_max > 0 && neck_yaw >= 0) {
    // The turn's extremes and half-way (a head corner reaches furthest at its own angle: between
    // samples 0.15 rad apart it reaches at most 1 - cos(0.075) = 0.3 % of its radius further).
    for (const double nod : {0.0, 1.0})
      for (const double gaze : {-gaze_max, -0.5 * gaze_max, 0.5 * gaze_max, gaze_max})
        views.emplace_back(nod, gaze);
  }
  return views;
}

// Level (d, n)'s posture: the waist down and the trunk forward by the duck level, the trunk
// twisted and the arms folded by the narrow level; its step length and sway gain.
void set_level(PostureLevel* p, int d, int n, const PatternGenerator& generator,
               const PlannerOptions& o, double z_std, double waist_drop) {
  const int L = o.levels;
  const double a = static_cast<double>(d) / L, b = static_cast<double>(n) / L;
  const std::map<std::string, double>& standard = generator.standard_upper();
  p->duck = d;
  p->narrow = n;
  p->waist_height = z_std - a * waist_drop;
  p->upper[o.chest_pitch_joint] = a * o.lowest_chest_pitch_rad;
  p->upper[o.chest_yaw_joint] = b * o.narrow_twist_rad;
  for (const auto& [name, folded] : o.folded_arms) {
    const auto it = standard.find(name);
    const double from = it == standard.end() ? 0.0 : it->second;
    p->upper[name] = from + b * (folded - from);
  }
  p->step_length = o.step_length_m + a * (o.low_step_length_m - o.step_length_m);
  constexpr double kGravity = 9.81;
  const double omega = std::sqrt(kGravity / p->waist_height);
  const double T = o.single_support_s + o.double_support_s;
  p->sway_gain = 1.0 - 1.0 / std::cosh(0.5 * omega * T);
}

// The height the steps ask for (PostureLevel::walk_height): the pattern places the waist by the
// standard posture's mass-point offset, so ducked, with the legs' mass raised by the knees' bend,
// it walks higher than the balanced posture by the walked rise; asked for z_c less the rise, it
// walks the silhouette, where the legs reach that with the soles staggered either way (half the
// longest step apart, as a higher level's steps may leave them) and the body swayed along the
// path over them as steps in place sway it; else less of the rise, by quarters.
void set_walk_height(PostureLevel* p, const PatternGenerator& generator, double longest_step) {
  const double rise =
      generator.walked_posture(p->waist_height, p->upper).X_WB.translation().z() -
      generator.balanced_posture(p->waist_height, p->upper).X_WB.translation().z();
  p->walk_height = p->waist_height;
  if (!(rise > 0)) return;
  // The sway with half as much again: the pattern's corrections move the waist a little further.
  const double along = 1.5 * p->sway_gain * 0.5 * p->step_length;
  for (const double share : {1.0, 0.75, 0.5, 0.25}) {
    const double ask = p->waist_height - share * rise;
    try {
      const Posture walked = generator.walked_posture(ask, p->upper);
      for (const double ahead : {0.5 * longest_step, -0.5 * longest_step})
        for (const double sway : {0.0, along, -along})
          generator.staggered_posture(walked, ahead, sway);
      p->walk_height = ask;
      return;
    } catch (const InputError&) {
      // out of the legs' reach: less
    }
  }
}

// The posture's box (height, extents) as walked: the neck where view control turns it, over
// the head's nod (its extremes), and as the posture has it (the view control's camera height,
// and so its neck, follow the waist as walked: the union covers the head between them); the
// legs with the soles side by side and half a step apart along the path either way, as a step
// leaves them (a plan's last steps and steps in place keep them so: the leading shin is
// further on than side by side; stepping in place, the body also sways along the path toward
// the support sole, which this leaves out: TheSilhouettesCoverTheLeadingSoleAsAStepLeavesIt);
// with bin > 0, the highest top per bin along the path in *bins.
void measure_level(PostureLevel* p, const PatternGenerator& generator,
                   const std::vector<View>& views, double bin, RobotState* state,
                   std::map<int, double>* bins) {
  const int neck_yaw = generator.model().joint_index(generator.options().neck_yaw_joint);
  const Posture balanced = generator.balanced_posture(p->waist_height, p->upper);
  p->height = p->left = p->front = -std::numeric_limits<double>::infinity();
  p->right = p->back = std::numeric_limits<double>::infinity();
  std::vector<Posture> postures;
  for (const auto& [nod, gaze] : views) {
    Posture posture = balanced;
    if (neck_yaw >= 0 && gaze != 0) posture.q[neck_yaw] = gaze;
    if (nod >= 0) generator.apply_view_control(&posture, nod);
    postures.push_back(posture);
  }
  for (const double ahead : {0.5 * p->step_length, -0.5 * p->step_length})
    postures.push_back(generator.staggered_posture(balanced, ahead));
  for (const Posture& posture : postures) {
    state->set_posture(posture);
    const Silhouette s = silhouette(*state, 0.0);
    const Eigen::Vector3d& at = posture.X_WB.translation();
    p->height = std::max(p->height, s.height);
    p->left = std::max(p->left, s.left + at.y());
    p->right = std::min(p->right, s.right + at.y());
    p->front = std::max(p->front, s.front + at.x());
    p->back = std::min(p->back, s.back + at.x());
    if (bin > 0) {
      for (const auto& [k, top] : height_bins(*state, 0.0, bin)) {
        auto [it, added] = bins->emplace(k, top);
        if (!added) it->second = std::max(it->second, top);
      }
    }
  }
  p->width = p->left - p->right;
}

// The profile: the bins within the box along the path, neighbours as one part while the part's
// lowest and highest bins are within the merge tolerance (at the highest).
void set_profile(PostureLevel* p, const std::map<int, double>& bins, double bin, double merge) {
  double part_low = 0;
  for (const auto& [k, top] : bins) {
    const double b0 = std::max(k * bin, p->back), b1 = std::min((k + 1) * bin, p->front);
    if (!(b1 > b0)) continue;
    if (!p->profile.empty() && std::abs(p->profile.back().front - b0) < 1e-12 &&
        std::max(p->profile.back().height, top) - std::min(part_low, top) <= merge) {
      p->profile.back().front = b1;
      p->profile.back().height = std::max(p->profile.back().height, top);
      part_low = std::min(part_low, top);
    } else {
      p->profile.push_back({b0, b1, top});
      part_low = top;
    }
  }
}

}  // namespace

void PlannerOptions::validate() const {
  FieldErrors e;
  auto positive = [&](const char* name, double v) {
    if (!(v > 0) || !std::isfinite(v)) e.add(name, format_number(v), "> 0");
  };
  auto non_negative = [&](const char* name, double v) {
    if (!(v >= 0) || !std::isfinite(v)) e.add(name, format_number(v), ">= 0");
  };
  positive("planning-length", planning_length_m);
  non_negative("clearance", clearance_m);
  non_negative("recovery-clearance", recovery_clearance_m);
  non_negative("lateral-sway", lateral_sway_m);
  positive("step-length", step_length_m);
  positive("low-step-length", low_step_length_m);
  positive("foot-spacing", foot_spacing_m);
  positive("single-support", single_support_s);
  non_negative("double-support", double_support_s);
  non_negative("lowest-waist-drop", lowest_waist_drop_m);
  if (!(knee_effort_share > 0 && knee_effort_share <= 1))
    e.add("knee-effort-share", format_number(knee_effort_share), "in (0, 1]");
  non_negative("max-step-out", max_step_out_m);
  non_negative("min-foot-gap", min_foot_gap_m);
  if (!(lateral_reach_fraction > 0 && lateral_reach_fraction <= 1))
    e.add("lateral-reach-fraction", format_number(lateral_reach_fraction), "in (0, 1]");
  positive("rise-rate", rise_rate);
  non_negative("safe-distance", safe_distance_m);
  non_negative("observe-distance", observe_distance_m);
  non_negative("observe-window", observe_window_m);
  if (std::isnan(goal_x_m)) e.add("goal x", format_number(goal_x_m), "a number");
  if (!std::isfinite(goal_y_m)) e.add("goal y", format_number(goal_y_m), "a finite number");
  positive("goal-tolerance", goal_tolerance_m);
  positive("goal-lateral-tolerance", goal_lateral_tolerance_m);
  positive("path-station", path_station_m);
  if (!(profile_bin_m == 0 || (profile_bin_m >= 0.005 && profile_bin_m <= 1.0)))
    e.add("profile-bin (--silhouette-bin)", format_number(profile_bin_m),
          "0 (boxes only) or 0.005 to 1 m");
  non_negative("profile-merge", profile_merge_m);
  positive("lookahead", lookahead_m);
  positive("max-path-slope", max_path_slope);
  non_negative("deviation-weight", deviation_weight);
  non_negative("turn-weight", turn_weight);
  non_negative("posture-weight", posture_weight);
  non_negative("margin-weight", margin_weight);
  positive("preferred-slack", preferred_slack_m);
  non_negative("sidestep-weight", sidestep_weight);
  if (!(path_slope_columns >= 1 && path_slope_columns <= kMaxPathSlopeColumns))
    e.add("path-slope-columns", std::to_string(path_slope_columns),
          "1 to " + std::to_string(kMaxPathSlopeColumns));
  if (lateral_fractions.empty()) e.add("lateral-fractions", "[]", "at least one fraction");
  for (double f : lateral_fractions)
    if (!(f >= 0 && f <= 1)) e.add("lateral-fractions", format_number(f), "fractions in [0, 1]");
  positive("straight-tolerance", straight_tolerance_m);
  if (relax_levels < 0 || relax_levels > levels)
    e.add("relax-levels", std::to_string(relax_levels), "0 to levels");
  if (max_in_place_steps < 1)
    e.add("max-in-place-steps", std::to_string(max_in_place_steps), ">= 1");
  if (!(levels >= 1 && levels <= 100)) e.add("levels", std::to_string(levels), "1 to 100");
  if (!(space.ceiling_m > space.floor_clearance_m))
    e.add("ceiling", format_number(space.ceiling_m), "above the floor clearance");
  e.throw_if_any("bad step planner options");
}

StepPlanner::StepPlanner(const PatternGenerator& generator, const PlannerOptions& options)
    : options_(options) {
  options_.validate();
  require_robot_parts(generator.model(), options_);
  const double z_std = generator.standard_waist_height();
  limit_waist_drop(generator, z_std);
  const int L = options_.levels;
  table_.resize(static_cast<std::size_t>((L + 1) * (L + 1)));
  front_ = -std::numeric_limits<double>::infinity();
  back_ = std::numeric_limits<double>::infinity();
  RobotState state(generator.model());
  const std::vector<View> views = walked_views(generator);
  std::vector<std::map<int, double>> bins(table_.size());  // per posture, over the nods
  for (int d = 0; d <= L; ++d) {
    for (int n = 0; n <= L; ++n) {
      const std::size_t i = static_cast<std::size_t>(d * (L + 1) + n);
      PostureLevel& p = table_[i];
      set_level(&p, d, n, generator, options_, z_std, waist_drop_);
      measure_level(&p, generator, views, options_.profile_bin_m, &state, &bins[i]);
      set_walk_height(&p, generator, options_.step_length_m);
      set_profile(&p, bins[i], options_.profile_bin_m, options_.profile_merge_m);
      front_ = std::max(front_, p.front);
      back_ = std::min(back_, p.back);
    }
  }
  find_core(bins);
  lateral_reach_ =
      std::min(generator.lateral_reach(z_std), generator.lateral_reach(z_std - waist_drop_));
  const SoleShape& sole = generator.sole();
  min_spacing_ = sole.y_max - sole.y_min + options_.min_foot_gap_m;
  max_spacing_ =
      options_.foot_spacing_m +
      std::min(options_.max_step_out_m, options_.lateral_reach_fraction * lateral_reach_);
  if (min_spacing_ > options_.foot_spacing_m + 1e-9)
    throw InputError("step planner: foot-spacing " + format_number(options_.foot_spacing_m) +
                     " m is closer than the soles' width plus min-foot-gap (" +
                     format_number(min_spacing_) + " m)");
  max_lateral_step_ = 0.5 * (max_spacing_ - min_spacing_);
  min_margin_ = std::numeric_limits<double>::infinity();
  for (const PostureLevel& p : table_)
    min_margin_ = std::min(min_margin_, lateral_margin(p, 0.5 * min_spacing_));
}

void StepPlanner::find_core(const std::vector<std::map<int, double>>& bins) {
  const double bin = options_.profile_bin_m;
  h_min_ = std::numeric_limits<double>::infinity();
  w_min_ = h_min_;
  core_left_ = core_front_ = h_min_;
  core_right_ = core_back_ = -h_min_;
  for (const PostureLevel& p : table_) {
    h_min_ = std::min(h_min_, p.height);
    w_min_ = std::min(w_min_, p.width);
    core_left_ = std::min(core_left_, p.left);
    core_right_ = std::max(core_right_, p.right);
    core_front_ = std::min(core_front_, p.front);
    core_back_ = std::max(core_back_, p.back);
  }
  if (bin > 0 && core_back_ < core_front_) {
    // Each bin over the core: the lowest any posture is there (each covers the core).
    for (int k = static_cast<int>(std::floor(core_back_ / bin));
         k <= static_cast<int>(std::floor(core_front_ / bin)); ++k) {
      double h = std::numeric_limits<double>::infinity();
      for (const std::map<int, double>& b : bins) {
        const auto it = b.find(k);
        h = std::min(h, it == b.end() ? 0.0 : it->second);
      }
      const double b0 = std::max(k * bin, core_back_), b1 = std::min((k + 1) * bin, core_front_);
      if (h > 0 && b1 > b0) core_profile_.push_back({b0, b1, h});
    }
    std::sort(core_profile_.begin(), core_profile_.end(),
              [](const HeightSegment& a, const HeightSegment& b) { return a.height > b.height; });
  } else if (bin <= 0) {
    core_profile_.push_back({core_back_, core_front_, h_min_});
  }  // (with profiles and no core along the path: no quick reject)
}

void StepPlanner::limit_waist_drop(const PatternGenerator& generator, double z_std) {
  const RobotModel& model = generator.model();
  RobotState state(model);
  const PlannerOptions& o = options_;
  // The larger share of its effort limit a knee needs standing still on its leg, the mass point
  // `drop` below the standard one and the trunk bent as the lowest posture has it: the ground's
  // push, the robot's weight straight below its CoM, about the knee's axis (the shank's and
  // foot's own weight, a few per cent, left out); and that knee.
  const auto knee_load = [&](double drop, std::string* knee) {
    std::map<std::string, double> upper = {{o.chest_pitch_joint, o.lowest_chest_pitch_rad}};
    state.set_posture(generator.balanced_posture(z_std - drop, upper));
    const Eigen::Vector3d c = state.com();
    double worst = 0;
    for (const LegGeometry* leg : {&generator.left_leg(), &generator.right_leg()}) {
      const JointInfo& j = model.joints()[static_cast<std::size_t>(leg->joints[3])];
      if (!(j.effort > 0)) continue;
      const Eigen::Isometry3d X = state.link_pose(model.require_link(j.child_link));
      const Eigen::Vector3d k = X.translation();
      const Eigen::Vector3d F(0, 0, model.mass() * 9.81);
      const double tau = (Eigen::Vector3d(c.x(), k.y(), 0) - k).cross(F).dot(X.linear() * j.axis);
      const double share = std::abs(tau) / j.effort;
      if (share > worst) {
        worst = share;
        if (knee) *knee = j.name + " " + format_number(j.effort) + " N m";
      }
    }
    return worst;
  };
  waist_drop_ = o.lowest_waist_drop_m;
  std::string knee;
  if (knee_load(waist_drop_, &knee) <= o.knee_effort_share) {
    lowest_limit_ = "the configured lowest: the mass point " + mm(o.lowest_waist_drop_m) +
                    " m down, the trunk " + mm(o.lowest_chest_pitch_rad) + " rad forward";
    return;
  }
  double lo = 0, hi = waist_drop_;  // the load grows as the waist goes down
  if (knee_load(lo, nullptr) > o.knee_effort_share) {
    hi = 0;
  } else {
    while (hi - lo > 1e-3) {
      const double mid = 0.5 * (lo + hi);
      (knee_load(mid, nullptr) <= o.knee_effort_share ? lo : hi) = mid;
    }
  }
  waist_drop_ = lo;
  lowest_limit_ = "the knees' effort limit (" + knee + ", at most " +
                  mm(o.knee_effort_share * 100) + " % of it standing on one leg) keeps the mass " +
                  "point at " + mm(z_std - lo) + " m or higher: the lowest posture drops it " +
                  mm(lo) + " m, not the configured " + mm(o.lowest_waist_drop_m) + " m";
}

double StepPlanner::lateral_margin(const PostureLevel& p, double support_offset) const {
  const double d = support_offset > 0 ? support_offset : 0.5 * options_.foot_spacing_m;
  return options_.clearance_m + options_.lateral_sway_m + p.sway_gain * d;
}

const PostureLevel& StepPlanner::level(int duck, int narrow) const {
  const int L = options_.levels;
  duck = std::clamp(duck, 0, L);
  narrow = std::clamp(narrow, 0, L);
  return table_[static_cast<std::size_t>(duck * (L + 1) + narrow)];
}

double LateralPath::y_at(double x) const {
  if (stations.empty()) return 0.0;
  if (x <= stations.front().x) return stations.front().y;
  for (std::size_t k = 1; k < stations.size(); ++k) {
    if (x <= stations[k].x) {
      const PathStation &a = stations[k - 1], &b = stations[k];
      const double t = b.x > a.x ? (x - a.x) / (b.x - a.x) : 1.0;
      return a.y + t * (b.y - a.y);
    }
  }
  return stations.back().y;
}

const ColumnEnvelope& StepPlanner::covered(const SliceProfile& profile, const PostureLevel& p,
                                           double x0, double x1) const {
  return profile.envelope_over(x0 + p.back - options_.clearance_m,
                               x1 + p.front + options_.clearance_m);
}

std::pair<double, double> StepPlanner::band(const PostureLevel& p, double y0, double y1,
                                            double support_offset) const {
  const double margin = lateral_margin(p, support_offset);
  return {y0 + p.right - margin, y1 + p.left + margin};
}

StepPlanner::Room StepPlanner::room(const SliceProfile& profile, const PostureLevel& p, double x0,
                                    double x1, double b_right, double b_left) const {
  const double c = options_.clearance_m;
  Room r;
  {
    const ColumnEnvelope& e = covered(profile, p, x0, x1);
    r.free_height = e.lowest(b_right, b_left);
    if (p.profile.empty() || r.free_height >= p.height + c) {
      std::tie(r.left, r.right) = e.run(b_right, b_left, p.height + c);
      return r;
    }
  }
  double headroom = std::numeric_limits<double>::infinity();
  r.left = std::numeric_limits<double>::infinity();
  r.right = -r.left;
  for (const HeightSegment& s : p.profile) {
    const ColumnEnvelope& e = profile.envelope_over(x0 + s.back - c, x1 + s.front + c);
    headroom = std::min(headroom, e.lowest(b_right, b_left) - s.height);
    const auto [left, right] = e.run(b_right, b_left, s.height + c);
    r.left = std::min(r.left, left);
    r.right = std::max(r.right, right);
  }
  r.free_height = std::max(0.0, p.height + headroom);
  if (!(r.left > r.right)) r.left = r.right = 0.5 * (b_right + b_left);
  return r;
}

bool StepPlanner::fits_under(const ColumnEnvelope& e, double y, int duck, int narrow) const {
  return fits_under(e, y, y, duck, narrow);
}

bool StepPlanner::fits_under(const ColumnEnvelope& e, double y_right, double y_left, int duck,
                             int narrow, double support_offset) const {
  const PostureLevel& p = level(duck, narrow);
  const auto [right, left] = band(p, y_right, y_left, support_offset);
  return e.lowest(right, left) >= p.height + options_.clearance_m;
}

bool StepPlanner::fits(const SliceProfile& profile, double x, double y, int duck,
                       int narrow) const {
  return fits(profile, x, y, duck, narrow, Eigen::Vector2d(x, y));
}

bool StepPlanner::fits(const SliceProfile& profile, double x, double y, int duck, int narrow,
                       const Eigen::Vector2d& from, double support_offset) const {
  return fits_as(profile, x, y, duck, narrow, from, support_offset, true);
}

bool StepPlanner::fits_as(const SliceProfile& profile, double x, double y, int duck, int narrow,
                          const Eigen::Vector2d& from, double support_offset,
                          bool with_profile) const {
  const PostureLevel& p = level(duck, narrow);
  const double x0 = std::min(x, from.x()), x1 = std::max(x, from.x());
  const double y0 = std::min(y, from.y()), y1 = std::max(y, from.y());
  if (fits_under(covered(profile, p, x0, x1), y0, y1, duck, narrow, support_offset)) return true;
  if (!with_profile || p.profile.empty()) return false;
  const auto [b_right, b_left] = band(p, y0, y1, support_offset);
  const double c = options_.clearance_m;
  for (const HeightSegment& s : p.profile)
    if (profile.envelope_over(x0 + s.back - c, x1 + s.front + c).lowest(b_right, b_left) <
        s.height + c)
      return false;
  return true;
}

PostureFit StepPlanner::fit(const SliceProfile& profile, double x, double y, int min_duck,
                            int min_narrow) const {
  return fit(profile, x, y, min_duck, min_narrow, Eigen::Vector2d(x, y));
}

PostureFit StepPlanner::fit(const SliceProfile& profile, double x, double y, int min_duck,
                            int min_narrow, const Eigen::Vector2d& from,
                            double support_offset) const {
  const PlannerOptions& o = options_;
  const int L = o.levels;
  const double margin = min_margin_;
  const double x0 = std::min(x, from.x()), x1 = std::max(x, from.x());
  const double y0 = std::min(y, from.y()), y1 = std::max(y, from.y());
  PostureFit f;
  // Every posture covers the core (its band across, its slices along): none fits where even the
  // lowest is too high there.
  if (core_right_ - margin <= core_left_ + margin && core_back_ <= core_front_) {
    for (const HeightSegment& s : core_profile_)
      if (profile.envelope_over(x + s.back - o.clearance_m, x + s.front + o.clearance_m)
              .lowest(y + core_right_ - margin, y + core_left_ + margin) < s.height + o.clearance_m)
        return f;
  }
  // The height first (the highest level at which some width fits), then the widest width there:
  // by the boxes; where none fits, by the profiles along the path.
  int d = L + 1, n = L + 1;
  for (const bool with_profile : {false, true}) {
    if (with_profile && o.profile_bin_m <= 0) break;
    for (d = std::clamp(min_duck, 0, L); d <= L; ++d) {
      for (n = std::clamp(min_narrow, 0, L);
           n <= L && !fits_as(profile, x, y, d, n, from, support_offset, with_profile); ++n) {
      }
      if (n <= L) break;
    }
    if (d <= L) break;
  }
  if (d > L) return f;
  const PostureLevel& p = level(d, n);
  const auto [b_right, b_left] = band(p, y0, y1, support_offset);
  const Room r = room(profile, p, x0, x1, b_right, b_left);
  f.fits = true;
  f.duck = d;
  f.narrow = n;
  f.free_height = r.free_height;
  f.left = r.left;
  f.right = r.right;
  f.slack = std::min(r.left - b_left, b_right - r.right);
  return f;
}

void StepPlanner::find_block(const SliceProfile& profile, double x_from, double x_to,
                             LateralPath* path) const {
  // The first slice from x_from where nothing stands anywhere across; if every slice alone has
  // room somewhere, x_to's (the first the path cannot reach).
  const int L = options_.levels;
  path->blocked = true;
  const int i_from = profile.slice_after(x_from);
  const int i_to = std::max(i_from, profile.slice_after(x_to));
  // Whether some posture stands somewhere across slice i alone.
  auto room_in = [&](int i) {
    const ColumnEnvelope& e = profile.envelope(i, i);
    for (int j = 0; j < e.columns(); ++j)
      for (int dd = 0; dd <= L; ++dd)
        for (int nn = 0; nn <= L; ++nn)
          if (fits_under(e, e.y(j), dd, nn)) return true;
    return false;
  };
  int i_block = i_to;
  for (int i = i_from; i <= i_to && i_block == i_to; ++i)
    if (!room_in(i)) i_block = i;
  const ColumnEnvelope& e = profile.envelope(i_block, i_block);
  path->block_has_room = i_block == i_to && room_in(i_block);
  path->block_x = profile.x(i_block);
  path->block_free_height = e.highest();
  path->block_free_width = 0;
  for (const auto& [left, right] : e.runs(h_min_ + options_.clearance_m))
    path->block_free_width = std::max(path->block_free_width, left - right);
}

StepPlanner::ClosestFit StepPlanner::closest_fit(const SliceProfile& profile,
                                                 const LateralPath& path) const {
  const PlannerOptions& o = options_;
  const int L = o.levels;
  const double c = o.clearance_m, X = path.block_x;
  ClosestFit best;
  best.gap = std::numeric_limits<double>::infinity();
  const int i_block = profile.slice_after(X);
  for (int d = 0; d <= L; ++d) {
    int n_best = 0;
    for (int n = 1; n <= L; ++n)
      if (level(d, n).width + 2 * lateral_margin(level(d, n)) <
          level(d, n_best).width + 2 * lateral_margin(level(d, n_best)))
        n_best = n;
    const PostureLevel& p = level(d, n_best);
    ClosestFit k;
    k.d = d;
    k.n = n_best;
    k.need = p.width + 2 * lateral_margin(p);
    k.x0 = path.block_has_room ? X + p.back - c : profile.x(i_block);
    k.x1 = path.block_has_room ? X + p.front + c : profile.x(i_block);
    const ColumnEnvelope& e =
        path.block_has_room ? covered(profile, p, X, X) : profile.envelope(i_block, i_block);
    for (const auto& [left, right] : e.runs(p.height + c)) {
      if (left - right > k.have) {
        k.have = left - right;
        k.left = left;
        k.right = right;
      }
    }
    k.gap = k.need - k.have;
    if (k.gap < best.gap - 1e-9) best = k;
  }
  return best;
}

std::string StepPlanner::blocked_reason(const SliceProfile& profile, const FreeSpaceGrid& space,
                                        const LateralPath& path) const {
  const PlannerOptions& o = options_;
  const double c = o.clearance_m, X = path.block_x;
  ClosestFit best = closest_fit(profile, path);
  std::string out = "no posture passes at x = " + mm(X) + " m: ";
  const PostureLevel& p = level(best.d, best.n);
  const double top = p.height + c;
  const std::string along =
      path.block_has_room ? " over its length along the path (x " + mm(best.x0) + " to " +
                                mm(best.x1) + " m)"
                          : "";
  // A posture stands there over its length: what fails is the way to it from the last place the
  // path reaches (the steps sweep the space between).
  const bool reachable_only = path.block_has_room && best.gap <= 0 && !path.stations.empty();
  if (reachable_only) {
    PathStation last = path.stations.front();  // the last place the path reaches before it
    for (const PathStation& st : path.stations)
      if (st.x < X - 1e-9) last = st;
    const double mid = 0.5 * (best.left + best.right);
    out += "a posture stands there (levels " + std::to_string(best.d) + "/" +
           std::to_string(best.n) + ", " + mm(p.height) + " m high, needing " + mm(best.need) +
           " m across) in the free run y " + mm(best.right) + " to " + mm(best.left) +
           " m, but the path cannot get there from the last place it reaches (x " + mm(last.x) +
           " m, y " + mm(last.y) + " m): the way across to y " + mm(mid) +
           " m, at most " + mm(max_lateral_step_ / o.step_length_m) +
           " m across a metre walked, is not free";
    best.x0 = last.x + p.back - c;
    best.x1 = X + p.front + c;
    best.left = std::max(mid, last.y) + 0.5 * best.need;
    best.right = std::min(mid, last.y) - 0.5 * best.need;
  } else if (best.have <= 0) {
    out += "nothing there is free from the floor clearance (" + mm(o.space.floor_clearance_m) +
           " m) up to the lowest posture's top and clearance (" + mm(h_min_ + c) + " m)" + along +
           "; the highest free space across is " + mm(path.block_free_height) + " m";
  } else {
    out += "the posture that comes closest (levels " + std::to_string(best.d) + "/" +
           std::to_string(best.n) + ", " + mm(p.height) + " m high, " + mm(p.width) +
           " m wide) needs " + mm(best.need) + " m across (" + mm(lateral_margin(p)) +
           " m of clearance and sway a side) free up to " + mm(top) + " m" + along +
           "; the widest run free up to there is " + mm(best.have) + " m (y " + mm(best.right) +
           " to " + mm(best.left) + " m)";
  }
  // What the cells it needs, centred on that run, are.
  if (!space.evidence.empty()) {
    const double mid = best.have > 0 ? 0.5 * (best.left + best.right) : path.y_at(X);
    const double half = reachable_only ? 0.5 * (best.left - best.right) : 0.5 * best.need;
    out += evidence_words(space, best, mid, half, top, reachable_only);
  }
  out += "; the lowest posture is " + mm(h_min_) + " m high (" + lowest_limit_ + ")";
  return out;
}

std::string StepPlanner::evidence_words(const FreeSpaceGrid& space, const ClosestFit& best,
                                        double mid, double half, double top,
                                        bool on_the_way) const {
  const double r = space.resolution;
  int counts[4] = {0, 0, 0, 0};
  const double y_lo = std::max(mid - half, space.origin.y() - 0.5 * r),
               y_hi = std::min(mid + half,
                               space.origin.y() + (space.size.y() - 0.5) * r);  // in the grid
  for (double x = best.x0; x <= best.x1 + 1e-9; x += r)
    for (double y = y_lo; y <= y_hi + 1e-9; y += r)
      for (double z = options_.space.floor_clearance_m + 0.5 * r; z <= top; z += r)
        ++counts[static_cast<int>(space.evidence_at(Eigen::Vector3d(x, y, z)))];
  const int blocked = counts[1] + counts[2] + counts[3];
  if (blocked == 0) return "";
  std::string out =
      std::string(on_the_way ? "; of the cells on the way, " : "; of the cells it needs there, ") +
      std::to_string(blocked) + " are not free: " + std::to_string(counts[1]) +
      " seen occupied, " + std::to_string(counts[2]) + " hidden behind surfaces, " +
      std::to_string(counts[3]) + " never seen";
  if (counts[3] + counts[2] > counts[1]) out += std::string(" (") + kNotSeenFreeWords + ")";
  return out;
}

std::string StepPlanner::advance_reason(const SliceProfile& profile, const FreeSpaceGrid& space,
                                        double x, double y, int d, int n, double support_offset,
                                        double x_next, double y_path, double y_reach,
                                        int d_next) const {
  const PlannerOptions& o = options_;
  const double c = o.clearance_m;
  std::string out = "no step advances from x = " + mm(x) + " m, y " + mm(y) +
                    " m (levels " + std::to_string(d) + "/" + std::to_string(n) +
                    "): half a step on, at x = " + mm(x_next) + " m (the path at y " + mm(y_path) +
                    " m, a step reaching y " + mm(y_reach) + " m), ";
  const Eigen::Vector2d from(x, y);
  const PostureFit any = fit(profile, x_next, y_reach, 0, 0, from, support_offset);
  if (!any.fits) {
    LateralPath at;
    at.block_x = x_next;
    at.block_has_room = true;
    ClosestFit best = closest_fit(profile, at);
    const PostureLevel& p = level(best.d, best.n);
    const double top = p.height + c;
    if (best.gap <= 0) {
      out += "a posture stands (levels " + std::to_string(best.d) + "/" + std::to_string(best.n) +
             ", " + mm(p.height) + " m high, needing " + mm(best.need) + " m across) only in the " +
             "free run y " + mm(best.right) + " to " + mm(best.left) + " m, where a step does " +
             "not reach (at most " + mm(max_lateral_step_) + " m across a step); where it " +
             "reaches, with the support sole " + mm(support_offset) + " m aside, each needs " +
             mm(lateral_margin(p, support_offset)) + " m of clearance and sway a side";
    } else {
      out += "the posture that comes closest (levels " + std::to_string(best.d) + "/" +
             std::to_string(best.n) + ", " + mm(p.height) + " m high, " + mm(p.width) +
             " m wide) needs " + mm(best.need) + " m across (" + mm(lateral_margin(p)) +
             " m of clearance and sway a side) free up to " + mm(top) +
             " m over its length along the path (x " + mm(best.x0) + " to " + mm(best.x1) +
             " m); the widest run free up to there is " + mm(best.have) + " m (y " +
             mm(best.right) + " to " + mm(best.left) + " m)";
      if (!space.evidence.empty() && best.have > 0)
        out += evidence_words(space, best, 0.5 * (best.left + best.right), 0.5 * best.need, top,
                              false);
    }
    return out;
  }
  const PostureLevel& p = level(any.duck, any.narrow);
  out += "levels " + std::to_string(any.duck) + "/" + std::to_string(any.narrow) + " (" +
         mm(p.height) + " m high, " + mm(p.width) + " m wide) stand, with " + mm(any.slack) +
         " m to spare across";
  if (any.duck < d_next - o.relax_levels) {
    const PostureFit lower = fit(profile, x_next, y_reach, std::max(0, d_next - o.relax_levels),
                                 0, from, support_offset);
    out += ", and a step rises at most " + std::to_string(o.relax_levels) + " levels from the " +
           std::to_string(d_next) + " the way ahead asks for: ";
    out += lower.fits ? "levels " + std::to_string(lower.duck) + "/" +
                            std::to_string(lower.narrow) + " stand there, but not over the way"
                      : "none of duck levels " + std::to_string(std::max(0, d_next - o.relax_levels)) +
                            " to " + std::to_string(o.levels) + " stands there";
  } else {
    out += ", but not over the way there from x = " + mm(x) +
           " m (the posture checked over the whole step)";
  }
  return out;
}

std::string StepPlanner::stuck_reason(const SliceProfile& profile, double x, double y, int d,
                                      int n, double x_next, double y_next,
                                      double support_offset) const {
  const PostureLevel& p = level(d, n);
  const auto [b_right, b_left] = band(p, y, y, support_offset);
  const Room r = room(profile, p, x, x, b_right, b_left);
  const double c = options_.clearance_m;
  std::string out = "no step goes on from x = " + mm(x) + " m, y " + mm(y) +
                    " m, where the robot stands in levels " + std::to_string(d) + "/" +
                    std::to_string(n) + " (" + mm(p.height) + " m high, y " + mm(b_right) +
                    " to " + mm(b_left) + " m with its sway and clearance): ";
  if (r.free_height < p.height + c)
    out += "the free height over it there is " + mm(r.free_height) + " m, under its top and " +
           "clearance (" + mm(p.height + c) + " m)";
  else
    out += "the run free up to its top and clearance (" + mm(p.height + c) + " m) there is y " +
           mm(r.right) + " to " + mm(r.left) + " m";
  out += "; neither the step toward x " + mm(x_next) + " m, y " + mm(y_next) +
         " m nor a change in place fits";
  return out;
}

std::string StepPlanner::block_reason(const FreeSpaceGrid& space, const LateralPath& path) const {
  if (!path.blocked) return "";
  const SliceProfile profile(space, options_.space, path.block_x + back_ - 0.1,
                             path.block_x + front_ + 0.1);
  return blocked_reason(profile, space, path);
}

std::optional<Eigen::Vector3d> StepPlanner::block_look_place(const FreeSpaceGrid& space,
                                                             const LateralPath& path) const {
  if (!path.blocked || space.evidence.empty()) return std::nullopt;
  const SliceProfile profile(space, options_.space, path.block_x + back_ - 0.1,
                             path.block_x + front_ + 0.1);
  const ClosestFit best = closest_fit(profile, path);
  const double r = space.resolution;
  const double top = level(best.d, best.n).height + options_.clearance_m;
  const double z0 = options_.space.floor_clearance_m + 0.5 * r;
  // Out from the widest run's edges (from the path's y where nothing is free), up to the room
  // the posture needs, or the first column seen occupied: the side with more cells unseen.
  const bool run = best.have > 0;
  const double mid = path.y_at(path.block_x);
  const double y_lo = space.origin.y() - 0.5 * r,
               y_hi = space.origin.y() + (space.size.y() - 0.5) * r;
  Eigen::Vector3d best_sum = Eigen::Vector3d::Zero();
  int best_count = 0;
  for (const double side : {1.0, -1.0}) {
    const double edge = run ? (side > 0 ? best.left : best.right) : mid;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
    for (double dy = 0.5 * r; dy <= best.need + 1e-9; dy += r) {
      const double y = edge + side * dy;
      if (y < y_lo || y > y_hi) break;
      bool surface = false;
      Eigen::Vector3d column = Eigen::Vector3d::Zero();
      int n = 0;
      for (double x = best.x0; x <= best.x1 + 1e-9; x += r)
        for (double z = z0; z <= top; z += r) {
          const CellEvidence e = space.evidence_at(Eigen::Vector3d(x, y, z));
          if (e == CellEvidence::kOccupied) surface = true;
          if (e == CellEvidence::kUnseen) {
            column += Eigen::Vector3d(x, y, z);
            ++n;
          }
        }
      if (surface) break;  // what lies beyond a surface seen is not room the posture gets
      sum += column;
      count += n;
    }
    if (count > best_count) {
      best_sum = sum;
      best_count = count;
    }
  }
  if (best_count == 0) return std::nullopt;
  return Eigen::Vector3d(best_sum / best_count);
}

StepLevels StepPlanner::step_levels(const std::vector<PathStation>& st, double X, int d, int n,
                                    double support_x, double X_max, double X_reach) const {
  // st: the path's places ahead, each with the posture that fits there.
  const PlannerOptions& o = options_;
  const int L = o.levels;
  const PostureLevel& now = level(d, n);
  double s = now.step_length;
  double X_next = X;
  int d_next = d;
  for (int pass = 0; pass < 2; ++pass) {
    X_next = std::clamp(support_x + 0.5 * s, X, std::max(X, X_max));
    const double dx = X_next - X;
    // The smallest rate of height change that fits everything ahead in the planning space.
    double rate = 0;
    for (const PathStation& p : st) {
      if (p.x <= X + 1e-9 || p.x > X_reach) continue;
      rate = std::max(rate, (now.height - (p.fit.free_height - o.clearance_m)) / (p.x - X));
    }
    double h_target;
    if (rate > 0) {
      h_target = now.height - rate * dx;
    } else {  // up again, no faster than rise_rate, and never above what the space ahead allows
      h_target = std::min(level(0, n).height, now.height + o.rise_rate * dx);
      for (const PathStation& p : st) {
        if (p.x < X_next || p.x > X_reach) continue;
        h_target = std::min(h_target, p.fit.free_height - o.clearance_m);
      }
    }
    d_next = L;
    for (int k = 0; k <= L; ++k) {
      if (level(k, n).height <= h_target + 1e-9) {
        d_next = k;
        break;
      }
    }
    const double s_new = level(d_next, n).step_length;
    if (s_new >= s - 1e-12) break;
    s = s_new;  // the step length follows the waist height
  }
  // The widest width ahead at the path's places, as the height: the smallest rate that fits.
  const double dx = X_next - X;
  double rate_w = 0;
  for (const PathStation& p : st) {
    if (p.x <= X + 1e-9 || p.x > X_reach) continue;
    rate_w = std::max(rate_w, (now.width - level(p.fit.duck, p.fit.narrow).width) / (p.x - X));
  }
  double w_target = rate_w > 0 ? now.width - rate_w * dx
                               : std::min(level(d_next, 0).width, now.width + o.rise_rate * dx);
  if (rate_w <= 0) {
    for (const PathStation& p : st) {
      if (p.x < X_next || p.x > X_reach) continue;
      w_target = std::min(w_target, level(p.fit.duck, p.fit.narrow).width);
    }
  }
  // The least narrowed level that is as narrow as that; the narrowest if none is (twisting a
  // bent trunk widens it again: the widths are not monotonic at the lowest levels).
  int n_next = -1, n_narrowest = 0;
  for (int k = 0; k <= L; ++k) {
    if (level(d_next, k).width < level(d_next, n_narrowest).width) n_narrowest = k;
    if (n_next < 0 && level(d_next, k).width <= w_target + 1e-9) n_next = k;
  }
  if (n_next < 0) n_next = n_narrowest;
  return {X_next, d_next, n_next};
}

}  // namespace gridwalk::loco

namespace gridwalk::loco {

void StepPlanner::set_lead(const std::vector<Eigen::Vector2d>& route) {
  std::vector<Eigen::Vector2d> lead;
  for (const Eigen::Vector2d& p : route) {
    if (!p.allFinite())
      throw InputError("lead route: a point not finite (" + format_number(p.x()) + ", " +
                       format_number(p.y()) + ")");
    if (lead.empty() || p.x() > lead.back().x() + 1e-9) lead.push_back(p);
  }
  lead_ = std::move(lead);
}

double StepPlanner::lead_y(double x) const {
  if (lead_.empty() || x > lead_.back().x()) return options_.goal_y_m;
  if (x <= lead_.front().x()) return lead_.front().y();
  const auto it = std::lower_bound(lead_.begin(), lead_.end(), x,
                                   [](const Eigen::Vector2d& p, double v) { return p.x() < v; });
  const Eigen::Vector2d& b = *it;
  const Eigen::Vector2d& a = *(it - 1);
  return a.y() + (b.y() - a.y()) * (x - a.x()) / (b.x() - a.x());
}

void StepPlanner::set_goal(double x_m, double y_m) {
  if (!std::isfinite(x_m) || !std::isfinite(y_m))
    throw InputError("goal = " + format_number(x_m) + ", " + format_number(y_m) + " (finite, m)");
  options_.goal_x_m = x_m;
  options_.goal_y_m = y_m;
}

}  // namespace gridwalk::loco
