// StepPlanner::plan: the steps of one plan, taken one at a time along the lateral path.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "gridwalk/loco/step_planner.hpp"

namespace gridwalk::loco {

// One plan's walk: where the robot stands (its soles, the one that moves next, its posture
// levels), the steps added so far, and the decision for the next one.
class StepPlanner::Walk {
 public:
  Walk(const StepPlanner& planner, const PlannerState& state, const FreeSpaceGrid& space,
       const SliceProfile& profile, StepPlan* out);
  // Adds steps until the plan ends: at the goal, holding, stopped, at the planning space's end.
  void run();

 private:
  // A step's end: the mid-soles point and the posture levels.
  struct Next {
    double x = 0, y = 0;
    int d = 0, n = 0;
  };
  // Where the steps may go: short of a block (stop), where the robot holds to look (hold).
  void set_ends(const PlannerState& state);
  // The movable space along the path (StepPlan::profile) and the stations the rates look at.
  void record_profile();
  void find_stations();
  // Whether the plan ends where the robot stands (adding the steps that end it).
  bool ends_here();
  // The step ahead's length and levels from the rates (paper IV-B).
  Next levels_ahead() const;
  // The step ahead along the path, as far as a step may move sideways; where the posture does
  // not fit there, part of the way, then lower or narrower postures.
  bool step_ahead(Next* next);
  // Else a step in place toward the path half a step on; false (and the plan stopped) where
  // none fits.
  bool step_in_place(Next* next);
  bool posture_in_place(const Next& next, double X_look, double y_side, Next* in_place);
  void stop_here(double X_look, double y_side);

  void add_step(double foot_x, double foot_y, const PostureLevel& p, double X_end, double y_end);
  double reachable_by(int mover, double target) const;
  double reachable(double target) const { return reachable_by(moving_, target); }
  int behind() const;
  bool feet_together(bool check);
  double together_y() const { return reachable_by(behind(), y_); }
  bool fits_on_the_way(double Xp, double yp, int dd, int nn, double offset) const;
  bool stands_here() const;
  bool fit_at(double Xp, double yp, int change, int* dd, int* nn);

