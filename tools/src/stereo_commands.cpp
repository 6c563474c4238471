// gridwalk stereo, stereo-eval, bench stereo and demo.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <optional>

#include "cli_util.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/report/figures.hpp"
#include "gridwalk/report/gnuplot.hpp"
#include "gridwalk/stereo/calibration.hpp"
#include "gridwalk/stereo/evaluation.hpp"
#include "gridwalk/stereo/image_io.hpp"
#include "gridwalk/stereo/matcher.hpp"
#include "gridwalk/stereo/point_cloud.hpp"
#include "gridwalk/stereo/range_image.hpp"
#include "gridwalk/stereo/synthetic.hpp"

namespace gridwalk::tools {
namespace {

namespace fs = std::filesystem;
using stereo::MatcherOptions;

// Options every command that runs the matcher shares.
struct MatcherFlags {
  MatcherOptions options;
  std::string subpixel_fit = "equiangular";
  std::string prefilter = "xsobel";
  bool no_subpixel = false, no_competitive = false, no_sharpness = false, no_min_sad = false;
  bool no_texture = false, no_limit = false, no_spike = false;

  void add_to(CLI::App* sub) {
    sub->add_option("--window", options.window, "full side of the square SAD window [px], odd")
        ->capture_default_str();
    sub->add_option("--threads", options.threads, "threads (rows split into bands)")
        ->capture_default_str();
    sub->add_option("--prefilter", prefilter, "none (grey levels, as the paper) or xsobel")
        ->capture_default_str();
    sub->add_flag("--no-subpixel", no_subpixel, "1) no sub-pixel interpolation");
    sub->add_option("--subpixel-fit", subpixel_fit, "parabola (the paper's quadric) or equiangular")
        ->capture_default_str();
    sub->add_flag("--no-competitive", no_competitive, "2) no competitive filter");
    sub->add_flag("--no-sharpness", no_sharpness, "3) no sharpness filter");
    sub->add_option("--sharpness-threshold", options.sharpness_threshold, "Sharp_thd of eq. 2")
        ->capture_default_str();
    sub->add_flag("--no-min-sad", no_min_sad, "4) no minimum-SAD filter");
    sub->add_option("--min-sad-threshold", options.min_sad_threshold,
                    "largest mean |I_L - I_R| per window pixel [grey levels]")
        ->capture_default_str();
    sub->add_flag("--no-texture", no_texture, "5) no texture mask");
    sub->add_option("--texture-threshold", options.texture_threshold,
                    "smallest window mean of |dI/dx| [grey levels / px]")
        ->capture_default_str();
    sub->add_flag("--no-limit", no_limit, "6) no limit filter");
    sub->add_flag("--no-spike", no_spike, "7) no spike filter");
    sub->add_flag("--lr-check,!--no-lr-check", options.left_right_check,
                  "(extension) left-right consistency check");
    sub->add_option("--uniqueness", options.uniqueness_ratio,
                    "(extension) uniqueness ratio [%], 0 = off")
        ->capture_default_str();
    sub->add_option("--window-shift", options.window_shift,
                    "(extension) shiftable windows [px]; -1 = half the window, 0 = off")
        ->capture_default_str();
    sub->add_option("--lr-max-diff", options.lr_max_diff, "left-right check tolerance [px]")
        ->capture_default_str();
    sub->add_option("--spike-area", options.spike_area, "Spike_area [px]")->capture_default_str();
    sub->add_option("--spike-threshold", options.spike_threshold, "Spike_thd [px]")
        ->capture_default_str();
  }

