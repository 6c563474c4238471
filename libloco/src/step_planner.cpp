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

constexpr int kMaxPathSlopeColumns = 20;  // PlannerOptions::path_slope_columns at most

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
  const RobotModel& model = generator.model();
  RobotState state(model);
  // The silhouettes are the collision geometry's: all of it, or the robot is not planned for.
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
  model.require_joint(options_.chest_pitch_joint);
  model.require_joint(options_.chest_yaw_joint);
  for (const auto& kv : options_.folded_arms) model.require_joint(kv.first);
  const double z_std = generator.standard_waist_height();
  limit_waist_drop(generator, z_std);
  const int L = options_.levels;
  table_.resize(static_cast<std::size_t>((L + 1) * (L + 1)));
  front_ = -std::numeric_limits<double>::infinity();
  back_ = std::numeric_limits<double>::infinity();
  const std::map<std::string, double>& standard = generator.standard_upper();
  const double bin = options_.profile_bin_m;
  std::vector<std::map<int, double>> bins(table_.size());  // per posture, over the nods
  // The head as walked: without view control (-1), and with it at the nod's extremes (0, 1),
  // looking along the path and, where the view control may turn the head, turned either way.
  const double gaze_max = generator.options().view_gaze_max_rad;
  const int neck_yaw = model.joint_index(generator.options().neck_yaw_joint);
  std::vector<std::pair<double, double>> views = {{-1.0, 0.0}, {0.0, 0.0}, {1.0, 0.0}};
  if (gaze_max > 0 && neck_yaw >= 0) {
    // The turn's extremes and half-way (a head corner reaches furthest at its own angle: between
    // samples 0.15 rad apart it reaches at most 1 - cos(0.075) = 0.3 % of its radius further).
    for (const double nod : {0.0, 1.0})
      for (const double gaze : {-gaze_max, -0.5 * gaze_max, 0.5 * gaze_max, gaze_max})
        views.emplace_back(nod, gaze);
  }
  for (int d = 0; d <= L; ++d) {
    for (int n = 0; n <= L; ++n) {
      const double a = static_cast<double>(d) / L, b = static_cast<double>(n) / L;
      PostureLevel& p = table_[static_cast<std::size_t>(d * (L + 1) + n)];
      p.duck = d;
      p.narrow = n;
      p.waist_height = z_std - a * waist_drop_;
      p.upper[options_.chest_pitch_joint] = a * options_.lowest_chest_pitch_rad;
      p.upper[options_.chest_yaw_joint] = b * options_.narrow_twist_rad;
      for (const auto& [name, folded] : options_.folded_arms) {
        const auto it = standard.find(name);
        const double from = it == standard.end() ? 0.0 : it->second;
        p.upper[name] = from + b * (folded - from);
      }
      p.step_length =
          options_.step_length_m + a * (options_.low_step_length_m - options_.step_length_m);
      {
        constexpr double kGravity = 9.81;
        const double omega = std::sqrt(kGravity / p.waist_height);
        const double T = options_.single_support_s + options_.double_support_s;
        p.sway_gain = 1.0 - 1.0 / std::cosh(0.5 * omega * T);
      }
      // As walked: the neck where view control turns it, over the head's nod (its extremes),
      // and as the posture has it (the view control's camera height, and so its neck, follow
      // the waist as walked: the union covers the head between them).
      const Posture balanced = generator.balanced_posture(p.waist_height, p.upper);
      p.height = p.left = p.front = -std::numeric_limits<double>::infinity();
      p.right = p.back = std::numeric_limits<double>::infinity();
      for (const auto& [nod, gaze] : views) {
        Posture posture = balanced;
        if (neck_yaw >= 0 && gaze != 0) posture.q[neck_yaw] = gaze;
        if (nod >= 0) generator.apply_view_control(&posture, nod);
        state.set_posture(posture);
        const Silhouette s = silhouette(state, 0.0);
        const Eigen::Vector3d& at = posture.X_WB.translation();
        p.height = std::max(p.height, s.height);
        p.left = std::max(p.left, s.left + at.y());
        p.right = std::min(p.right, s.right + at.y());
        p.front = std::max(p.front, s.front + at.x());
        p.back = std::min(p.back, s.back + at.x());
        if (bin > 0) {
          std::map<int, double>& bb = bins[static_cast<std::size_t>(d * (L + 1) + n)];
          for (const auto& [k, top] : height_bins(state, 0.0, bin)) {
            auto [it, added] = bb.emplace(k, top);
            if (!added) it->second = std::max(it->second, top);
          }
        }
      }
      p.width = p.left - p.right;
      // The profile: the bins within the box along the path, neighbours as one part while the
      // part's lowest and highest bins are within the merge tolerance (at the highest).
      double part_low = 0;
      for (const auto& [k, top] : bins[static_cast<std::size_t>(d * (L + 1) + n)]) {
        const double b0 = std::max(k * bin, p.back), b1 = std::min((k + 1) * bin, p.front);
        if (!(b1 > b0)) continue;
        if (!p.profile.empty() && std::abs(p.profile.back().front - b0) < 1e-12 &&
            std::max(p.profile.back().height, top) - std::min(part_low, top) <=
                options_.profile_merge_m) {
          p.profile.back().front = b1;
          p.profile.back().height = std::max(p.profile.back().height, top);
          part_low = std::min(part_low, top);
        } else {
          p.profile.push_back({b0, b1, top});
          part_low = top;
        }
      }
      front_ = std::max(front_, p.front);
      back_ = std::min(back_, p.back);
    }
  }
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

