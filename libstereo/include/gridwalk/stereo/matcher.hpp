#pragma once
/// @file
/// SAD correlation stereo with the paper's refinements and filters (Kanehiro et al., III-B).

#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "gridwalk/core/status.hpp"

namespace gridwalk::stereo {

/// How the sub-pixel offset is fitted to the SAD costs at the minimum and its two neighbours.
enum class SubpixelFit {
  kParabola,     //!< The paper's quadric fit. Pulls results toward integers on SAD costs.
  kEquiangular,  //!< A symmetric V fit (as OpenCV StereoBM); matches the shape of SAD costs.
};

/// Image prefilter applied before correlation.
enum class Prefilter {
  kNone,    //!< SAD on the grey levels, as the paper.
  kXSobel,  //!< Horizontal Sobel clipped to +-prefilter_cap (as OpenCV StereoBM).
};

/// Why a pixel has no disparity. kValid = 0; the filters in the order they are applied.
enum class Rejection : std::uint8_t {
  kValid = 0,
  kBorder = 1,   //!< Window or disparity range reaches outside the image: not computed
  kTexture,      //!< 5) texture mask: too little horizontal intensity variation
  kLimit,        //!< 6) limit filter: minimum at d_min or d_max
  kMinSad,       //!< 4) minimum-SAD filter: best match still too different
  kSharpness,    //!< 3) sharpness filter (eq. 2) below its threshold
  kCompetitive,  //!< 2) competitive filter: another left pixel matched the same right pixel better
  kUniqueness,   //!< (extension) another disparity is nearly as good
  kLeftRight,    //!< (extension) left-right check: the right view's own best match disagrees
  kSpike,        //!< 7) spike filter: small region cut off by disparity jumps
};
constexpr int kRejectionCount = 10;
/// Short name of a rejection ("texture", "limit", ...).
const char* rejection_name(Rejection r);

/// Options of SadMatcher. Defaults: the paper's where it states them; the others chosen once on
/// Middlebury tsukuba and venus and kept for every image (only the disparity range changes).
struct MatcherOptions {
  int window = 9;            //!< Full side of the square SAD window [px]; odd, >= 3
  int min_disparity = 0;     //!< Smallest disparity searched [px]
  int num_disparities = 64;  //!< Number of disparities searched; d in [min, min + num - 1]
  int threads = 1;           //!< Rows are split into this many bands, one thread each
  bool simd = true;          //!< Use the AVX2 kernel where the CPU has it (false: portable kernel)

  Prefilter prefilter = Prefilter::kXSobel;
  int prefilter_cap = 31;  //!< Clip of the Sobel prefilter [grey levels]; 1..63

  bool subpixel = true;  //!< 1) sub-pixel interpolation
  SubpixelFit subpixel_fit = SubpixelFit::kEquiangular;

  bool competitive_filter = true;  //!< 2) one left pixel per right pixel, the best SAD wins

  bool sharpness_filter = true;       //!< 3) eq. 2
  double sharpness_threshold = 0.08;  //!< Sharp_thd; Sharp < this is removed; in [0, 1)

  bool min_sad_filter = true;       //!< 4)
  double min_sad_threshold = 20.0;  //!< Mean |I_L - I_R| over the window at the best match above
                                    //!< this is removed [grey levels per pixel]

  bool texture_filter = true;  //!< 5)
  double texture_threshold =
      0.25;  //!< Window mean of |dI/dx| below this is removed [grey levels / px]

  bool limit_filter = true;  //!< 6) minimum at d_min or d_max removed

  /// (Extension, not in the paper) left-right consistency: the right pixel's best left match must
  /// lie within lr_max_diff of the left pixel's disparity.
  bool left_right_check = false;
  int lr_max_diff = 1;  //!< [px]
  /// (Extension) uniqueness: removed when a cost two or more disparities away is within this
  /// percentage of the minimum (0 = off).
  double uniqueness_ratio = 0;
  /// (Extension) shiftable windows: the cost of a disparity is the smallest of the windows centred
  /// on the pixel and shifted left and right by this many columns; -1 = half the window (w),
  /// 0 = off. Cuts the foreground fattening at depth edges.
  int window_shift = -1;
  /// The shift in columns that compute() uses.
  int effective_window_shift() const { return window_shift < 0 ? window / 2 : window_shift; }

  bool spike_filter = true;  //!< 7)
  int spike_area = 300;      //!< Spike_area: regions smaller than this [px] are removed
  double spike_threshold =
      1.0;  //!< Spike_thd: disparity jump that separates regions [px] (paper: 5)

  /// Largest disparity searched [px].
  int max_disparity() const { return min_disparity + num_disparities - 1; }
  /// Throws InputError naming every bad field and its value.
  void validate() const;
};

/// Pixels removed by each filter (each pixel is counted once, by the first filter that removed it).
struct FilterCounts {
  std::array<std::int64_t, kRejectionCount> by_reason{};  //!< indexed by Rejection
  std::int64_t computed = 0;  //!< pixels inside the border, where a match was computed
  std::int64_t removed(Rejection r) const { return by_reason[static_cast<int>(r)]; }
  std::int64_t valid() const { return by_reason[0]; }
};

/// Left-view disparity. A point at column x in the left image is at x - d in the right image.
struct DisparityImage {
  cv::Mat1f disparity_px;  //!< +infinity where invalid
  cv::Mat1b rejection;     //!< Rejection of every pixel
  /// 255 where the limit filter removed a pixel whose best match was the smallest disparity
  /// searched over the whole range: its surface lies beyond the search range (farther than the
  /// depth it stands for). Never in the columns left of full_range_x (see there).
  cv::Mat1b beyond_range;
  /// 255 where the limit filter removed a pixel whose best match was the largest disparity
  /// searched: its surface is nearer than the search range (nearer than the depth it stands
  /// for). Only in the columns from full_range_x on.
  cv::Mat1b nearer_than_range;
  /// The first column searched over every disparity (the window's half plus the largest
  /// disparity): columns left of it search only the disparities that stay in the right image,
  /// so a best match at the smallest one says nothing about the depth.
  int full_range_x = 0;
  FilterCounts counts;
  int min_disparity = 0;
  int num_disparities = 0;
};

/// SAD correlation stereo over a (2w+1) x (2w+1) window with the paper's seven refinements.
/// Reuses its buffers from frame to frame; not thread-safe (use one matcher per thread).
class SadMatcher {
 public:
  /// @throws InputError naming every bad option.
  explicit SadMatcher(const MatcherOptions& options);
  ~SadMatcher();
  SadMatcher(SadMatcher&&) noexcept;
  SadMatcher& operator=(SadMatcher&&) noexcept;

  const MatcherOptions& options() const { return options_; }

  /// Computes the left-view disparity of a rectified pair (8-bit grey or BGR, same size).
  /// Returns an error naming the problem (sizes differ, image smaller than window + range).
  Status compute(const cv::Mat& left, const cv::Mat& right, DisparityImage* out);

  /// Which SIMD kernel compute() uses on this machine ("avx2" or "generic").
  std::string kernel_name() const;

 private:
  struct Workspace;
  MatcherOptions options_;
  std::unique_ptr<Workspace> work_;
};

/// Parses "parabola" / "equiangular"; false on anything else.
bool parse_subpixel_fit(const std::string& text, SubpixelFit* out);
/// Parses "none" / "xsobel"; false on anything else.
bool parse_prefilter(const std::string& text, Prefilter* out);

}  // namespace gridwalk::stereo
