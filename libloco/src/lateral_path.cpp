// StepPlanner::lateral_path: dynamic programming over stations along the path and places across
// the profile's width.
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "gridwalk/loco/step_planner.hpp"

namespace gridwalk::loco {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::size_t u(int j) { return static_cast<std::size_t>(j); }

}  // namespace

// The search: stations dx apart from x on; places across every column's width from the robot's
// y over the grid's width (so that a straight path stays where the robot is). A place's cost is
// the cheapest way into it: from a place of the station before (walking), or from a place beside
// it at the same station (sidestepping in place).
class StepPlanner::PathSearch {
 public:
  PathSearch(const StepPlanner& planner, const SliceProfile& profile, double x, double y,
             double x_end);
  LateralPath run();

 private:
  double y_of(int j) const { return y_ + (m_lo_ + j) * res_; }
  // Station 0: where the robot stands, it may sidestep first.
  void start();
  // Station k's costs from station k - 1's; false where no place there is reached.
  bool advance(int k);
  // The cheapest place before whose way to place j (posture f there) the robot stands over:
  // going across, the posture there over the box it sweeps to half way, and the posture here
  // over the box from half way on (as the steps, 0.15 - 0.25 m long, sweep the box each
  // covers); -1 where none. Its cost in *best.
  int way_in(double X, int j, const PostureFit& f, double* best) const;
  // What a station at place y in posture f costs beyond the way there, the lead at lead_y.
  double stage_cost(double y, double lead_y, const PostureFit& f) const;
  // Sidesteps along the open places of one station, both ways.
  void sidesteps(std::vector<double>* c, const std::vector<char>& open,
                 std::vector<int>* beside) const;
  // The cheapest end at the furthest station reached, with what coming back to the goal's line
  // from there costs at the steepest slope.
  int cheapest_end() const;
  // The stations from the robot to that end.
  void trace_back(LateralPath* out) const;

  const StepPlanner& planner_;
  const PlannerOptions& o_;
  const SliceProfile& profile_;
  double x_ = 0, y_ = 0;
  double res_ = 0, slope_max_ = 0, dx_ = 0, side_cost_ = 0;
  int reach_ = 0;  // columns a station at the steepest
  int K_ = 0;      // stations
  int m_lo_ = 0, J_ = 0, j_start_ = 0;
  std::vector<double> cost_, next_;
  // The postures at each place of the station before and of this one.
  std::vector<PostureFit> before_, here_;
  // The way into each place, per station: from (the place before), side (the place beside,
  // sidestepping; >= 0).
  std::vector<std::vector<int>> from_, side_;
  int k_reach_ = 0;
};

LateralPath StepPlanner::lateral_path(const SliceProfile& profile, double x, double y,
                                      double x_end) const {
  return PathSearch(*this, profile, x, y, x_end).run();
}

StepPlanner::PathSearch::PathSearch(const StepPlanner& planner, const SliceProfile& profile,
                                    double x, double y, double x_end)
    : planner_(planner), o_(planner.options_), profile_(profile), x_(x), y_(y) {
  res_ = profile.resolution();
  slope_max_ = std::min(o_.max_path_slope, planner.max_lateral_step_ / o_.step_length_m);
  // At the steepest, path_slope_columns columns a station: slopes in between cost less.
  reach_ = o_.path_slope_columns;
  dx_ = std::max(o_.path_station_m, reach_ * res_ / slope_max_);
  K_ = std::max(0, static_cast<int>(std::floor((x_end - x) / dx_ + 1e-9))) + 1;
  side_cost_ = o_.sidestep_weight * res_;
}

LateralPath StepPlanner::PathSearch::run() {
  LateralPath out;
  out.stations.push_back({x_, y_, planner_.fit(profile_, x_, y_)});
  const ColumnEnvelope& e0 = profile_.envelope(0, 0);
  if (e0.columns() == 0) return out;
  m_lo_ = static_cast<int>(std::ceil((e0.y(0) - y_) / res_ - 1e-9));
  const int m_hi = static_cast<int>(std::floor((e0.y(e0.columns() - 1) - y_) / res_ + 1e-9));
  J_ = m_hi - m_lo_ + 1;
  if (J_ <= 0) return out;
  j_start_ = std::clamp(-m_lo_, 0, J_ - 1);
  cost_.assign(u(J_), kInf);
  next_ = cost_;
  before_.assign(u(J_), PostureFit());
  here_ = before_;
  from_.assign(u(K_), {});
  side_.assign(u(K_), {});
  cost_[u(j_start_)] = 0;
  start();
  for (int k = 1; k < K_; ++k) {
    if (!advance(k)) break;
    k_reach_ = k;
  }
  if (k_reach_ > 0) trace_back(&out);
  if (k_reach_ < K_ - 1) {
    const double X_last = x_ + k_reach_ * dx_;
    planner_.find_block(profile_, X_last + planner_.core_front_ + 0.5 * res_,
                        X_last + dx_ + planner_.front_, &out);
  }
  return out;
}

void StepPlanner::PathSearch::start() {
  std::vector<char> open(u(J_), 0);
  for (int j = 0; j < J_; ++j) {
    before_[u(j)] = planner_.fit(profile_, x_, y_of(j));
    open[u(j)] = before_[u(j)].fits;
  }
  open[u(j_start_)] = 1;
  side_[0].assign(u(J_), -1);
  sidesteps(&cost_, open, &side_[0]);
}