LateralPath StepPlanner::lateral_path(const SliceProfile& profile, double x, double y,
                                      double x_end) const {
  const PlannerOptions& o = options_;
  const int L = o.levels;
  const double res = profile.resolution();
  const double slope_max = std::min(o.max_path_slope, max_lateral_step_ / o.step_length_m);
  // At the steepest, path_slope_columns columns a station: slopes in between cost less.
  const int reach = o.path_slope_columns;
  const double dx = std::max(o.path_station_m, reach * res / slope_max);
  const int K = std::max(0, static_cast<int>(std::floor((x_end - x) / dx + 1e-9))) + 1;
  const ColumnEnvelope& e0 = profile.envelope(0, 0);
  const double inf = std::numeric_limits<double>::infinity();
  LateralPath out;
  out.stations.push_back({x, y, fit(profile, x, y)});
  if (e0.columns() == 0) return out;
  // Places across the path every column's width from the robot's y, over the grid's width (so
  // that a straight path stays where the robot is).
  const int m_lo = static_cast<int>(std::ceil((e0.y(0) - y) / res - 1e-9));
  const int m_hi = static_cast<int>(std::floor((e0.y(e0.columns() - 1) - y) / res + 1e-9));
  const int J = m_hi - m_lo + 1;
  if (J <= 0) return out;
  auto y_of = [&](int j) { return y + (m_lo + j) * res; };
  auto at = [](std::vector<double>& v, int j) -> double& { return v[static_cast<std::size_t>(j)]; };
  const int j_start = std::clamp(-m_lo, 0, J - 1);
  std::vector<double> cost(static_cast<std::size_t>(J), inf), next(cost);
  // The postures at each place of the station before and of this one.
  std::vector<PostureFit> before(static_cast<std::size_t>(J)), here(before);
  // The way into each place: from a place of the station before (walking), or from a place
  // beside it at the same station (sidestepping in place; side >= 0).
  std::vector<std::vector<int>> from(static_cast<std::size_t>(K)), side(from);
  at(cost, j_start) = 0;
  int k_reach = 0;
  const double side_cost = o.sidestep_weight * res;
  // Sidesteps along the open places of one station, both ways.
  auto sidesteps = [&](std::vector<double>& c, const std::vector<char>& open,
                       std::vector<int>& beside) {
    for (int pass = 0; pass < 2; ++pass) {
      const int step = pass == 0 ? 1 : -1;
      for (int j = pass == 0 ? 1 : J - 2; j >= 0 && j < J; j += step) {
        const int jp = j - step;
        if (!open[static_cast<std::size_t>(j)] || !open[static_cast<std::size_t>(jp)]) continue;
        if (at(c, jp) + side_cost < at(c, j)) {
          at(c, j) = at(c, jp) + side_cost;
          beside[static_cast<std::size_t>(j)] = jp;
        }
      }
    }
  };
  {  // where the robot stands, it may sidestep first
    std::vector<char> open(static_cast<std::size_t>(J), 0);
    for (int j = 0; j < J; ++j) {
      before[static_cast<std::size_t>(j)] = fit(profile, x, y_of(j));
      open[static_cast<std::size_t>(j)] = before[static_cast<std::size_t>(j)].fits;
    }
    open[static_cast<std::size_t>(j_start)] = 1;
    side[0].assign(static_cast<std::size_t>(J), -1);
    sidesteps(cost, open, side[0]);
  }
  for (int k = 1; k < K; ++k) {
    const double X = x + k * dx;
    std::vector<int>& back = from[static_cast<std::size_t>(k)];
    std::vector<int>& beside = side[static_cast<std::size_t>(k)];
    back.assign(static_cast<std::size_t>(J), -1);
    beside.assign(static_cast<std::size_t>(J), -1);
    std::fill(next.begin(), next.end(), inf);
    std::vector<char> open(static_cast<std::size_t>(J), 0);
    bool any = false;
    for (int j = 0; j < J; ++j) {
      const double yj = y_of(j);
      const PostureFit f = fit(profile, X, yj);
      here[static_cast<std::size_t>(j)] = f;
      if (!f.fits) continue;
      open[static_cast<std::size_t>(j)] = 1;
      // From the cheapest place before whose way here the robot stands over: going across, the
      // posture there over the box it sweeps to half way, and the posture here over the box
      // from half way on (as the steps, 0.15 - 0.25 m long, sweep the box each covers).
      std::pair<double, int> ways[2 * kMaxPathSlopeColumns + 1];
      int n_ways = 0;
      for (int jp = std::max(0, j - reach); jp <= std::min(J - 1, j + reach); ++jp) {
        const double c = at(cost, jp);
        if (!std::isfinite(c)) continue;
        const double slope = (j - jp) * res / dx;
        ways[n_ways++] = {c + o.turn_weight * slope * slope * dx, jp};
      }
      std::sort(ways, ways + n_ways);
      double best = inf;
      int arg = -1;
      for (int w = 0; w < n_ways && arg < 0; ++w) {
        const int jp = ways[w].second;
        const PostureFit& fp = before[static_cast<std::size_t>(jp)];
        const Eigen::Vector2d half(X - 0.5 * dx, 0.5 * (y_of(jp) + yj));
        if (jp == j || (fits(profile, half.x(), half.y(), fp.fits ? fp.duck : f.duck,
                             fp.fits ? fp.narrow : f.narrow, Eigen::Vector2d(X - dx, y_of(jp))) &&
                        fits(profile, X, yj, f.duck, f.narrow, half))) {
          best = ways[w].first;
          arg = jp;
        }
      }
      if (arg < 0) continue;
      const double stage = dx * (o.deviation_weight * std::abs(yj - o.goal_y_m) +
                                 o.posture_weight * (f.duck + f.narrow) / (2.0 * L) +
                                 o.margin_weight * std::max(0.0, o.preferred_slack_m - f.slack) /
                                     o.preferred_slack_m);
      at(next, j) = best + stage;
      back[static_cast<std::size_t>(j)] = arg;
      any = true;
    }
    if (!any) break;
    sidesteps(next, open, beside);
    cost.swap(next);
    before.swap(here);
    k_reach = k;
  }
  // The cheapest end at the furthest station reached, with what coming back to the goal's line
  // from there costs at the steepest slope, traced back.
  if (k_reach > 0) {
    int j = 0;
    double best = inf;
    for (int jj = 0; jj < J; ++jj) {
      const double dy = std::abs(y_of(jj) - o.goal_y_m);
      const double c = at(cost, jj) + o.deviation_weight * dy * dy / (2 * slope_max) +
                       o.turn_weight * slope_max * dy;
      if (c < best) {
        best = c;
        j = jj;
      }
    }
    std::vector<std::vector<int>> places(static_cast<std::size_t>(k_reach) + 1);
    for (int k = k_reach; k >= 1; --k) {
      std::vector<int>& p = places[static_cast<std::size_t>(k)];
      p.push_back(j);
      while (side[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)] >= 0) {
        j = side[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)];
        p.push_back(j);
      }
      j = from[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)];
    }
    // The sidestep where the robot stands, if any.
    int j0 = j;
    while (side[0][static_cast<std::size_t>(j0)] >= 0) j0 = side[0][static_cast<std::size_t>(j0)];
    if (j != j0) out.stations.push_back({x, y_of(j), fit(profile, x, y_of(j))});
    for (int k = 1; k <= k_reach; ++k) {
      const double X = x + k * dx;
      const std::vector<int>& p = places[static_cast<std::size_t>(k)];
      // Arriving first, then the sidesteps: only where the path sidesteps, the first and last.
      for (std::size_t q = p.size(); q-- > 0;) {
        if (q != 0 && q != p.size() - 1) continue;
        const double yk = y_of(p[q]);
        out.stations.push_back({X, yk, fit(profile, X, yk)});
      }
    }
  }
  if (k_reach < K - 1) {
    const double X_last = x + k_reach * dx;
    find_block(profile, X_last + core_front_ + 0.5 * res, X_last + dx + front_, &out);
  }
  return out;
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