  const StepPlanner& planner_;
  const PlannerOptions& o_;
  const FreeSpaceGrid& space_;
  const SliceProfile& profile_;
  StepPlan& out_;
  const LateralPath& path_;
  double x_start_ = 0, x_plan_end_ = 0;
  double X_limit_ = 0;  // short of a block, else the goal's x
  bool stops_ = false;
  double X_hold_ = std::numeric_limits<double>::infinity();
  bool holds_ = false;
  double X_walk_ = 0;   // where the steps end
  double X_reach_ = 0;  // positions the rates look at
  std::vector<PathStation> stations_;  // how the robot fits along the path, slice by slice
  Eigen::Vector3d feet_[2];            // 0 left, 1 right
  int moving_ = 0;
  int d_ = 0, n_ = 0;
  double X_ = 0, y_ = 0;
  // Where a step's posture stands at its end but the way there does not: that posture (the
  // robot changes to it in place first).
  int want_d_ = -1, want_n_ = -1;
};

std::optional<StepPlanner> StepPlanner::relieved(const PlannerState& state,
                                                 const SliceProfile& profile) const {
  const PlannerOptions& o = options_;
  if (o.recovery_clearance_m <= 0) return std::nullopt;
  const double x = 0.5 * (state.left.x() + state.right.x());
  const double y = 0.5 * (state.left.y() + state.right.y());
  const double offset =
      std::abs((state.next_foot == Foot::kLeft ? state.right : state.left).y() - y);
  const Eigen::Vector2d here(x, y);
  if (fits(profile, x, y, state.duck, state.narrow, here, offset)) return std::nullopt;
  const double most = std::min(o.recovery_clearance_m, o.clearance_m);
  StepPlanner relaxed = *this;
  relaxed.options_.recovery_clearance_m = 0;
  for (double relief = 0.005; relief <= most + 1e-9; relief += 0.005) {
    relaxed.options_.clearance_m = o.clearance_m - relief;
    if (relaxed.fits(profile, x, y, state.duck, state.narrow, here, offset)) return relaxed;
  }
  return std::nullopt;
}

StepPlan StepPlanner::plan(const PlannerState& state, const FreeSpaceGrid& space) const {
  space.validate();
  const PlannerOptions& o = options_;
  const double x_start = 0.5 * (state.left.x() + state.right.x());
  const double y_start = 0.5 * (state.left.y() + state.right.y());
  const double x_path_end =
      std::max(x_start, std::min(x_start + std::max(o.lookahead_m, o.planning_length_m),
                                 o.goal_x_m + o.path_station_m));
  const SliceProfile profile(space, o.space, x_start + back_,
                             x_path_end + front_ + o.safe_distance_m + o.step_length_m);
  // Standing nearer the bounds than the clearance already: planned with the clearance it has.
  if (const std::optional<StepPlanner> relaxed = relieved(state, profile))
    return relaxed->plan(state, space);
  StepPlan out;
  out.path = lateral_path(profile, x_start, y_start, x_path_end);
  Walk(*this, state, space, profile, &out).run();
  return out;
}

StepPlanner::Walk::Walk(const StepPlanner& planner, const PlannerState& state,
                        const FreeSpaceGrid& space, const SliceProfile& profile, StepPlan* out)
    : planner_(planner),
      o_(planner.options_),
      space_(space),
      profile_(profile),
      out_(*out),
      path_(out->path),
      feet_{state.left, state.right},
      moving_(state.next_foot == Foot::kLeft ? 0 : 1),
      d_(state.duck),
      n_(state.narrow) {
  x_start_ = 0.5 * (state.left.x() + state.right.x());
  X_ = x_start_;
  y_ = 0.5 * (state.left.y() + state.right.y());
  x_plan_end_ = x_start_ + o_.planning_length_m;
  set_ends(state);
  record_profile();
  find_stations();
}

void StepPlanner::Walk::set_ends(const PlannerState& state) {
  // A block ahead: the robot stops short of it, the safe distance away.
  X_limit_ = o_.goal_x_m;
  if (path_.blocked)
    X_limit_ = std::min(X_limit_, path_.block_x - 0.5 * space_.resolution - planner_.front_ -
                                      o_.safe_distance_m);
  stops_ = X_limit_ < o_.goal_x_m;
  // Before walking up to it, the robot holds where it still sees the blocked place (if it is not
  // nearer already): the nearest cell a posture at block_x needs, as far back as its reach.
  if (path_.blocked && state.observe && o_.observe_distance_m > 0)
    X_hold_ = path_.block_x + planner_.back_ - o_.observe_distance_m;
  // (Where a step took it a little past that, it holds where it is.)
  holds_ = X_hold_ < X_limit_ && x_start_ <= X_hold_ + o_.observe_window_m;
  X_walk_ = holds_ ? X_hold_ : X_limit_;
  X_reach_ = std::min(x_plan_end_, X_limit_);
}

void StepPlanner::Walk::record_profile() {
  const double height = planner_.level(d_, n_).height + o_.clearance_m;
  for (int i = profile_.slice_after(x_start_); i < profile_.slices(); ++i) {
    const double xi = profile_.x(i);
    if (xi > x_plan_end_) break;
    ProfilePoint pt;
    pt.x = xi;
    pt.y = path_.y_at(xi);
    const ColumnEnvelope& e = profile_.envelope(i, i);
    pt.free_height = e.lowest(pt.y - 0.5 * planner_.w_min_, pt.y + 0.5 * planner_.w_min_);
    const auto [left, right] = e.run(pt.y, pt.y, height);
    pt.left = left;
    pt.right = right;
    pt.free_width = std::max(0.0, left - right);
    out_.profile.push_back(pt);
  }
}

void StepPlanner::Walk::find_stations() {
  for (int i = profile_.slice_after(x_start_); i < profile_.slices(); ++i) {
    const double xi = profile_.x(i);
    if (xi > X_reach_) break;
    const double yi = path_.y_at(xi);
    const PostureFit f = planner_.fit(profile_, xi, yi);
    if (f.fits) stations_.push_back({xi, yi, f});
  }
}

void StepPlanner::Walk::run() {
  const int max_steps =
      static_cast<int>(std::ceil(o_.planning_length_m / (0.5 * o_.low_step_length_m))) + 4;
  int in_place = 0;
  for (int guard = 0; guard < max_steps && in_place < o_.max_in_place_steps; ++guard) {
    if (ends_here()) break;
    Next next = levels_ahead();
    const Next ahead = next;
    if (!step_ahead(&next)) {
      if (guard == 0 && ahead.x > X_ + 1e-9) {
        const double y_path = path_.y_at(ahead.x);
        out_.advance_reason = planner_.advance_reason(
            profile_, space_, X_, y_, d_, n_, std::abs(feet_[1 - moving_].y() - y_), ahead.x,
            y_path, reachable(y_path), ahead.d);
      }
      if (!step_in_place(&next)) break;  // stopped
    }
    const double support_x = feet_[1 - moving_].x();
    add_step(2 * next.x - support_x, 2 * next.y - feet_[1 - moving_].y(),
             planner_.level(next.d, next.n), next.x, next.y);
    in_place = next.x > X_ + 1e-6 ? 0 : in_place + 1;
    X_ = next.x;
    y_ = next.y;
    d_ = next.d;
    n_ = next.n;
  }
}

bool StepPlanner::Walk::ends_here() {
  // At the goal: where the robot will stand with its soles side by side is within the
  // tolerance of the goal's line, and the steps there fit (else it sidesteps toward the line
  // in place).
  if (X_ >= o_.goal_x_m - o_.goal_tolerance_m &&
      std::abs(together_y() - o_.goal_y_m) <= o_.goal_lateral_tolerance_m && feet_together(true)) {
    out_.goal_reached = true;
    return true;
  }
  if (holds_ && X_ >= std::max(X_hold_, x_start_) - o_.goal_tolerance_m) {
    // Stepping in place, as many steps as a plan that cannot advance takes.
    out_.hold = true;
    for (int k = 0; k < o_.max_in_place_steps; ++k)
      add_step(feet_[moving_].x(), feet_[moving_].y(), planner_.level(d_, n_), X_, y_);
    return true;
  }
  if (stops_ && X_ >= X_limit_ - o_.goal_tolerance_m) {
    out_.stop = true;
    out_.stop_reason = planner_.blocked_reason(profile_, space_, path_);
    feet_together(true);  // where those steps fit (see stop_here)
    return true;
  }
  return X_ >= x_plan_end_ - 1e-9;
}

StepPlanner::Walk::Next StepPlanner::Walk::levels_ahead() const {
  const double support_x = feet_[1 - moving_].x();
  // The steps end at the goal's x or short of a stop.
  const double X_max = stops_ || holds_ ? 0.5 * (X_walk_ + support_x) : o_.goal_x_m;
  const StepLevels l = planner_.step_levels(stations_, X_, d_, n_, support_x, X_max, X_reach_);
  return {l.x_next, y_, l.duck, l.narrow};
}

bool StepPlanner::Walk::step_ahead(Next* next) {
  const double support_x = feet_[1 - moving_].x();
  const double y_path = reachable(path_.y_at(next->x));
  const bool advances = next->x > X_ + 1e-9;
  bool fitted = false;
  want_d_ = want_n_ = -1;
  for (std::size_t k = 0; k < o_.lateral_fractions.size() && !fitted && advances; ++k) {
    const double yc = y_ + o_.lateral_fractions[k] * (y_path - y_);
    for (int change = 0; change < 3 && !fitted; ++change) {
      int a = next->d, b = next->n;
      if (fit_at(next->x, yc, change, &a, &b)) {
        next->y = yc;
        next->d = a;
        next->n = b;
        fitted = true;
      }
    }
  }
  if (fitted && 2 * (next->x - support_x) > planner_.level(next->d, next->n).step_length + 1e-9) {
    // A lower posture takes shorter steps.
    next->x = std::max(X_, support_x + 0.5 * planner_.level(next->d, next->n).step_length);
    int a = next->d, b = next->n;
    fitted = fit_at(next->x, next->y, 0, &a, &b);
  }
  return fitted;
}

bool StepPlanner::Walk::step_in_place(Next* next) {
  next->x = X_;
  const double X_look = X_ + 0.5 * planner_.level(next->d, next->n).step_length;
  // At the goal's x, toward the goal's line.
  const double y_side =
      reachable(X_ >= o_.goal_x_m - o_.goal_tolerance_m ? o_.goal_y_m : path_.y_at(X_look));
  Next in_place;
  if (!posture_in_place(*next, X_look, y_side, &in_place)) {
    stop_here(X_look, y_side);
    return false;
  }
  next->d = in_place.d;
  next->n = in_place.n;
  next->y = in_place.y;
  return true;
}

bool StepPlanner::Walk::posture_in_place(const Next& next, double X_look, double y_side,
                                         Next* in_place) {
  // First down in place to what the step ahead needs where only the way there did not fit
  // (check_transitions); else no higher or wider than now.
  int a = want_d_, b = want_n_;
  double y_in_place = y_side;
  bool ok = false;
  if (want_d_ >= 0 && (a != d_ || b != n_)) {
    ok = fit_at(X_, y_side, 0, &a, &b);
    if (!ok && std::abs(y_side - y_) > 1e-9) {  // without the sidestep
      ok = fit_at(X_, y_, 0, &a, &b);
      if (ok) y_in_place = y_;
    }
  }
  // Up in place first where the path's place half a step on holds only a higher posture than
  // now (the lower ones are too wide there: a narrow passage after a low one), if it stands
  // here: walking, the robot rises only as it advances, and it cannot advance.
  const double y_look = path_.y_at(X_look);
  if (!ok && d_ > 0 && !planner_.fit(profile_, X_look, y_look, d_, 0).fits) {
    for (int k = d_ - 1; k >= 0 && !ok; --k) {  // the least rise that stands there
      const PostureFit ahead = planner_.fit(profile_, X_look, y_look, k, 0);
      if (!ahead.fits) continue;
      a = ahead.duck;
      b = ahead.narrow;
      ok = fit_at(X_, y_side, 0, &a, &b);
    }
  }
  if (!ok) {
    a = std::min(d_, next.d);
    b = std::min(n_, next.n);
    ok = fit_at(X_, y_side, 1, &a, &b);
  }
  if (!ok && (std::abs(y_side - y_) > 1e-9 || a != d_ || b != n_)) {
    // The posture it stands in, where it stands (changing it, or sidestepping, did not stand on
    // the way).
    a = d_;
    b = n_;
    ok = fit_at(X_, y_, 0, &a, &b);
    if (ok) y_in_place = y_;
  }
  // Where the robot's own place is tighter than the clearance: another width in place (the
  // widths' extents either side differ), else a sidestep out of it, a cell at a time either
  // way, in any width and no more than relax_levels higher.
  for (int k = 0; !ok && k <= 3 && !stands_here(); ++k) {
    for (const double side : {1.0, -1.0}) {
      const double yk = k == 0 ? y_ : reachable(y_ + side * k * space_.resolution);
      a = d_;
      b = n_;
      if ((k == 0 || std::abs(yk - y_) > 1e-9) && fit_at(X_, yk, 2, &a, &b)) {
        ok = true;
        y_in_place = yk;
        break;
      }
    }
  }
  *in_place = {X_, y_in_place, a, b};
  return ok;
}

void StepPlanner::Walk::stop_here(double X_look, double y_side) {
  // Nothing fits there either: the robot stops where it stands.
  out_.stop = true;
  if (path_.blocked && X_look + planner_.front_ >= path_.block_x) {
    out_.stop_reason = planner_.blocked_reason(profile_, space_, out_.path);
  } else {  // the path goes on: what fails is where the robot stands
    if (!path_.blocked)
      planner_.find_block(profile_, X_ + planner_.core_front_ + 0.5 * space_.resolution,
                          X_look + planner_.front_, &out_.path);
    out_.stop_reason = planner_.stuck_reason(profile_, X_, y_, d_, n_, X_look, y_side,
                                             std::abs(feet_[1 - moving_].y() - y_));
  }
  // The soles come side by side only where those steps fit: here nothing does, and a sole
  // brought forward beside the other may meet what stopped the robot.
  feet_together(true);
}

void StepPlanner::Walk::add_step(double foot_x, double foot_y, const PostureLevel& p,
                                 double X_end, double y_end) {
  PlannedStep s;
  s.spec.foot = moving_ == 0 ? Foot::kLeft : Foot::kRight;
  s.spec.to = Eigen::Vector3d(foot_x, foot_y, 0);
  s.spec.waist_height = p.walk_height;
  s.spec.single_support_s = o_.single_support_s;
  s.spec.double_support_s = o_.double_support_s;
  s.spec.upper_body = p.upper;
  s.duck = p.duck;
  s.narrow = p.narrow;
  s.x = X_end;
  s.y = y_end;
  s.robot_width = p.width;
  s.robot_height = p.height;
  // The band as the step was checked: the sway toward the support sole.
  const auto [b_right, b_left] =
      planner_.band(p, y_end, y_end, std::abs(feet_[1 - moving_].y() - y_end));
  const Room r = planner_.room(profile_, p, X_end, X_end, b_right, b_left);
  s.free_height = r.free_height;
  s.free_left = r.left;
  s.free_right = r.right;
  s.free_width = std::max(0.0, r.left - r.right);
  out_.steps.push_back(s);
  feet_[moving_] = s.spec.to;
  moving_ = 1 - moving_;
}

// The mid-soles y nearest to `target` that sole `mover` can land for (its spacing from the
// other, the support sole, between the closest and the widest); where the target is where the
// robot stands, the sole goes back to the usual spacing about it.
double StepPlanner::Walk::reachable_by(int mover, double target) const {
  const double support_y = feet_[1 - mover].y();
  const double out_sign = mover == 0 ? 1.0 : -1.0;  // the left sole lands to the left
  const double aim = std::abs(target - y_) < o_.straight_tolerance_m
                         ? target + 0.5 * out_sign * o_.foot_spacing_m
                         : 2 * target - support_y;
  const double spacing =
      std::clamp(out_sign * (aim - support_y), planner_.min_spacing_, planner_.max_spacing_);
  return support_y + 0.5 * out_sign * spacing;
}

// The sole that comes beside the other: the one behind.
int StepPlanner::Walk::behind() const {
  return feet_[moving_].x() > feet_[1 - moving_].x() + 1e-6 ? 1 - moving_ : moving_;
}

// Standing: the sole behind comes beside the one ahead (the robot does not step back: a moving
// sole ahead of the other steps in place first), at the usual spacing about where the robot
// stands if the spacing allows. `check`: only if each of those steps fits, with the upper body
// swaying toward its support sole (returns whether they do; nothing is added otherwise).
bool StepPlanner::Walk::feet_together(bool check) {
  const PostureLevel& p = planner_.level(d_, n_);
  const Eigen::Vector2d here(X_, y_);
  const int mover = behind();
  const bool in_place = mover != moving_;
  const Eigen::Vector3d support = feet_[1 - mover];
  const double y_end = reachable_by(mover, y_);
  const double foot_y = 2 * y_end - support.y();
  const bool moves =
      std::abs(feet_[mover].x() - support.x()) > 1e-6 || std::abs(feet_[mover].y() - foot_y) > 1e-6;
  if (check) {
    if (in_place && !planner_.fits(profile_, X_, y_, p.duck, p.narrow, here,
                                   std::abs(feet_[mover].y() - y_)))
      return false;
    if (moves && !planner_.fits(profile_, support.x(), y_end, p.duck, p.narrow, here,
                                std::abs(support.y() - y_end)))
      return false;
  }
  if (in_place) add_step(feet_[moving_].x(), feet_[moving_].y(), p, X_, y_);
  if (moves) add_step(support.x(), foot_y, p, support.x(), y_end);
  return true;
}

// Whether the way from where the robot stands (X_, y_ in d_, n_) to (Xp, yp) in (dd, nn) holds
// the postures between: the upper body changes over the whole step (the arms fold, the trunk
// turns, the waist goes up or down), so half way it is the posture between the two (its levels
// rounded toward the one it started in), which must stand over that half too (else the robot
// changes in place first), sidestepping as well; with check_transitions, at each quarter of the
// way the posture between them (rounded toward the one it starts in) stands over the quarter
// before it.
bool StepPlanner::Walk::fits_on_the_way(double Xp, double yp, int dd, int nn,
                                        double offset) const {
  const bool moves = Xp > X_ + 1e-9 || std::abs(yp - y_) > 1e-9;
  if (o_.check_start_posture && moves && (dd != d_ || nn != n_)) {
    const int dm = d_ + (dd - d_) / 2, nm = n_ + (nn - n_) / 2;  // (integer division: toward d, n)
    if (!planner_.fits(profile_, 0.5 * (X_ + Xp), 0.5 * (y_ + yp), dm, nm,
                       Eigen::Vector2d(X_, y_), offset))
      return false;
  }
  // In place the robot only moves between the two (down from the one it stands in).
  if (!o_.check_transitions || Xp <= X_ + 1e-9) return true;
  Eigen::Vector2d from(X_, y_);
  for (const double u : {0.25, 0.5, 0.75}) {
    const double xu = X_ + u * (Xp - X_), yu = y_ + u * (yp - y_);
    const int du = d_ + static_cast<int>(std::trunc(u * (dd - d_)));
    const int nu = n_ + static_cast<int>(std::trunc(u * (nn - n_)));
    if (!planner_.fits(profile_, xu, yu, du, nu, from, offset)) return false;
    from = Eigen::Vector2d(xu, yu);
  }
  return true;
}

// Whether the posture the robot stands in stands where it is (it may not: the soles land a
// centimetre off the plan, the estimate moves, the map's edges come nearer with more views).
bool StepPlanner::Walk::stands_here() const {
  return planner_.fits(profile_, X_, y_, d_, n_, Eigen::Vector2d(X_, y_),
                       std::abs(feet_[1 - moving_].y() - y_));
}

// Whether a posture stands at (Xp, yp), from where the robot stands on: with change 0 (dd, nn)
// itself; 1, it or a lower or narrower one; 2, any width up to relax_levels higher (the one
// found is put in dd, nn). The posture is taken on during the step: it must stand from where
// the step starts, with the upper body swaying toward the support sole, and so must the
// postures on the way. Where the robot's own place is tighter than the clearance, from half way
// on (as the lateral path's stations): the robot stands there already, and steps out of it.
bool StepPlanner::Walk::fit_at(double Xp, double yp, int change, int* dd, int* nn) {
  Eigen::Vector2d from(X_, y_);
  if (!stands_here()) from = 0.5 * (from + Eigen::Vector2d(Xp, yp));
  const double support_y = feet_[1 - moving_].y();
  const double offset = std::max(std::abs(support_y - y_), std::abs(support_y - yp));
  if (change == 0) {
    if (!planner_.fits(profile_, Xp, yp, *dd, *nn, from, offset)) return false;
    if (fits_on_the_way(Xp, yp, *dd, *nn, offset)) return true;
    if (want_d_ < 0 && Xp > X_ + 1e-9) {
      want_d_ = *dd;
      want_n_ = *nn;
    }
    return false;
  }
  const PostureFit f =
      change == 1
          ? planner_.fit(profile_, Xp, yp, *dd, *nn, from, offset)
          : planner_.fit(profile_, Xp, yp, std::max(0, *dd - o_.relax_levels), 0, from, offset);
  if (!f.fits) return false;
  if (!fits_on_the_way(Xp, yp, f.duck, f.narrow, offset)) {
    if (want_d_ < 0) {  // the posture to change to in place first
      want_d_ = f.duck;
      want_n_ = f.narrow;
    }
    return false;
  }
  *dd = f.duck;
  *nn = f.narrow;
  return true;
}

}  // namespace gridwalk::loco