  MatcherOptions resolve() const {
    MatcherOptions o = options;
    if (!stereo::parse_subpixel_fit(subpixel_fit, &o.subpixel_fit)) {
      throw InputError("subpixel-fit = " + subpixel_fit + " (expected parabola or equiangular)");
    }
    if (!stereo::parse_prefilter(prefilter, &o.prefilter)) {
      throw InputError("prefilter = " + prefilter + " (expected none or xsobel)");
    }
    o.subpixel = !no_subpixel;
    o.competitive_filter = !no_competitive;
    o.sharpness_filter = !no_sharpness;
    o.min_sad_filter = !no_min_sad;
    o.texture_filter = !no_texture;
    o.limit_filter = !no_limit;
    o.spike_filter = !no_spike;
    o.validate();
    return o;
  }
};

nlohmann::json counts_json(const stereo::DisparityImage& d) {
  nlohmann::json removed;
  for (int r = static_cast<int>(stereo::Rejection::kTexture); r < stereo::kRejectionCount; ++r) {
    removed[stereo::rejection_name(static_cast<stereo::Rejection>(r))] = d.counts.by_reason[r];
  }
  return {{"pixels", d.disparity_px.total()},
          {"computed", d.counts.computed},
          {"valid", d.counts.valid()},
          {"border", d.counts.removed(stereo::Rejection::kBorder)},
          {"removed", removed}};
}

nlohmann::json region_json(const stereo::RegionScores& s) {
  return {{"pixels", s.pixels},
          {"valid", s.valid},
          {"density_pct", s.density_pct},
          {"bad0.5_valid_pct", s.bad0_5_valid_pct},
          {"bad1_valid_pct", s.bad1_valid_pct},
          {"bad2_valid_pct", s.bad2_valid_pct},
          {"bad1_all_pct", s.bad1_all_pct},
          {"rms_px", s.rms_px},
          {"mean_abs_px", s.mean_abs_px}};
}

void require_extension(const std::string& option, const std::string& path, const std::string& ext) {
  if (fs::path(path).extension() != ext)
    throw InputError(option + " = " + path + " (expected a " + ext + " file)");
}

void require_folder_of(const std::string& option, const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec)) {
    throw InputError(option + " = " + path + " (folder " + parent.string() + " does not exist)");
  }
}

// --- gridwalk stereo -----------------------------------------------------------------------
struct StereoArgs {
  std::string left, right, disparity_out, cloud_out, png_out, calib, depth_range, figures;
  std::optional<int> num_disparities;
  int min_disparity = 0;
  MatcherFlags flags;
};