std::string StepPlanner::blocked_reason(const SliceProfile& profile, const FreeSpaceGrid& space,
                                        const LateralPath& path) const {
  const PlannerOptions& o = options_;
  const int L = o.levels;
  const double c = o.clearance_m, X = path.block_x;
  // At each height level, the narrowest posture and what it needs across; over the slice (or,
  // where every slice alone has room, over the posture's length along the path there), the
  // widest run free up to its height and clearance. The one that comes closest says what fails.
  struct Closest {
    int d = -1, n = 0;
    double need = 0, have = 0, left = 0, right = 0, x0 = 0, x1 = 0, gap = 0;
  } best;
  best.gap = std::numeric_limits<double>::infinity();
  const int i_block = profile.slice_after(X);
  for (int d = 0; d <= L; ++d) {
    int n_best = 0;
    for (int n = 1; n <= L; ++n)
      if (level(d, n).width + 2 * lateral_margin(level(d, n)) <
          level(d, n_best).width + 2 * lateral_margin(level(d, n_best)))
        n_best = n;
    const PostureLevel& p = level(d, n_best);
    Closest k;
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
  // What the cells it needs, centred on that run, are: seen occupied, hidden, never seen.
  if (!space.evidence.empty()) {
    const double mid = best.have > 0 ? 0.5 * (best.left + best.right) : path.y_at(X);
    const double r = space.resolution;
    int counts[4] = {0, 0, 0, 0};
    const double half = reachable_only ? 0.5 * (best.left - best.right) : 0.5 * best.need;
    const double y_lo = std::max(mid - half, space.origin.y() - 0.5 * r),
                 y_hi = std::min(mid + half,
                                 space.origin.y() + (space.size.y() - 0.5) * r);  // in the grid
    for (double x = best.x0; x <= best.x1 + 1e-9; x += r)
      for (double y = y_lo; y <= y_hi + 1e-9; y += r)
        for (double z = o.space.floor_clearance_m + 0.5 * r; z <= top; z += r)
          ++counts[static_cast<int>(space.evidence_at(Eigen::Vector3d(x, y, z)))];
    const int blocked = counts[1] + counts[2] + counts[3];
    if (blocked > 0) {
      out += std::string(reachable_only ? "; of the cells on the way, " : "; of the cells it needs there, ") +
             std::to_string(blocked) + " are not free: " +
             std::to_string(counts[1]) + " seen occupied, " + std::to_string(counts[2]) +
             " hidden behind surfaces, " + std::to_string(counts[3]) + " never seen";
      if (counts[3] + counts[2] > counts[1]) out += " (the map has not seen that space free)";
    }
  }
  out += "; the lowest posture is " + mm(h_min_) + " m high (" + lowest_limit_ + ")";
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

StepPlan StepPlanner::plan(const PlannerState& state, const FreeSpaceGrid& space) const {
  space.validate();
  const PlannerOptions& o = options_;
  const double res = space.resolution;
  const double x_start = 0.5 * (state.left.x() + state.right.x());
  const double y_start = 0.5 * (state.left.y() + state.right.y());
  const double x_plan_end = x_start + o.planning_length_m;
  const double x_path_end =
      std::max(x_start, std::min(x_start + std::max(o.lookahead_m, o.planning_length_m),
                                 o.goal_x_m + o.path_station_m));
  const SliceProfile profile(space, o.space, x_start + back_,
                             x_path_end + front_ + o.safe_distance_m + o.step_length_m);

  // Standing nearer the bounds than the clearance already: planned with the clearance it has.
  if (o.recovery_clearance_m > 0) {
    const double offset = std::abs((state.next_foot == Foot::kLeft ? state.right : state.left).y() -
                                   y_start);
    const Eigen::Vector2d here(x_start, y_start);
    if (!fits(profile, x_start, y_start, state.duck, state.narrow, here, offset)) {
      const double most = std::min(o.recovery_clearance_m, o.clearance_m);
      StepPlanner relaxed = *this;
      relaxed.options_.recovery_clearance_m = 0;
      for (double relief = 0.005; relief <= most + 1e-9; relief += 0.005) {
        relaxed.options_.clearance_m = o.clearance_m - relief;
        if (relaxed.fits(profile, x_start, y_start, state.duck, state.narrow, here, offset))
          return relaxed.plan(state, space);
      }
    }
  }
  StepPlan out;
  out.path = lateral_path(profile, x_start, y_start, x_path_end);
  const LateralPath& path = out.path;
  // A block ahead: the robot stops short of it, the safe distance away.
  double X_limit = o.goal_x_m;
  if (path.blocked)
    X_limit = std::min(X_limit, path.block_x - 0.5 * res - front_ - o.safe_distance_m);
  const bool stops = X_limit < o.goal_x_m;
  // Before walking up to it, the robot holds where it still sees the blocked place (if it is not
  // nearer already).
  const double X_hold = path.blocked && state.observe && o.observe_distance_m > 0
                            ? path.block_x - o.observe_distance_m
                            : std::numeric_limits<double>::infinity();
  // (Where a step took it a little past that, it holds where it is.)
  const bool holds = X_hold < X_limit && x_start <= X_hold + o.observe_window_m;
  const double X_walk = holds ? X_hold : X_limit;  // where the steps end

  for (int i = profile.slice_after(x_start); i < profile.slices(); ++i) {
    const double xi = profile.x(i);
    if (xi > x_plan_end) break;
    ProfilePoint pt;
    pt.x = xi;
    pt.y = path.y_at(xi);
    const ColumnEnvelope& e = profile.envelope(i, i);
    pt.free_height = e.lowest(pt.y - 0.5 * w_min_, pt.y + 0.5 * w_min_);
    const auto [left, right] =
        e.run(pt.y, pt.y, level(state.duck, state.narrow).height + o.clearance_m);
    pt.left = left;
    pt.right = right;
    pt.free_width = std::max(0.0, left - right);
    out.profile.push_back(pt);
  }

  Eigen::Vector3d feet[2] = {state.left, state.right};  // 0 left, 1 right
  int moving = state.next_foot == Foot::kLeft ? 0 : 1;
  int d = state.duck, n = state.narrow;
  double X = x_start, y = y_start;
  auto add_step = [&](double foot_x, double foot_y, const PostureLevel& p, double X_end,
                      double y_end) {
    PlannedStep s;
    s.spec.foot = moving == 0 ? Foot::kLeft : Foot::kRight;
    s.spec.to = Eigen::Vector3d(foot_x, foot_y, 0);
    s.spec.waist_height = p.waist_height;
    s.spec.single_support_s = o.single_support_s;
    s.spec.double_support_s = o.double_support_s;
    s.spec.upper_body = p.upper;
    s.duck = p.duck;
    s.narrow = p.narrow;
    s.x = X_end;
    s.y = y_end;
    s.robot_width = p.width;
    s.robot_height = p.height;
    // The band as the step was checked: the sway toward the support sole.
    const auto [b_right, b_left] = band(p, y_end, y_end, std::abs(feet[1 - moving].y() - y_end));
    const Room r = room(profile, p, X_end, X_end, b_right, b_left);
    s.free_height = r.free_height;
    s.free_left = r.left;
    s.free_right = r.right;
    s.free_width = std::max(0.0, r.left - r.right);
    out.steps.push_back(s);
    feet[moving] = s.spec.to;
    moving = 1 - moving;
  };
  // The mid-soles y nearest to `target` that sole `mover` can land for (its spacing from the
  // other, the support sole, between the closest and the widest); where the target is where the
  // robot stands, the sole goes back to the usual spacing about it.
  auto reachable_by = [&](int mover, double target) {
    const double support_y = feet[1 - mover].y();
    const double out_sign = mover == 0 ? 1.0 : -1.0;  // the left sole lands to the left
    const double aim = std::abs(target - y) < o.straight_tolerance_m
                           ? target + 0.5 * out_sign * o.foot_spacing_m
                           : 2 * target - support_y;
    const double spacing = std::clamp(out_sign * (aim - support_y), min_spacing_, max_spacing_);
    return support_y + 0.5 * out_sign * spacing;
  };
  auto reachable = [&](double target) { return reachable_by(moving, target); };
  // Standing: the sole behind comes beside the one ahead (the robot does not step back: a
  // moving sole ahead of the other steps in place first), at the usual spacing about where the
  // robot stands if the spacing allows. `check`: only if each of those steps fits, with the
  // upper body swaying toward its support sole (returns whether they do; nothing is added
  // otherwise).
  // The sole that comes beside the other: the one behind.
  auto behind = [&]() {
    return feet[moving].x() > feet[1 - moving].x() + 1e-6 ? 1 - moving : moving;
  };
  auto feet_together = [&](bool check) {
    const PostureLevel& p = level(d, n);
    const Eigen::Vector2d here(X, y);
    const int mover = behind();
    const bool in_place = mover != moving;
    const Eigen::Vector3d support = feet[1 - mover];
    const double y_end = reachable_by(mover, y);
    const double foot_y = 2 * y_end - support.y();
    const bool moves =
        std::abs(feet[mover].x() - support.x()) > 1e-6 || std::abs(feet[mover].y() - foot_y) > 1e-6;
    if (check) {
      if (in_place && !fits(profile, X, y, p.duck, p.narrow, here, std::abs(feet[mover].y() - y)))
        return false;
      if (moves &&
          !fits(profile, support.x(), y_end, p.duck, p.narrow, here, std::abs(support.y() - y_end)))
        return false;
    }
    if (in_place) add_step(feet[moving].x(), feet[moving].y(), p, X, y);
    if (moves) add_step(support.x(), foot_y, p, support.x(), y_end);
    return true;
  };
  // Where the robot stands once its soles are side by side.
  auto together_y = [&]() { return reachable_by(behind(), y); };
  // Whether a posture stands at (Xp, yp), from (X, y) on: with change 0 (dd, nn) itself; 1, it
  // or a lower or narrower one; 2, any width up to relax_levels higher (the one found is put in
  // dd, nn).
  // The posture changes over the step from the one it starts in (d, n at (X, y)) to the one it
  // ends in: at each quarter of the way, the posture between them (rounded toward the one it
  // starts in, the higher where it ducks) stands over the quarter before it.
  // Where a step's posture stands at its end but the way there does not: that posture (the
  // robot changes to it in place first).
  int want_d = -1, want_n = -1;
  auto fits_on_the_way = [&](double Xp, double yp, int dd, int nn, double offset) {
    // The upper body changes over the whole step (the arms fold, the trunk turns, the waist
    // goes up or down): half way it is the posture between the two (its levels rounded toward
    // the one it started in), which must stand over that half too (else the robot changes in
    // place first), sidestepping as well.
    const bool moves = Xp > X + 1e-9 || std::abs(yp - y) > 1e-9;
    if (o.check_start_posture && moves && (dd != d || nn != n)) {
      const int dm = d + (dd - d) / 2, nm = n + (nn - n) / 2;  // (integer division: toward d, n)
      if (!fits(profile, 0.5 * (X + Xp), 0.5 * (y + yp), dm, nm, Eigen::Vector2d(X, y), offset))
        return false;
    }
    // In place the robot only moves between the two (down from the one it stands in).
    if (!o.check_transitions || Xp <= X + 1e-9) return true;
    Eigen::Vector2d from(X, y);
    for (const double u : {0.25, 0.5, 0.75}) {
      const double xu = X + u * (Xp - X), yu = y + u * (yp - y);
      const int du = d + static_cast<int>(std::trunc(u * (dd - d)));
      const int nu = nn;  // the height only (the width's levels are not monotonic)
      if (!fits(profile, xu, yu, du, nu, from, offset)) return false;
      from = Eigen::Vector2d(xu, yu);
    }
    return true;
  };
  // Whether the posture the robot stands in stands where it is (it may not: the soles land a
  // centimetre off the plan, the estimate moves, the map's edges come nearer with more views).
  auto stands_here = [&]() {
    return fits(profile, X, y, d, n, Eigen::Vector2d(X, y), std::abs(feet[1 - moving].y() - y));
  };
  auto fit_at = [&](double Xp, double yp, int change, int* dd, int* nn) {
    // The posture is taken on during the step: it must stand from where the step starts, with
    // the upper body swaying toward the support sole, and so must the postures on the way.
    // Where the robot's own place is tighter than the clearance, from half way on (as the
    // lateral path's stations): the robot stands there already, and steps out of it.
    Eigen::Vector2d from(X, y);
    if (!stands_here()) from = 0.5 * (from + Eigen::Vector2d(Xp, yp));
    const double support_y = feet[1 - moving].y();
    const double offset = std::max(std::abs(support_y - y), std::abs(support_y - yp));
    if (change == 0) {
      if (!fits(profile, Xp, yp, *dd, *nn, from, offset)) return false;
      if (fits_on_the_way(Xp, yp, *dd, *nn, offset)) return true;
      if (want_d < 0 && Xp > X + 1e-9) {
        want_d = *dd;
        want_n = *nn;
      }
      return false;
    }
    const PostureFit f =
        change == 1 ? fit(profile, Xp, yp, *dd, *nn, from, offset)
                    : fit(profile, Xp, yp, std::max(0, *dd - o.relax_levels), 0, from, offset);
    if (!f.fits) return false;
    if (!fits_on_the_way(Xp, yp, f.duck, f.narrow, offset)) {
      if (want_d < 0) {  // the posture to change to in place first
        want_d = f.duck;
        want_n = f.narrow;
      }
      return false;
    }
    *dd = f.duck;
    *nn = f.narrow;
    return true;
  };
  const double X_reach = std::min(x_plan_end, X_limit);  // positions the rates look at
  // How the robot fits along the path, slice by slice, up to there.
  std::vector<PathStation> st;
  for (int i = profile.slice_after(x_start); i < profile.slices(); ++i) {
    const double xi = profile.x(i);
    if (xi > X_reach) break;
    const double yi = path.y_at(xi);
    const PostureFit f = fit(profile, xi, yi);
    if (f.fits) st.push_back({xi, yi, f});
  }

  const int max_steps =
      static_cast<int>(std::ceil(o.planning_length_m / (0.5 * o.low_step_length_m))) + 4;
  int in_place = 0;
  for (int guard = 0; guard < max_steps && in_place < o.max_in_place_steps; ++guard) {
    // At the goal: where the robot will stand with its soles side by side is within the
    // tolerance of the goal's line, and the steps there fit (else it sidesteps toward the line
    // in place).
    if (X >= o.goal_x_m - o.goal_tolerance_m &&
        std::abs(together_y() - o.goal_y_m) <= o.goal_lateral_tolerance_m && feet_together(true)) {
      out.goal_reached = true;
      break;
    }
    if (holds && X >= std::max(X_hold, x_start) - o.goal_tolerance_m) {
      // Stepping in place, as many steps as a plan that cannot advance takes.
      out.hold = true;
      for (int k = 0; k < o.max_in_place_steps; ++k)
        add_step(feet[moving].x(), feet[moving].y(), level(d, n), X, y);
      break;
    }
    if (stops && X >= X_limit - o.goal_tolerance_m) {
      out.stop = true;
      out.stop_reason = blocked_reason(profile, space, path);
      feet_together(true);  // where those steps fit (see below)
      break;
    }
    if (X >= x_plan_end - 1e-9) break;
    const double support_x = feet[1 - moving].x();
    // The steps end at the goal's x or short of a stop.
    const double X_max = stops || holds ? 0.5 * (X_walk + support_x) : o.goal_x_m;
    const StepLevels next = step_levels(st, X, d, n, support_x, X_max, X_reach);
    double X_next = next.x_next;
    int d_next = next.duck, n_next = next.narrow;
    // Along the path, as far as a step may move sideways; where the posture does not fit there,
    // part of the way, then lower or narrower postures.
    const double y_path = reachable(path.y_at(X_next));
    const bool advances = X_next > X + 1e-9;
    bool fitted = false;
    double y_next = y;
    want_d = want_n = -1;
    for (std::size_t k = 0; k < o.lateral_fractions.size() && !fitted && advances; ++k) {
      const double yc = y + o.lateral_fractions[k] * (y_path - y);
      for (int change = 0; change < 3 && !fitted; ++change) {
        int a = d_next, b = n_next;
        if (fit_at(X_next, yc, change, &a, &b)) {
          y_next = yc;
          d_next = a;
          n_next = b;
          fitted = true;
        }
      }
    }
    if (fitted && 2 * (X_next - support_x) > level(d_next, n_next).step_length + 1e-9) {
      // A lower posture takes shorter steps.
      X_next = std::max(X, support_x + 0.5 * level(d_next, n_next).step_length);
      int a = d_next, b = n_next;
      fitted = fit_at(X_next, y_next, 0, &a, &b);
    }
    if (!fitted) {  // in place, toward the path half a step on
      X_next = X;
      const double X_look = X + 0.5 * level(d_next, n_next).step_length;
      // At the goal's x, toward the goal's line.
      const double y_side =
          reachable(X >= o.goal_x_m - o.goal_tolerance_m ? o.goal_y_m : path.y_at(X_look));
      // First down in place to what the step ahead needs where only the way there did not
      // fit (check_transitions); else no higher or wider than now.
      int a = want_d, b = want_n;
      double y_in_place = y_side;
      bool ok = false;
      if (want_d >= 0 && (a != d || b != n)) {
        ok = fit_at(X, y_side, 0, &a, &b);
        if (!ok && std::abs(y_side - y) > 1e-9) {  // without the sidestep
          ok = fit_at(X, y, 0, &a, &b);
          if (ok) y_in_place = y;
        }
      }
      // Up in place first where the path's place half a step on holds only a higher posture
      // than now (the lower ones are too wide there: a narrow passage after a low one), if it
      // stands here: walking, the robot rises only as it advances, and it cannot advance.
      const double y_look = path.y_at(X_look);
      if (!ok && d > 0 && !fit(profile, X_look, y_look, d, 0).fits) {
        for (int k = d - 1; k >= 0 && !ok; --k) {  // the least rise that stands there
          const PostureFit ahead = fit(profile, X_look, y_look, k, 0);
          if (!ahead.fits) continue;
          a = ahead.duck;
          b = ahead.narrow;
          ok = fit_at(X, y_side, 0, &a, &b);
        }
      }
      if (!ok) {
        a = std::min(d, d_next);
        b = std::min(n, n_next);
        ok = fit_at(X, y_side, 1, &a, &b);
      }
      if (!ok && (std::abs(y_side - y) > 1e-9 || a != d || b != n)) {
        // The posture it stands in, where it stands (changing it, or sidestepping, did not
        // stand on the way).
        a = d;
        b = n;
        ok = fit_at(X, y, 0, &a, &b);
        if (ok) y_in_place = y;
      }
      // Where the robot's own place is tighter than the clearance: another width in place (the
      // widths' extents either side differ), else a sidestep out of it, a cell at a time either
      // way, in any width and no more than relax_levels higher.
      for (int k = 0; !ok && k <= 3 && !stands_here(); ++k) {
        for (const double side : {1.0, -1.0}) {
          const double yk = k == 0 ? y : reachable(y + side * k * res);
          a = d;
          b = n;
          if ((k == 0 || std::abs(yk - y) > 1e-9) && fit_at(X, yk, 2, &a, &b)) {
            ok = true;
            y_in_place = yk;
            break;
          }
        }
      }
      if (ok) {
        d_next = a;
        n_next = b;
        y_next = y_in_place;
      } else {  // nothing fits there either: the robot stops where it stands
        out.stop = true;
        if (path.blocked && X_look + front_ >= path.block_x) {
          out.stop_reason = blocked_reason(profile, space, out.path);
        } else {  // the path goes on: what fails is where the robot stands
          if (!path.blocked)
            find_block(profile, X + core_front_ + 0.5 * res, X_look + front_, &out.path);
          out.stop_reason = stuck_reason(profile, X, y, d, n, X_look, y_side,
                                         std::abs(feet[1 - moving].y() - y));
        }
        // The soles come side by side only where those steps fit: here nothing does, and a sole
        // brought forward beside the other may meet what stopped the robot.
        feet_together(true);
        break;
      }
    }
    const double foot_x = 2 * X_next - support_x;
    add_step(foot_x, 2 * y_next - feet[1 - moving].y(), level(d_next, n_next), X_next, y_next);
    in_place = X_next > X + 1e-6 ? 0 : in_place + 1;
    X = X_next;
    y = y_next;
    d = d_next;
    n = n_next;
  }
  return out;
}

}  // namespace gridwalk::loco