bool StepPlanner::PathSearch::advance(int k) {
  const double X = x_ + k * dx_;
  const double lead = planner_.lead_y(X);
  std::vector<int>& back = from_[u(k)];
  std::vector<int>& beside = side_[u(k)];
  back.assign(u(J_), -1);
  beside.assign(u(J_), -1);
  std::fill(next_.begin(), next_.end(), kInf);
  std::vector<char> open(u(J_), 0);
  bool any = false;
  for (int j = 0; j < J_; ++j) {
    const PostureFit f = planner_.fit(profile_, X, y_of(j));
    here_[u(j)] = f;
    if (!f.fits) continue;
    open[u(j)] = 1;
    double best = kInf;
    const int arg = way_in(X, j, f, &best);
    if (arg < 0) continue;
    next_[u(j)] = best + stage_cost(y_of(j), lead, f);
    back[u(j)] = arg;
    any = true;
  }
  if (!any) return false;
  sidesteps(&next_, open, &beside);
  cost_.swap(next_);
  before_.swap(here_);
  return true;
}

int StepPlanner::PathSearch::way_in(double X, int j, const PostureFit& f, double* best) const {
  const double yj = y_of(j);
  std::pair<double, int> ways[2 * kMaxPathSlopeColumns + 1];
  int n_ways = 0;
  for (int jp = std::max(0, j - reach_); jp <= std::min(J_ - 1, j + reach_); ++jp) {
    const double c = cost_[u(jp)];
    if (!std::isfinite(c)) continue;
    const double slope = (j - jp) * res_ / dx_;
    ways[n_ways++] = {c + o_.turn_weight * slope * slope * dx_, jp};
  }
  std::sort(ways, ways + n_ways);
  for (int w = 0; w < n_ways; ++w) {
    const int jp = ways[w].second;
    const PostureFit& fp = before_[u(jp)];
    const Eigen::Vector2d half(X - 0.5 * dx_, 0.5 * (y_of(jp) + yj));
    if (jp == j ||
        (planner_.fits(profile_, half.x(), half.y(), fp.fits ? fp.duck : f.duck,
                       fp.fits ? fp.narrow : f.narrow, Eigen::Vector2d(X - dx_, y_of(jp))) &&
         planner_.fits(profile_, X, yj, f.duck, f.narrow, half))) {
      *best = ways[w].first;
      return jp;
    }
  }
  return -1;
}

double StepPlanner::PathSearch::stage_cost(double y, double lead_y, const PostureFit& f) const {
  return dx_ * (o_.deviation_weight * std::abs(y - lead_y) +
                o_.posture_weight * (f.duck + f.narrow) / (2.0 * o_.levels) +
                o_.margin_weight * std::max(0.0, o_.preferred_slack_m - f.slack) /
                    o_.preferred_slack_m);
}

void StepPlanner::PathSearch::sidesteps(std::vector<double>* c, const std::vector<char>& open,
                                        std::vector<int>* beside) const {
  for (int pass = 0; pass < 2; ++pass) {
    const int step = pass == 0 ? 1 : -1;
    for (int j = pass == 0 ? 1 : J_ - 2; j >= 0 && j < J_; j += step) {
      const int jp = j - step;
      if (!open[u(j)] || !open[u(jp)]) continue;
      if ((*c)[u(jp)] + side_cost_ < (*c)[u(j)]) {
        (*c)[u(j)] = (*c)[u(jp)] + side_cost_;
        (*beside)[u(j)] = jp;
      }
    }
  }
}

int StepPlanner::PathSearch::cheapest_end() const {
  int j = 0;
  double best = kInf;
  const double lead = planner_.lead_y(x_ + k_reach_ * dx_);
  for (int jj = 0; jj < J_; ++jj) {
    const double dy = std::abs(y_of(jj) - lead);
    const double c = cost_[u(jj)] + o_.deviation_weight * dy * dy / (2 * slope_max_) +
                     o_.turn_weight * slope_max_ * dy;
    if (c < best) {
      best = c;
      j = jj;
    }
  }
  return j;
}

void StepPlanner::PathSearch::trace_back(LateralPath* out) const {
  int j = cheapest_end();
  std::vector<std::vector<int>> places(u(k_reach_) + 1);
  for (int k = k_reach_; k >= 1; --k) {
    std::vector<int>& p = places[u(k)];
    p.push_back(j);
    while (side_[u(k)][u(j)] >= 0) {
      j = side_[u(k)][u(j)];
      p.push_back(j);
    }
    j = from_[u(k)][u(j)];
  }
  // The sidestep where the robot stands, if any.
  int j0 = j;
  while (side_[0][u(j0)] >= 0) j0 = side_[0][u(j0)];
  if (j != j0) out->stations.push_back({x_, y_of(j), planner_.fit(profile_, x_, y_of(j))});
  for (int k = 1; k <= k_reach_; ++k) {
    const double X = x_ + k * dx_;
    const std::vector<int>& p = places[u(k)];
    // Arriving first, then the sidesteps: only where the path sidesteps, the first and last.
    for (std::size_t q = p.size(); q-- > 0;) {
      if (q != 0 && q != p.size() - 1) continue;
      const double yk = y_of(p[q]);
      out->stations.push_back({X, yk, planner_.fit(profile_, X, yk)});
    }
  }
}

}  // namespace gridwalk::loco
