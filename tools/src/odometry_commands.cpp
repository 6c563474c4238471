// gridwalk odometry.
#include <opencv2/core.hpp>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli_util.hpp"
#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/core/pose_file.hpp"
#include "gridwalk/odometry/trajectory.hpp"
#include "gridwalk/report/figures.hpp"
#include "gridwalk/stereo/dataset.hpp"

namespace gridwalk::tools {

namespace fs = std::filesystem;

nlohmann::json odometry_summary(const stereo::StereoDataset& d, const odometry::DatasetOdometry& r,
                                const std::vector<Eigen::Isometry3d>& estimate,
                                odometry::TrajectoryErrors* errors) {
  nlohmann::json lost = nlohmann::json::array();
  for (std::size_t i = 0; i < r.frames.size(); ++i)
    if (!r.frames[i].tracked) lost.push_back({{"frame", i}, {"note", r.frames[i].note}});
  nlohmann::json j = {{"dataset", d.dir},
                      {"dataset_format", stereo::dataset_format_name(d.format)},
                      {"frames", r.frames.size()},
                      {"frames_lost", lost},
                      {"ms_per_frame_median", median(r.ms)},
                      {"disparity_offset_px", r.disparity_offset_px},
                      {"interrupted", r.interrupted}};
  // The errors against the dataset's own poses, where it has them for every frame.
  bool all = d.frames_with_pose == d.size() && r.frames.size() == d.size() && d.size() >= 2;
  if (all) {
    std::vector<Eigen::Isometry3d> truth;
    const Eigen::Isometry3d X_0W = d.frames.front().X_WL.inverse();
    for (const stereo::DatasetFrame& f : d.frames) truth.push_back(X_0W * f.X_WL);
    double length = 0;
    for (std::size_t i = 1; i < truth.size(); ++i)
      length += (truth[i].translation() - truth[i - 1].translation()).norm();
    *errors = odometry::trajectory_errors(estimate, truth, odometry::segment_lengths(length));
    j["ground_truth"] = d.poses_source;
    j["ate_rmse_m"] = errors->ate_rmse_m;
    j["translational_error_pct"] = errors->translational_error_pct;
    j["rotational_error_deg_per_m"] = errors->rotational_error_deg_per_m;
    j["final_position_error_m"] = errors->final_position_error_m;
    j["path_length_m"] = errors->path_length_m;
    j["segment_lengths_m"] = errors->lengths_m;
    j["segments"] = errors->segments;
  } else {
    j["ground_truth"] = nullptr;
  }
  return j;
}

void write_odometry_poses(const stereo::StereoDataset& d, const odometry::DatasetOdometry& r,
                          const std::string& dir) {
  std::vector<StampedPose> poses;
  for (std::size_t i = 0; i < r.frames.size(); ++i)
    poses.push_back(StampedPose{d.frames[i].stamp_s, r.frames[i].X_0C});
  const fs::path out(dir);
  write_bytes_atomically((out / "poses_kitti.txt").string(), format_kitti_poses(poses));
  write_tum((out / "poses.tum").string(), poses);
}

namespace {

struct OdometryArgs {
  std::string dataset, out;
  int threads = 1;
  bool no_figures = false;
  odometry::OdometryOptions options;
};

int run_odometry_command(const OdometryArgs& a) {
  a.options.validate();
  odometry::OdometryOptions o = a.options;
  o.threads = a.threads;
  o.validate();
  stereo::DatasetOptions dopt;
  dopt.require_poses = false;  // the images alone; the poses only score the estimate
  const stereo::StereoDataset d = stereo::open_dataset(a.dataset, dopt);
  if (d.size() == 0) throw InputError("dataset " + a.dataset + " has no frames");
  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (!fs::is_directory(a.out, ec))
    throw InputError("--out = " + a.out + " (cannot create the folder)");
  cv::setNumThreads(a.threads);  // OpenCV's own threads too: one unless --threads
  Progress progress("odometry", d.size());
  const odometry::DatasetOdometry r = odometry::run_odometry(
      d, o, [&](std::size_t done, std::size_t) { progress.update(done); },
      [] { return interrupted(); });
  if (r.frames.empty()) {
    std::cerr << "gridwalk odometry: interrupted before any frame; nothing written" << std::endl;
    return kInterruptedExit;
  }
  for (std::size_t i = 0; i < r.frames.size(); ++i)
    if (!r.frames[i].tracked)
      std::cerr << "gridwalk odometry: frame " << i << ": " << r.frames[i].note << std::endl;
  std::vector<Eigen::Isometry3d> estimate;
  for (const odometry::OdometryFrame& f : r.frames) estimate.push_back(f.X_0C);
  const fs::path out(a.out);
  write_odometry_poses(d, r, a.out);
  odometry::TrajectoryErrors errors;
  nlohmann::json summary = odometry_summary(d, r, estimate, &errors);
  summary["outputs"] = {"poses_kitti.txt", "poses.tum", "summary.json"};
  nlohmann::json figures = nlohmann::json::array(), failures = nlohmann::json::array();
  if (!a.no_figures) {
    std::vector<Eigen::Vector3d> est_p, true_p;
    for (const Eigen::Isometry3d& X : estimate) est_p.push_back(X.translation());
    if (!summary["ground_truth"].is_null()) {
      const Eigen::Isometry3d X_0W = d.frames.front().X_WL.inverse();
      for (const stereo::DatasetFrame& f : d.frames)
        true_p.push_back((X_0W * f.X_WL).translation());
    }
    try {
      const report::Figure f = report::plot_trajectory(
          est_p, true_p, (out / "figures").string(), "trajectory",
          true_p.empty()
              ? "the estimated path"
              : "estimate and ground truth: " +
                    format_number(std::round(errors.translational_error_pct * 1000) / 1000) +
                    " % translational error, ATE " +
                    format_number(std::round(errors.ate_rmse_m * 1000) / 1000) + " m");
      figures.push_back("figures/" + f.stem + ".png");
    } catch (const std::exception& e) {
      failures.push_back(std::string("trajectory: ") + e.what());
      std::cerr << "gridwalk odometry: not made: trajectory: " << e.what() << std::endl;
    }
  }
  summary["figures"] = figures;
  summary["figure_failures"] = failures;
  write_bytes_atomically((out / "summary.json").string(), summary.dump(2) + "\n");
  progress.finish();
  print_json(summary);
  if (r.interrupted) return kInterruptedExit;
  return failures.empty() ? 0 : 1;
}

}  // namespace

void add_odometry_commands(CLI::App& app) {
  auto a = std::make_shared<OdometryArgs>();
  CLI::App* sub = app.add_subcommand(
      "odometry", "the left camera's trajectory from the stereo pairs alone (stereo odometry)");
  sub->add_option("--dataset", a->dataset,
                  "dataset folder in any layout gridwalk map reads (its poses, when it has them, "
                  "only score the estimate)")
      ->required();
  sub->add_option("--out", a->out,
                  "output folder: poses_kitti.txt, poses.tum (the left camera in the first one's "
                  "frame), summary.json, figures/")
      ->required();
  sub->add_option("--threads", a->threads, "threads (the time a frame is for one unless given)")
      ->capture_default_str();
  sub->add_option("--features", a->options.max_features, "corners tracked at most")
      ->capture_default_str();
  sub->add_option("--window", a->options.window, "frames in the bundle adjustment")
      ->capture_default_str();
  sub->add_option("--disparity-offset", a->options.initial_disparity_offset_px,
                  "the rig's disparity offset where the estimate starts [px]")
      ->capture_default_str();
  sub->add_flag("!--no-offset-estimate", a->options.estimate_disparity_offset,
                "keep the disparity offset fixed");
  sub->add_flag("--no-figures", a->no_figures, "write the poses and the summary only");
  set_command(sub, [a] { return run_odometry_command(*a); });
}

}  // namespace gridwalk::tools