int run_stereo(const StereoArgs& a) {
  MatcherOptions o = a.flags.resolve();
  require_extension("--disparity-out", a.disparity_out, ".pfm");
  require_folder_of("--disparity-out", a.disparity_out);
  if (!a.cloud_out.empty()) {
    require_extension("--cloud-out", a.cloud_out, ".pcd");
    require_folder_of("--cloud-out", a.cloud_out);
    if (a.calib.empty()) throw InputError("--cloud-out needs --calib (focal length and baseline)");
  }
  if (!a.png_out.empty()) {
    require_extension("--png-out", a.png_out, ".png");
    require_folder_of("--png-out", a.png_out);
  }
  if (a.num_disparities.has_value() == !a.depth_range.empty()) {
    throw InputError("give exactly one of --num-disparities and --depth-range");
  }
  if (!a.figures.empty() && report::gnuplot_program().empty())
    throw InputError("--figures needs gnuplot (apt-get install gnuplot-nox)");
  cv::Mat left = stereo::read_grey_image(a.left);
  cv::Mat right = stereo::read_grey_image(a.right);
  if (left.size() != right.size()) {
    throw InputError("image sizes differ: " + a.left + " is " + std::to_string(left.cols) + "x" +
                     std::to_string(left.rows) + ", " + a.right + " is " +
                     std::to_string(right.cols) + "x" + std::to_string(right.rows));
  }
  std::optional<stereo::Rectifier> rectifier;
  double z_near = 0, z_far = 1e9;
  if (!a.calib.empty()) {
    const stereo::StereoCalibration calibration = stereo::load_calibration(a.calib);
    if (calibration.image_size != left.size()) {
      throw InputError("calibration " + a.calib + " is for " +
                       std::to_string(calibration.image_size.width) + "x" +
                       std::to_string(calibration.image_size.height) + " images; " + a.left +
                       " is " + std::to_string(left.cols) + "x" + std::to_string(left.rows));
    }
    rectifier.emplace(calibration);
    cv::Mat l, r;
    rectifier->rectify(left, right, &l, &r);
    left = l;
    right = r;
  }
  if (a.num_disparities) {
    o.num_disparities = *a.num_disparities;
    o.min_disparity = a.min_disparity;
  } else {
    if (!rectifier) throw InputError("--depth-range needs --calib (focal length and baseline)");
    parse_pair("--depth-range", a.depth_range, &z_near, &z_far);
    const stereo::DisparityRange range =
        stereo::disparity_range_for_depths(rectifier->geometry(), z_near, z_far);
    o.min_disparity = range.min_disparity;
    o.num_disparities = range.num_disparities;
  }
  o.validate();
  stereo::SadMatcher matcher(o);
  stereo::DisparityImage disparity;
  const auto t0 = std::chrono::steady_clock::now();
  if (Status s = matcher.compute(left, right, &disparity); !s) {
    throw InputError(s.message() + " (" + a.left + ", " + a.right + ", --window " +
                     std::to_string(o.window) + ", --num-disparities " +
                     std::to_string(o.num_disparities) + ")");
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  stereo::write_pfm(a.disparity_out, disparity.disparity_px);
  nlohmann::json report = {{"disparity_out", a.disparity_out},
                           {"width", left.cols},
                           {"height", left.rows},
                           {"min_disparity", o.min_disparity},
                           {"num_disparities", o.num_disparities},
                           {"window", o.window},
                           {"threads", o.threads},
                           {"kernel", matcher.kernel_name()},
                           {"match_ms", ms},
                           {"pixels", counts_json(disparity)}};
  if (!a.png_out.empty()) {
    stereo::write_image(a.png_out, stereo::disparity_to_grey(disparity.disparity_px,
                                                             o.min_disparity, o.max_disparity()));
    report["png_out"] = a.png_out;
  }
  if (!a.cloud_out.empty()) {
    const stereo::RangeImage range =
        stereo::disparity_to_range(disparity.disparity_px, rectifier->geometry(), z_near, z_far);
    stereo::write_pcd_binary(a.cloud_out, stereo::to_point_cloud(range));
    report["cloud_out"] = a.cloud_out;
    report["cloud_points"] = range.valid_count();
  }
  if (!a.figures.empty()) {
    const report::Figure f = report::plot_stereo(left, disparity, a.figures, "stereo");
    report["figure"] = (std::filesystem::path(a.figures) / (f.stem + ".png")).string();
  }
  print_json(report);
  return 0;
}

// --- gridwalk stereo-eval ------------------------------------------------------------------
int run_stereo_eval(const std::string& dataset_dir, const std::string& disparity_path) {
  const stereo::MiddleburyDataset dataset = stereo::load_middlebury(dataset_dir);
  const cv::Mat1f disparity = stereo::read_pfm(disparity_path);
  if (disparity.size() != dataset.left.size()) {
    throw InputError("--disparity " + disparity_path + " is " + std::to_string(disparity.cols) +
                     "x" + std::to_string(disparity.rows) + "; the dataset is " +
                     std::to_string(dataset.left.cols) + "x" + std::to_string(dataset.left.rows));
  }
  const stereo::MiddleburyScores s = stereo::evaluate_middlebury(disparity, dataset);
  print_json({{"dataset", dataset.name},
              {"nonocc", region_json(s.nonocc)},
              {"all", region_json(s.all)},
              {"disc", region_json(s.disc)}});
  return 0;
}

// --- gridwalk bench stereo -----------------------------------------------------------------
struct BenchArgs {
  std::string left, right;
  int num_disparities = 0;
  int min_disparity = 0;
  int window = 9;
  int runs = 20;
};

int run_bench_stereo(const BenchArgs& a) {
  if (a.runs < 1) throw InputError("--runs = " + std::to_string(a.runs) + " (expected >= 1)");
  if (a.num_disparities < 16 || a.num_disparities % 16 != 0) {
    throw InputError("--num-disparities = " + std::to_string(a.num_disparities) +
                     " (expected a positive multiple of 16, as OpenCV StereoBM requires)");
  }
  if (a.window < 5 || a.window > 255 || a.window % 2 == 0) {
    throw InputError("--window = " + std::to_string(a.window) +
                     " (expected an odd number from 5 to 255, as StereoBM requires)");
  }
  const cv::Mat1b left = stereo::read_grey_image(a.left);
  const cv::Mat1b right = stereo::read_grey_image(a.right);
  if (left.size() != right.size())
    throw InputError("image sizes differ: " + a.left + ", " + a.right);

  MatcherOptions o;
  o.window = a.window;
  o.num_disparities = a.num_disparities;
  o.min_disparity = a.min_disparity;
  o.threads = 1;
  stereo::SadMatcher ours(o);
  stereo::DisparityImage disparity;

  const int previous_threads = cv::getNumThreads();
  cv::setNumThreads(1);
  cv::Ptr<cv::StereoBM> bm = cv::StereoBM::create(a.num_disparities, a.window);
  bm->setMinDisparity(a.min_disparity);
  bm->setTextureThreshold(10);
  bm->setUniquenessRatio(15);
  bm->setSpeckleWindowSize(100);
  bm->setSpeckleRange(32);
  bm->setDisp12MaxDiff(1);
  cv::Mat bm_out;

  auto time_ms = [](auto&& fn) {
    const auto t0 = std::chrono::steady_clock::now();
    fn();
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  auto run_ours = [&] {
    if (Status s = ours.compute(left, right, &disparity); !s) throw InputError(s.message());
  };
  auto run_bm = [&] { bm->compute(left, right, bm_out); };
  run_ours();  // warm-up
  run_bm();
  std::vector<double> t_ours, t_bm;
  for (int i = 0; i < a.runs; ++i) {  // interleaved, so both see the same machine load
    t_ours.push_back(time_ms(run_ours));
    t_bm.push_back(time_ms(run_bm));
  }
  cv::setNumThreads(previous_threads);
  const double m_ours = median(t_ours), m_bm = median(t_bm);
  print_json({{"width", left.cols},
              {"height", left.rows},
              {"num_disparities", a.num_disparities},
              {"window", a.window},
              {"threads", 1},
              {"runs", a.runs},
              {"kernel", ours.kernel_name()},
              {"gridwalk_ms_median", m_ours},
              {"opencv_stereobm_ms_median", m_bm},
              {"ratio", m_ours / m_bm}});
  return 0;
}

// --- gridwalk demo -------------------------------------------------------------------------
int run_demo(const std::string& out_dir, int threads) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (!fs::is_directory(out_dir, ec))
    throw InputError("--out = " + out_dir + " (cannot create the folder)");
  const fs::path out(out_dir);
  std::cerr << "gridwalk demo: rendering the built-in stereo pair (board with an opening, 616x472)"
            << std::endl;
  const stereo::DemoScene scene = stereo::make_demo_scene();
  stereo::SyntheticOptions so;
  so.size = scene.calibration.image_size;
  so.noise_sigma = 1.0;
  const stereo::SyntheticPair pair = stereo::render_synthetic_pair(scene.layers, so);
  const stereo::StereoGeometry geometry = scene.calibration.rectified_geometry();

  MatcherOptions o;
  o.window = 15;  // the paper's window for its 616 x 472 images
  o.threads = threads;
  const stereo::DisparityRange range =
      stereo::disparity_range_for_depths(geometry, 1.0, 10.0);  // paper: 1 m to 10 m
  o.min_disparity = range.min_disparity;
  o.num_disparities = range.num_disparities;
  stereo::SadMatcher matcher(o);
  stereo::DisparityImage disparity;
  if (Status s = matcher.compute(pair.left, pair.right, &disparity); !s)
    throw std::runtime_error(s.message());

  const std::string left_png = (out / "left.png").string(),
                    right_png = (out / "right.png").string();
  const std::string calib = (out / "calib.yaml").string();
  const std::string pfm = (out / "disparity.pfm").string(), png = (out / "disparity.png").string();
  const std::string truth = (out / "disparity_true.pfm").string(),
                    pcd = (out / "cloud.pcd").string();
  stereo::write_image(left_png, pair.left);
  stereo::write_image(right_png, pair.right);
  stereo::save_calibration_yaml(calib, scene.calibration);
  stereo::write_pfm(pfm, disparity.disparity_px);
  stereo::write_pfm(truth, pair.disparity_px);
  stereo::write_image(
      png, stereo::disparity_to_grey(disparity.disparity_px, o.min_disparity, o.max_disparity()));
  const stereo::RangeImage points =
      stereo::disparity_to_range(disparity.disparity_px, geometry, 1.0, 10.0);
  stereo::write_pcd_binary(pcd, stereo::to_point_cloud(points));

  const stereo::RegionScores score =
      stereo::evaluate_region(disparity.disparity_px, pair.disparity_px, pair.visible);
  // The figure: left image, disparity and the filters' breakdown.
  std::string figure, figure_failure;
  try {
    figure =
        (out / "figures" /
         (report::plot_stereo(pair.left, disparity, (out / "figures").string(), "stereo").stem +
          ".png"))
            .string();
  } catch (const std::exception& e) {
    figure_failure = e.what();
    std::cerr << "gridwalk demo: the figure was not made: " << figure_failure << std::endl;
  }
  print_json({{"figure", figure},
              {"figure_failure", figure_failure},
              {"left", left_png},
              {"right", right_png},
              {"calib", calib},
              {"disparity_pfm", pfm},
              {"disparity_png", png},
              {"disparity_true_pfm", truth},
              {"cloud_pcd", pcd},
              {"cloud_points", points.valid_count()},
              {"min_disparity", o.min_disparity},
              {"num_disparities", o.num_disparities},
              {"window", o.window},
              {"pixels", counts_json(disparity)},
              {"against_truth", region_json(score)}});
  return figure_failure.empty() ? 0 : 1;
}

}  // namespace

