#include "gridwalk/loco/step_planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/silhouette.hpp"

namespace gridwalk::loco {
namespace {

std::string mm(double v) { return format_number(std::round(v * 1000) / 1000); }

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
  non_negative("lateral-sway", lateral_sway_m);
  positive("step-length", step_length_m);
  positive("low-step-length", low_step_length_m);
  positive("foot-spacing", foot_spacing_m);
  positive("single-support", single_support_s);
  non_negative("double-support", double_support_s);
  non_negative("lowest-waist-drop", lowest_waist_drop_m);
  non_negative("max-lateral-step", max_lateral_step_m);
  positive("rise-rate", rise_rate);
  non_negative("safe-distance", safe_distance_m);
  if (!(levels >= 1 && levels <= 100)) e.add("levels", std::to_string(levels), "1 to 100");
  if (!(space.ceiling_m > space.floor_clearance_m))
    e.add("ceiling", format_number(space.ceiling_m), "above the floor clearance");
  e.throw_if_any("bad step planner options");
}

StepPlanner::StepPlanner(PatternGenerator& generator, const PlannerOptions& options)
    : options_(options) {
  options_.validate();
  RobotModel& model = generator.model();
  model.require_joint(options_.chest_pitch_joint);
  model.require_joint(options_.chest_yaw_joint);
  for (const auto& kv : options_.folded_arms) model.require_joint(kv.first);
  const double z_std = generator.standard_waist_height();
  const int L = options_.levels;
  table_.resize(static_cast<std::size_t>((L + 1) * (L + 1)));
  front_ = -std::numeric_limits<double>::infinity();
  back_ = std::numeric_limits<double>::infinity();
  const std::map<std::string, double>& standard = generator.standard_upper();
  for (int d = 0; d <= L; ++d) {
    for (int n = 0; n <= L; ++n) {
      const double a = static_cast<double>(d) / L, b = static_cast<double>(n) / L;
      PostureLevel& p = table_[static_cast<std::size_t>(d * (L + 1) + n)];
      p.duck = d;
      p.narrow = n;
      p.waist_height = z_std - a * options_.lowest_waist_drop_m;
      p.upper[options_.chest_pitch_joint] = a * options_.lowest_chest_pitch_rad;
      p.upper[options_.chest_yaw_joint] = b * options_.narrow_twist_rad;
      for (const auto& [name, folded] : options_.folded_arms) {
        const auto it = standard.find(name);
        const double from = it == standard.end() ? 0.0 : it->second;
        p.upper[name] = from + b * (folded - from);
      }
      p.step_length =
          options_.step_length_m + a * (options_.low_step_length_m - options_.step_length_m);
      const Posture posture = generator.balanced_posture(p.waist_height, p.upper);
      const Silhouette s = silhouette(model, posture, 0.0);
      p.width = s.width;
      p.height = s.height;
      p.left = s.left + posture.X_WB.translation().y();
      p.right = s.right + posture.X_WB.translation().y();
      p.front = s.front + posture.X_WB.translation().x();
      p.back = s.back + posture.X_WB.translation().x();
      front_ = std::max(front_, p.front);
      back_ = std::min(back_, p.back);
    }
  }
}

const PostureLevel& StepPlanner::level(int duck, int narrow) const {
  const int L = options_.levels;
  duck = std::clamp(duck, 0, L);
  narrow = std::clamp(narrow, 0, L);
  return table_[static_cast<std::size_t>(duck * (L + 1) + narrow)];
}

StepPlan StepPlanner::plan(const PlannerState& state, const FreeSpaceGrid& space) const {
  space.validate();
  const PlannerOptions& o = options_;
  const int L = o.levels;
  const double res = space.resolution;
  const double margin = o.clearance_m + o.lateral_sway_m;  // each side, across the path
  double h_min = std::numeric_limits<double>::infinity(), w_min = h_min;
  for (const PostureLevel& p : table_) {
    h_min = std::min(h_min, p.height);
    w_min = std::min(w_min, p.width);
  }
  const double x_start = 0.5 * (state.left.x() + state.right.x());
  const double y_start = 0.5 * (state.left.y() + state.right.y());
  const double x_plan_end = x_start + o.planning_length_m;

  // Slices across the path from the robot's back to past the planning space's end: where a
  // band of the minimum width fits best near the path, and the free height over that band.
  struct Slice {
    double x, center, height;
    int passable = -1;
  };
  const double x_first = x_start + back_;
  const int n_slices =
      static_cast<int>(
          std::ceil((x_plan_end + front_ + o.safe_distance_m + o.step_length_m - x_first) / res)) +
      1;
  std::vector<Slice> slices(static_cast<std::size_t>(n_slices));
  for (int i = 0; i < n_slices; ++i) {
    Slice& sl = slices[i];
    sl.x = x_first + i * res;
    sl.center = y_start;
    best_center(space, o.space, sl.x, y_start, w_min + 2 * margin, h_min + o.clearance_m,
                &sl.center);
    sl.height = free_height(space, o.space, sl.x, sl.center, w_min);
  }
  // The free interval of a slice for the posture of a level (up to its height plus clearance).
  std::vector<std::pair<double, double>> interval_cache(
      static_cast<std::size_t>(n_slices) * (L + 1) * (L + 1), {0.0, 1.0});
  auto interval = [&](int i, int d, int n) {
    std::pair<double, double>& c =
        interval_cache[(static_cast<std::size_t>(i) * (L + 1) + d) * (L + 1) + n];
    if (c.first < c.second)
      c = free_interval(space, o.space, slices[i].x, slices[i].center,
                        level(d, n).height + o.clearance_m);
    return c;
  };
  auto free_width = [&](int i, int d, int n) {
    const auto [left, right] = interval(i, d, n);
    return std::max(0.0, left - right);
  };
  auto passable = [&](int i) {
    Slice& sl = slices[i];
    if (sl.passable < 0) {
      sl.passable = 0;
      for (int d = 0; d <= L && !sl.passable; ++d) {
        for (int n = 0; n <= L && !sl.passable; ++n) {
          const PostureLevel& p = level(d, n);
          if (p.height <= sl.height - o.clearance_m && free_width(i, d, n) - 2 * margin >= p.width)
            sl.passable = 1;
        }
      }
    }
    return sl.passable == 1;
  };
  auto covered = [&](double X, int* i0, int* i1) {  // the slices the robot covers at X
    *i0 = std::clamp(static_cast<int>(std::floor((X + back_ - x_first) / res)), 0, n_slices - 1);
    *i1 = std::clamp(static_cast<int>(std::ceil((X + front_ - x_first) / res)), 0, n_slices - 1);
  };
  auto allowed_height = [&](double X) {
    int i0, i1;
    covered(X, &i0, &i1);
    double a = std::numeric_limits<double>::infinity();
    for (int i = i0; i <= i1; ++i) a = std::min(a, slices[i].height - o.clearance_m);
    return a;
  };
  auto allowed_width = [&](double X, int d, int n, double* center) {
    int i0, i1;
    covered(X, &i0, &i1);
    double w = std::numeric_limits<double>::infinity();
    for (int i = i0; i <= i1; ++i) {
      const double f = free_width(i, d, n) - 2 * margin;
      if (f < w) {
        w = f;
        if (center) {
          const auto [left, right] = interval(i, d, n);
          *center = left > right ? 0.5 * (left + right) : slices[i].center;
        }
      }
    }
    return w;
  };

  // The first slice ahead that no posture passes: the robot stops short of it.
  int i_block = -1;
  for (int i = 0; i < n_slices && i_block < 0; ++i) {
    if (slices[i].x >= x_start + front_ && !passable(i)) i_block = i;
  }
  double X_limit = o.goal_x_m;
  if (i_block >= 0)
    X_limit = std::min(X_limit, slices[i_block].x - 0.5 * res - front_ - o.safe_distance_m);

  StepPlan out;
  for (const Slice& sl : slices) {
    if (sl.x < x_start || sl.x > x_plan_end) continue;
    const int i = static_cast<int>(&sl - slices.data());
    out.profile.push_back({sl.x, sl.height, free_width(i, state.duck, state.narrow)});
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
    s.free_height = allowed_height(X_end) + o.clearance_m;
    s.free_width = allowed_width(X_end, p.duck, p.narrow, nullptr) + 2 * margin;
    out.steps.push_back(s);
    feet[moving] = s.spec.to;
    moving = 1 - moving;
  };
  auto feet_together = [&]() {
    const Eigen::Vector3d& support = feet[1 - moving];
    const double side = moving == 0 ? 0.5 : -0.5;
    if (std::abs(feet[moving].x() - support.x()) > 1e-6)
      add_step(support.x(), y + side * o.foot_spacing_m, level(d, n), support.x(), y);
  };
  const double X_reach = std::min(x_plan_end, X_limit);  // positions the rates look at
  // The room a robot standing at y across the path has: the smallest slack between its
  // silhouette (left and right of the path line, which a twisted, bent trunk makes
  // asymmetric) with the margins and the edges of the interval holding it.
  auto lateral_slack = [&](double Xp, double yp, int dd, int nn) {
    int i0, i1;
    covered(Xp, &i0, &i1);
    const PostureLevel& p = level(dd, nn);
    double w = std::numeric_limits<double>::infinity();
    for (int i = i0; i <= i1; ++i) {
      const auto [left, right] = interval(i, dd, nn);
      w = std::min(w, std::min(left - (yp + p.left) - margin, (yp + p.right) - right - margin));
    }
    return w;
  };

  // Steps that do not advance (sideways into an opening) are few; a plan has at most this many.
  const int max_steps =
      static_cast<int>(std::ceil(o.planning_length_m / (0.5 * o.low_step_length_m))) + 4;
  int in_place = 0;
  for (int guard = 0; guard < max_steps && in_place < 3; ++guard) {
    if (X >= o.goal_x_m - 0.02) {
      out.goal_reached = true;
      feet_together();
      break;
    }
    if (i_block >= 0 && X_limit < o.goal_x_m && X >= X_limit - 0.02) {
      out.stop = true;
      const int i = i_block;
      out.stop_reason = "no posture passes at x = " + mm(slices[i].x) + " m: free height " +
                        mm(slices[i].height) + " m, free width " + mm(free_width(i, L, L)) +
                        " m at the lowest posture's height; the lowest posture is " + mm(h_min) +
                        " m high, the narrowest " + mm(w_min) + " m wide, with clearance " +
                        mm(o.clearance_m) + " m and sway " + mm(o.lateral_sway_m) + " m a side";
      feet_together();
      break;
    }
    if (X >= x_plan_end - 1e-9) break;
    const PostureLevel& now = level(d, n);
    const double support_x = feet[1 - moving].x();
    double s = now.step_length;
    double X_next = X;
    int d_next = d;
    for (int pass = 0; pass < 2; ++pass) {
      // A stop ahead: the foot lands no further than where the robot will stand.
      const double X_max =
          i_block >= 0 && X_limit < o.goal_x_m ? 0.5 * (X_limit + support_x) : o.goal_x_m;
      X_next = std::clamp(support_x + 0.5 * s, X, std::max(X, X_max));
      const double dx = X_next - X;
      // The smallest rate of height change that fits everything ahead in the planning space.
      double rate = 0;
      for (const Slice& sl : slices) {
        if (sl.x <= X + 1e-9 || sl.x > X_reach) continue;
        rate = std::max(rate, (now.height - allowed_height(sl.x)) / (sl.x - X));
      }
      double h_target;
      if (rate > 0) {
        h_target = now.height - rate * dx;
      } else {  // up again, no faster than rise_rate, and never above what the space ahead allows
        h_target = std::min(level(0, n).height, now.height + o.rise_rate * dx);
        for (const Slice& sl : slices) {
          if (sl.x < X_next || sl.x > X_reach) continue;
          h_target = std::min(h_target, allowed_height(sl.x));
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
    // The widest width at that height, and the posture that fits it.
    const double dx = X_next - X;
    double rate_w = 0, tightest = std::numeric_limits<double>::infinity(), center = y;
    // At each position, the width at the height the robot will have there (no higher than
    // the space allows, no higher than the next step's).
    auto duck_at = [&](double Xp) {
      const double h = allowed_height(Xp);
      int k = d_next;
      while (k < L && level(k, n).height > h) ++k;
      return k;
    };
    for (const Slice& sl : slices) {
      if (sl.x <= X + 1e-9 || sl.x > X_reach) continue;
      double c = y;
      const double b = allowed_width(sl.x, duck_at(sl.x), n, &c);
      if (b < tightest - 1e-9) {
        tightest = b;
        center = c;
      }
      rate_w = std::max(rate_w, (now.width - b) / (sl.x - X));
    }
    double w_target = rate_w > 0 ? now.width - rate_w * dx
                                 : std::min(level(d_next, 0).width, now.width + o.rise_rate * dx);
    if (rate_w <= 0) {
      for (const Slice& sl : slices) {
        if (sl.x < X_next || sl.x > X_reach) continue;
        w_target = std::min(w_target, allowed_width(sl.x, duck_at(sl.x), n, nullptr));
      }
    }
    int n_next = L;
    for (int k = 0; k <= L; ++k) {
      if (level(d_next, k).width <= w_target + 1e-9) {
        n_next = k;
        break;
      }
    }
    // Sideways towards the middle of the tightest opening ahead.
    double y_next = std::isfinite(tightest)
                        ? y + std::clamp(center - y, -o.max_lateral_step_m, o.max_lateral_step_m)
                        : y;
    // Quantised levels and the rates' sampling: make sure the posture fits where the step ends,
    // and that the robot, where it stands across the path, is inside the free interval; if it is
    // not, the step only moves it sideways.
    while (d_next < L && level(d_next, n_next).height > allowed_height(X_next)) ++d_next;
    while (n_next < L &&
           level(d_next, n_next).width > allowed_width(X_next, d_next, n_next, nullptr)) {
      ++n_next;
    }
    // Where the robot stands across the path it must be inside the free interval: off the
    // opening's middle a narrower or lower posture may still fit; if none does, the step only
    // moves it sideways.
    auto fit_at = [&](double Xp, double yp, bool change, int* dd, int* nn) {
      const double h = allowed_height(Xp);
      for (int a = *dd; a <= (change ? L : *dd); ++a) {
        for (int b = *nn; b <= (change ? L : *nn); ++b) {
          const PostureLevel& p = level(a, b);
          if (p.height <= h && lateral_slack(Xp, yp, a, b) >= 0) {
            *dd = a;
            *nn = b;
            return true;
          }
        }
      }
      return false;
    };
    // Towards the tightest opening ahead, as far as the robot still fits where the step ends, or
    // towards the middle of the free space it will cover half a step further on (a step that
    // cannot advance, the trailing foot catching up, looks there first); the posture as planned
    // if it can, otherwise lower or narrower.
    const double X_look = std::max(X_next, X + 0.5 * level(d_next, n_next).step_length);
    double middle = y;
    {
      int i0, i1;
      covered(X_look, &i0, &i1);
      double lo = -std::numeric_limits<double>::infinity(), hi = -lo;
      for (int i = i0; i <= i1; ++i) {
        const auto [left, right] = interval(i, d_next, n_next);
        hi = std::min(hi, left);
        lo = std::max(lo, right);
      }
      const PostureLevel& p = level(d_next, n_next);
      if (hi > lo) middle = 0.5 * (hi + lo) - 0.5 * (p.left + p.right);
    }
    const double y_middle = y + std::clamp(middle - y, -o.max_lateral_step_m, o.max_lateral_step_m);
    const bool advances = X_next > X + 1e-9;
    bool fits = false;
    for (int change = 0; change < 2 && !fits; ++change) {
      for (double f : {-1.0, 1.0, 0.75, 0.5, 0.25, 0.0, -2.0}) {
        if ((f == -1.0 && advances) || (f == -2.0 && !advances)) continue;
        const double yc = f >= 0 ? y + f * (y_next - y) : y_middle;
        int a = d_next, b = n_next;
        if (fit_at(X_next, yc, change == 1, &a, &b)) {
          y_next = yc;
          d_next = a;
          n_next = b;
          fits = true;
          break;
        }
      }
    }
    if (fits && 2 * (X_next - support_x) > level(d_next, n_next).step_length + 1e-9) {
      // A lower posture takes shorter steps.
      X_next = std::max(X, support_x + 0.5 * level(d_next, n_next).step_length);
      int a = d_next, b = n_next;
      fits = fit_at(X_next, y_next, false, &a, &b);
    }
    if (!fits) {  // in place, sideways if that fits, and no higher or wider than now
      X_next = X;
      int a = std::min(d, d_next), b = std::min(n, n_next);
      if (fit_at(X, y_middle, true, &a, &b)) {
        d_next = a;
        n_next = b;
        y_next = y_middle;
      } else {  // nothing fits there either: stay as it is
        d_next = d;
        n_next = n;
        y_next = y;
      }
    }
    const double side = moving == 0 ? 0.5 : -0.5;
    const double foot_x = 2 * X_next - support_x;
    add_step(foot_x, y_next + side * o.foot_spacing_m, level(d_next, n_next), X_next, y_next);
    in_place = X_next > X + 1e-6 ? 0 : in_place + 1;
    X = X_next;
    y = y_next;
    d = d_next;
    n = n_next;
  }
  return out;
}

}  // namespace gridwalk::loco
