// An outside program built against the installed gridwalk: matches a synthetic slanted plane and
// checks the error. Exit 0 only when the numbers are right.
#include <cstdio>

#include "gridwalk/stereo/evaluation.hpp"
#include "gridwalk/stereo/matcher.hpp"
#include "gridwalk/stereo/synthetic.hpp"

int main() {
  using namespace gridwalk::stereo;
  SyntheticOptions so;
  so.size = cv::Size(200, 150);
  so.noise_sigma = 0.5;
  const SyntheticPair p = render_synthetic_pair({slanted_plane(12.0, 0.02, 0.0, 3)}, so);
  MatcherOptions o;
  o.num_disparities = 32;
  DisparityImage d;
  if (!SadMatcher(o).compute(p.left, p.right, &d)) return 1;
  const cv::Mat1b scored = p.visible & (d.rejection != static_cast<int>(Rejection::kBorder));
  const RegionScores s = evaluate_region(d.disparity_px, p.disparity_px, scored);
  std::printf("rms %.3f px, density %.1f %%\n", s.rms_px, s.density_pct);
  return s.rms_px < 0.15 && s.density_pct > 90 ? 0 : 1;
}