void add_stereo_commands(CLI::App& app) {
  {
    auto a = std::make_shared<StereoArgs>();
    CLI::App* sub =
        app.add_subcommand("stereo", "SAD correlation stereo on a rectified (or calibrated) pair");
    sub->add_option("--left", a->left, "left image")->required();
    sub->add_option("--right", a->right, "right image")->required();
    sub->add_option("--num-disparities", a->num_disparities, "number of disparities searched");
    sub->add_option("--min-disparity", a->min_disparity, "smallest disparity searched [px]")
        ->capture_default_str();
    sub->add_option("--depth-range", a->depth_range,
                    "search the disparities of depths near:far [m] (needs --calib)");
    sub->add_option("--calib", a->calib,
                    "OpenCV YAML or Middlebury calib.txt; the pair is rectified with it");
    sub->add_option("--disparity-out", a->disparity_out,
                    "left-view disparity, Middlebury PFM (inf = invalid)")
        ->required();
    sub->add_option("--cloud-out", a->cloud_out,
                    "organized point cloud, binary PCD (needs --calib)");
    sub->add_option("--png-out", a->png_out, "disparity picture (light = near, black = invalid)");
    sub->add_option("--figures", a->figures,
                    "folder for stereo.png/.svg: left image, colour-mapped disparity and which "
                    "filter removed which pixels (needs gnuplot)");
    a->flags.add_to(sub);
    set_command(sub, [a] { return run_stereo(*a); });
  }
  {
    auto dataset = std::make_shared<std::string>();
    auto disparity = std::make_shared<std::string>();
    CLI::App* sub =
        app.add_subcommand("stereo-eval", "score a disparity with the Middlebury v2 protocol");
    sub->add_option("--dataset", *dataset,
                    "folder with imL.png, groundtruth.png, nonocc/all/disc.png, info.txt")
        ->required();
    sub->add_option("--disparity", *disparity, "left-view disparity PFM")->required();
    set_command(sub, [dataset, disparity] { return run_stereo_eval(*dataset, *disparity); });
  }
  {
    CLI::App* bench = app.add_subcommand("bench", "timings against the peer libraries");
    bench->require_subcommand(1);
    auto a = std::make_shared<BenchArgs>();
    CLI::App* sub = bench->add_subcommand(
        "stereo", "gridwalk SAD vs OpenCV StereoBM, single-threaded, same process");
    sub->add_option("--left", a->left, "left image")->required();
    sub->add_option("--right", a->right, "right image")->required();
    sub->add_option("--num-disparities", a->num_disparities,
                    "number of disparities (multiple of 16)")
        ->required();
    sub->add_option("--min-disparity", a->min_disparity, "smallest disparity [px]")
        ->capture_default_str();
    sub->add_option("--window", a->window, "window side [px] (StereoBM blockSize)")
        ->capture_default_str();
    sub->add_option("--runs", a->runs, "timed runs of each after one warm-up")
        ->capture_default_str();
    set_command(sub, [a] { return run_bench_stereo(*a); });
  }
  {
    auto out = std::make_shared<std::string>("out/demo");
    auto threads = std::make_shared<int>(1);
    CLI::App* sub = app.add_subcommand(
        "demo", "the built-in stereo pipeline: a pair the project renders, to PFM, PNG and PCD");
    sub->add_option("--out", *out, "output folder")->capture_default_str();
    sub->add_option("--threads", *threads, "matcher threads")->capture_default_str();
    set_command(sub, [out, threads] { return run_demo(*out, *threads); });
  }
}

}  // namespace gridwalk::tools
