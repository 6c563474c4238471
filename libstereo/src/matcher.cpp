#include "gridwalk/stereo/matcher.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>
#include <vector>

#include "gridwalk/core/error.hpp"
#include "sad_kernel.hpp"

namespace gridwalk::stereo {
namespace {

constexpr float kInvalid = std::numeric_limits<float>::infinity();
constexpr int kMaxDisparities = 1024;
constexpr short kSpikeInvalid = std::numeric_limits<short>::min();

std::string size_text(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

Status to_grey(const cv::Mat& in, const char* which, cv::Mat1b* out) {
  if (in.empty()) return Status::error(std::string(which) + " image is empty");
  if (in.depth() != CV_8U) {
    return Status::error(std::string(which) + " image has depth " +
                         std::to_string(8 * in.elemSize1()) + " bits per channel; expected 8");
  }
  if (in.channels() == 1) {
    *out = in;
  } else if (in.channels() == 3) {
    cv::cvtColor(in, *out, cv::COLOR_BGR2GRAY);
  } else if (in.channels() == 4) {
    cv::cvtColor(in, *out, cv::COLOR_BGRA2GRAY);
  } else {
    return Status::error(std::string(which) + " image has " + std::to_string(in.channels()) +
                         " channels; expected 1, 3 or 4");
  }
  return Status::ok();
}

// StereoBM's prefilter: horizontal Sobel, clipped to +-cap, offset by cap.
void xsobel_prefilter(const cv::Mat1b& in, int cap, cv::Mat1b* out) {
  cv::Mat1s dx;
  cv::Sobel(in, dx, CV_16S, 1, 0, 3, 1, 0, cv::BORDER_REFLECT_101);
  out->create(in.size());
  for (int y = 0; y < in.rows; ++y) {
    const short* s = dx[y];
    std::uint8_t* o = (*out)[y];
    for (int x = 0; x < in.cols; ++x)
      o[x] = static_cast<std::uint8_t>(std::clamp<int>(s[x], -cap, cap) + cap);
  }
}

struct FilterParams {
  int x_begin = 0, x_end = 0, d_min = 0, n = 0;
  int last_offset = 0;  // the last disparity searched at column x is min(N - 1, x - last_offset)
  bool avx2 = false;
  const MatcherOptions* o = nullptr;
  double min_sad_limit = 0;
};

// One row of kernel outputs.
struct RowData {
  const std::int16_t* best;
  const std::uint32_t* cost;
  const std::uint32_t* cost_prev;
  const std::uint32_t* cost_next;
  const std::uint32_t* cost_second;  // nullptr unless the uniqueness filter is on
  const std::int16_t* right_best;    // nullptr unless the left-right check is on
  const float* texture;              // nullptr unless the texture mask is on
};

// Applies the per-pixel filters and the sub-pixel fit (branch-free, so that the compiler
// vectorises it), then the competitive filter and the left-right check along the row.
// `reason` and `disp` are the row of the outputs; `no_texture` is a row of +inf.
void filter_row(const FilterParams& p, const RowData& r, const float* no_texture,
                std::uint32_t* comp_cost, int* comp_owner, std::uint8_t* reason, float* disp) {
  const MatcherOptions& o = *p.o;
  detail::ClassifyRow c;
  c.best = r.best;
  c.cost = r.cost;
  c.cost_prev = r.cost_prev;
  c.cost_next = r.cost_next;
  c.cost_second = r.cost_second;
  c.texture = r.texture ? r.texture : no_texture;
  c.texture_threshold = static_cast<float>(2.0 * o.texture_threshold);  // texture rows hold 2x
  // Sharp = 1 - c0 / mean < thd  <=>  c0 > (1 - thd) / 2 * (c(k-1) + c(k+1)).
  c.sharp_keep =
      o.sharpness_filter ? static_cast<float>(0.5 * (1.0 - o.sharpness_threshold)) : 1e30f;
  c.sharp_zero = o.sharpness_filter && o.sharpness_threshold > 0;
  c.min_sad_limit = o.min_sad_filter
                        ? static_cast<std::uint32_t>(std::min(p.min_sad_limit, 2147483647.0))
                        : 0x7FFFFFFF;
  c.uniqueness = r.cost_second ? static_cast<float>(1.0 + o.uniqueness_ratio / 100.0) : 0.0f;
  c.limit = o.limit_filter;
  c.n = p.n;
  c.last_offset = p.last_offset;
  c.equiangular = o.subpixel_fit == SubpixelFit::kEquiangular;
  c.subpixel = o.subpixel;
  c.d_min = static_cast<float>(p.d_min);
  c.reason = reason;
  c.disparity = disp;
  if (p.avx2) {
    detail::classify_pixels_avx2(c, p.x_begin, p.x_end);
  } else {
    detail::classify_pixels_generic(c, p.x_begin, p.x_end);
  }
  if (o.competitive_filter) {
    std::fill(comp_cost, comp_cost + p.x_end, UINT32_MAX);
    for (int x = p.x_begin; x < p.x_end; ++x) {
      if (reason[x] != 0) continue;
      const int xr = x - (p.d_min + r.best[x]);
      if (r.cost[x] < comp_cost[xr]) {
        comp_cost[xr] = r.cost[x];
        comp_owner[xr] = x;
      }
    }
    for (int x = p.x_begin; x < p.x_end; ++x) {
      if (reason[x] == 0 && comp_owner[x - (p.d_min + r.best[x])] != x) {
        reason[x] = static_cast<std::uint8_t>(Rejection::kCompetitive);
      }
    }
  }
  if (r.right_best) {
    for (int x = p.x_begin; x < p.x_end; ++x) {
      if (reason[x] != 0) continue;
      const int k = r.best[x];
      const int kr = r.right_best[x - (p.d_min + k)];
      if (kr < 0 || std::abs(kr - k) > o.lr_max_diff)
        reason[x] = static_cast<std::uint8_t>(Rejection::kLeftRight);
    }
  }
  for (int x = p.x_begin; x < p.x_end; ++x) disp[x] = reason[x] == 0 ? disp[x] : kInvalid;
}

}  // namespace

const char* rejection_name(Rejection r) {
  switch (r) {
    case Rejection::kValid:
      return "valid";
    case Rejection::kBorder:
      return "border";
    case Rejection::kTexture:
      return "texture";
    case Rejection::kLimit:
      return "limit";
    case Rejection::kMinSad:
      return "min_sad";
    case Rejection::kSharpness:
      return "sharpness";
    case Rejection::kCompetitive:
      return "competitive";
    case Rejection::kLeftRight:
      return "left_right";
    case Rejection::kUniqueness:
      return "uniqueness";
    case Rejection::kSpike:
      return "spike";
  }
  return "unknown";
}

bool parse_subpixel_fit(const std::string& text, SubpixelFit* out) {
  if (text == "parabola")
    *out = SubpixelFit::kParabola;
  else if (text == "equiangular")
    *out = SubpixelFit::kEquiangular;
  else
    return false;
  return true;
}

bool parse_prefilter(const std::string& text, Prefilter* out) {
  if (text == "none")
    *out = Prefilter::kNone;
  else if (text == "xsobel")
    *out = Prefilter::kXSobel;
  else
    return false;
  return true;
}

void MatcherOptions::validate() const {
  FieldErrors e;
  if (window < 3 || window % 2 == 0) e.add("window", std::to_string(window), "an odd number >= 3");
  if (window > 63) e.add("window", std::to_string(window), "at most 63");
  if (num_disparities < 1 || num_disparities > kMaxDisparities) {
    e.add("num-disparities", std::to_string(num_disparities),
          "1 to " + std::to_string(kMaxDisparities));
  }
  if (std::abs(min_disparity) > 1024)
    e.add("min-disparity", std::to_string(min_disparity), "-1024 to 1024");
  if (threads < 1 || threads > 256) e.add("threads", std::to_string(threads), "1 to 256");
  if (prefilter_cap < 1 || prefilter_cap > 63)
    e.add("prefilter-cap", std::to_string(prefilter_cap), "1 to 63");
  if (!(sharpness_threshold >= 0 && sharpness_threshold < 1)) {
    e.add("sharpness-threshold", format_number(sharpness_threshold), "a number in [0, 1)");
  }
  if (!(min_sad_threshold >= 0 && std::isfinite(min_sad_threshold))) {
    e.add("min-sad-threshold", format_number(min_sad_threshold), "a finite number >= 0");
  }
  if (!(texture_threshold >= 0 && std::isfinite(texture_threshold))) {
    e.add("texture-threshold", format_number(texture_threshold), "a finite number >= 0");
  }
  if (window_shift < -1 || window_shift > 64)
    e.add("window-shift", std::to_string(window_shift), "-1 (half the window) to 64");
  if (lr_max_diff < 0) e.add("lr-max-diff", std::to_string(lr_max_diff), ">= 0");
  if (spike_area < 1) e.add("spike-area", std::to_string(spike_area), ">= 1");
  if (!(spike_threshold >= 0 && spike_threshold < 1000)) {
    e.add("spike-threshold", format_number(spike_threshold), "a number in [0, 1000)");
  }
  e.throw_if_any("invalid stereo matcher options");
}

struct SadMatcher::Workspace {
  cv::Mat1b left_grey, right_grey, left_match, right_match;
  cv::Mat1b right_reversed;
  std::vector<std::int16_t> best;
  std::vector<std::uint32_t> cost, cost_prev, cost_next;
  std::vector<std::int16_t> right_best;
  std::vector<std::uint32_t> cost_second;
  std::vector<detail::KernelScratch> scratch;
  std::vector<std::vector<std::uint32_t>> competitive_cost;
  std::vector<std::vector<int>> competitive_owner;
  cv::Mat1b gradient;
  cv::Mat1f texture;
  cv::Mat1s spike;
  std::vector<float> no_texture;
  cv::Mat spike_buffer;
};

SadMatcher::SadMatcher(const MatcherOptions& options) : options_(options), work_(new Workspace) {
  options_.validate();
}
SadMatcher::~SadMatcher() = default;
SadMatcher::SadMatcher(SadMatcher&&) noexcept = default;
SadMatcher& SadMatcher::operator=(SadMatcher&&) noexcept = default;

std::string SadMatcher::kernel_name() const {
  const int max_diff = options_.prefilter == Prefilter::kXSobel ? 2 * options_.prefilter_cap : 255;
  const bool narrow = static_cast<long>(options_.window) * options_.window * max_diff < 65536;
  return options_.simd && narrow && detail::cpu_has_avx2() ? "avx2" : "generic";
}

Status SadMatcher::compute(const cv::Mat& left, const cv::Mat& right, DisparityImage* out) {
  Workspace& ws = *work_;
  const MatcherOptions& o = options_;
  if (Status s = to_grey(left, "left", &ws.left_grey); !s) return s;
  if (Status s = to_grey(right, "right", &ws.right_grey); !s) return s;
  if (left.size() != right.size()) {
    return Status::error("image sizes differ: left " + size_text(left) + ", right " +
                         size_text(right));
  }
  const int W = left.cols;
  const int H = left.rows;
  const int w = o.window / 2;
  const int d_min = o.min_disparity;
  const int n = o.num_disparities;
  const int d_max = o.max_disparity();

  detail::KernelGeometry g;
  g.width = W;
  g.half = w;
  g.min_disparity = d_min;
  g.num_disparities = n;
  g.padded = (n + 15) / 16 * 16;
  g.x_begin = w + std::max(d_min, 0);
  g.x_full = w + std::max(d_max, 0);
  g.x_end = W - w + std::min(d_min, 0);
  g.shift = o.effective_window_shift();
  const int y_begin = w;
  const int y_end = H - w;
  if (g.x_end <= g.x_full || y_end <= y_begin) {
    return Status::error("image " + size_text(left) + " is too small for window " +
                         std::to_string(o.window) + " and disparities " + std::to_string(d_min) +
                         " to " + std::to_string(d_max));
  }

  if (o.prefilter == Prefilter::kXSobel) {
    xsobel_prefilter(ws.left_grey, o.prefilter_cap, &ws.left_match);
    xsobel_prefilter(ws.right_grey, o.prefilter_cap, &ws.right_match);
  } else {
    ws.left_match = ws.left_grey;
    ws.right_match = ws.right_grey;
  }

  // Right rows reversed and zero-padded (see KernelImages).
  // Padding: near the left edge, disparities reaching left of the image are read (and masked).
  const int reversed_cols = W + g.padded + 32;
  if (ws.right_reversed.rows != H || ws.right_reversed.cols != reversed_cols) {
    ws.right_reversed.create(H, reversed_cols);
    ws.right_reversed.setTo(0);  // the padding stays zero; flip() below writes only the image part
  }
  {
    cv::Mat image_part = ws.right_reversed(cv::Rect(0, 0, W, H));
    cv::flip(ws.right_match, image_part, 1);
  }

  const std::size_t pixels = static_cast<std::size_t>(W) * H;
  ws.best.resize(pixels);
  ws.cost.resize(pixels);
  ws.cost_prev.resize(pixels);
  ws.cost_next.resize(pixels);

  if (o.texture_filter) {
    // Texture = window mean of |I(x+1) - I(x-1)| / 2; the factor 2 is kept in the threshold.
    ws.gradient.create(H, W);
    ws.gradient.col(0).setTo(0);
    ws.gradient.col(W - 1).setTo(0);
    cv::Mat inner = ws.gradient(cv::Rect(1, 0, W - 2, H));
    cv::absdiff(ws.left_grey(cv::Rect(2, 0, W - 2, H)), ws.left_grey(cv::Rect(0, 0, W - 2, H)),
                inner);
    cv::boxFilter(ws.gradient, ws.texture, CV_32F, cv::Size(o.window, o.window), cv::Point(-1, -1),
                  true, cv::BORDER_REFLECT_101);
  }

  out->disparity_px.create(H, W);
  out->disparity_px.setTo(kInvalid);
  if (!out->rejection.isContinuous()) out->rejection.release();
  out->rejection.create(H, W);
  out->rejection.setTo(static_cast<int>(Rejection::kBorder));
  out->min_disparity = d_min;
  out->num_disparities = n;
  out->full_range_x = g.x_full;

  detail::KernelImages images;
  images.left = ws.left_match.ptr<std::uint8_t>();
  images.left_stride = ws.left_match.step[0];
  images.right_reversed = ws.right_reversed.ptr<std::uint8_t>();
  images.right_stride = ws.right_reversed.step[0];
  detail::KernelOutput kout{ws.best.data(), ws.cost.data(), ws.cost_prev.data(),
                            ws.cost_next.data(), nullptr};
  if (o.left_right_check) {
    ws.right_best.resize(pixels);
    kout.right_best = ws.right_best.data();
  }
  if (o.uniqueness_ratio > 0) {
    ws.cost_second.resize(pixels);
    kout.cost_second = ws.cost_second.data();
  }

  const int max_diff = o.prefilter == Prefilter::kXSobel ? 2 * o.prefilter_cap : 255;
  const bool wide = static_cast<long>(o.window) * o.window * max_diff >= 65536;
  const bool avx2 = o.simd && !wide && detail::cpu_has_avx2();
  const double area = static_cast<double>(o.window) * o.window;
  const double min_sad_limit = o.min_sad_threshold * area;

  const int bands = std::min(o.threads, y_end - y_begin);
  ws.scratch.resize(bands);
  ws.competitive_cost.resize(bands);
  ws.competitive_owner.resize(bands);

  ws.no_texture.assign(W, std::numeric_limits<float>::infinity());
  FilterParams params;
  params.x_begin = g.x_begin;
  params.x_end = g.x_end;
  params.d_min = d_min;
  params.n = n;
  params.o = &o;
  params.min_sad_limit = min_sad_limit;
  params.last_offset = w + d_min;
  params.avx2 = o.simd && detail::cpu_has_avx2();

  auto run_band = [&](int band) {
    const int rows = y_end - y_begin;
    const int ya = y_begin + rows * band / bands;
    const int yb = y_begin + rows * (band + 1) / bands;
    if (avx2) {
      detail::sad_rows_avx2(images, g, ya, yb, kout, &ws.scratch[band]);
    } else {
      detail::sad_rows_generic(images, g, ya, yb, wide, kout, &ws.scratch[band]);
    }
    std::vector<std::uint32_t>& comp_cost = ws.competitive_cost[band];
    std::vector<int>& comp_owner = ws.competitive_owner[band];
    comp_cost.resize(W);
    comp_owner.resize(W);
    for (int y = ya; y < yb; ++y) {
      const std::size_t row = static_cast<std::size_t>(y) * W;
      RowData r;
      r.best = ws.best.data() + row;
      r.cost = ws.cost.data() + row;
      r.cost_prev = ws.cost_prev.data() + row;
      r.cost_next = ws.cost_next.data() + row;
      r.cost_second = o.uniqueness_ratio > 0 ? ws.cost_second.data() + row : nullptr;
      r.right_best = o.left_right_check ? ws.right_best.data() + row : nullptr;
      r.texture = o.texture_filter ? ws.texture[y] : nullptr;
      filter_row(params, r, ws.no_texture.data(), comp_cost.data(), comp_owner.data(),
                 out->rejection[y], out->disparity_px[y]);
    }
  };

  if (bands == 1) {
    run_band(0);
  } else {
    std::vector<std::thread> pool;
    pool.reserve(bands - 1);
    for (int b = 1; b < bands; ++b) pool.emplace_back(run_band, b);
    run_band(0);
    for (std::thread& t : pool) t.join();
  }

  // Beyond the range: removed by the limit filter at the smallest disparity; nearer than it:
  // at the largest.
  out->beyond_range.create(H, W);
  out->nearer_than_range.create(H, W);
  {
    const std::uint8_t kLim = static_cast<std::uint8_t>(Rejection::kLimit);
    for (int y = 0; y < H; ++y) {
      const std::uint8_t* __restrict reason = out->rejection[y];
      const std::int16_t* __restrict best = ws.best.data() + static_cast<std::size_t>(y) * W;
      std::uint8_t* __restrict far = out->beyond_range[y];
      std::uint8_t* __restrict near = out->nearer_than_range[y];
      const bool computed_row = y >= y_begin && y < y_end;
      for (int x = 0; x < W; ++x) {
        const bool limited = computed_row && x >= g.x_full && reason[x] == kLim;
        far[x] = limited && best[x] == 0 ? 255 : 0;
        near[x] = limited && best[x] == n - 1 ? 255 : 0;
      }
    }
  }
  FilterCounts counts;
  if (o.spike_filter) {
    // Fixed point (1/16 px) over the computed area; the border has no disparity to connect.
    const cv::Rect computed(g.x_begin, y_begin, g.x_end - g.x_begin, y_end - y_begin);
    ws.spike.create(H, W);
    cv::Mat spike_area = ws.spike(computed);
    out->disparity_px(computed).convertTo(spike_area, CV_16S, 16.0);
    spike_area.setTo(kSpikeInvalid, out->rejection(computed) != 0);
    cv::filterSpeckles(spike_area, kSpikeInvalid, o.spike_area - 1, o.spike_threshold * 16.0,
                       ws.spike_buffer);
    const std::uint8_t kSpike = static_cast<std::uint8_t>(Rejection::kSpike);
    for (int y = y_begin; y < y_end; ++y) {
      const short* __restrict sp = ws.spike[y];
      float* __restrict d = out->disparity_px[y];
      std::uint8_t* __restrict reason = out->rejection[y];
      for (int x = g.x_begin; x < g.x_end; ++x) {
        const bool removed = (sp[x] == kSpikeInvalid) & (reason[x] == 0);
        reason[x] = removed ? kSpike : reason[x];
        d[x] = removed ? kInvalid : d[x];
      }
    }
  }
  // Four interleaved histograms: one counter per pixel would stall on its own increments.
  std::int64_t hist[4][16] = {};
  const std::uint8_t* reasons = out->rejection.ptr<std::uint8_t>();
  std::size_t i = 0;
  for (; i + 4 <= pixels; i += 4) {
    ++hist[0][reasons[i] & 15];
    ++hist[1][reasons[i + 1] & 15];
    ++hist[2][reasons[i + 2] & 15];
    ++hist[3][reasons[i + 3] & 15];
  }
  for (; i < pixels; ++i) ++hist[0][reasons[i] & 15];
  for (int r = 0; r < kRejectionCount; ++r)
    counts.by_reason[r] = hist[0][r] + hist[1][r] + hist[2][r] + hist[3][r];
  counts.computed = static_cast<std::int64_t>(pixels) - counts.removed(Rejection::kBorder);
  out->counts = counts;
  return Status::ok();
}

}  // namespace gridwalk::stereo
