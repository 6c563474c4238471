#include "gridwalk/map/map_builder.hpp"

#include <chrono>
#include <cmath>

#include "gridwalk/core/clock.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/stereo/image_io.hpp"

namespace gridwalk::map {
void MapBuilderOptions::validate() const {
  FieldErrors e;
  if (!(resolution_m >= 1e-4) || !std::isfinite(resolution_m))
    e.add("resolution", format_number(resolution_m), "a cell size of at least 0.0001 m");
  if (checkpoint_every < 0) e.add("checkpoint", std::to_string(checkpoint_every), ">= 0 frames");
  if (checkpoint_every > 0 && checkpoint_path.empty())
    e.add("checkpoint path", "empty", "a file for the checkpoints");
  e.throw_if_any("bad map options");
  map.validate();
  if (!fixed_grid) sparse.validate();
}

MapBuilder::MapBuilder(const MapBuilderOptions& options) : options_(options) {
  options_.validate();
  if (options_.fixed_grid) {
    map_ = std::make_unique<DenseGridMap>(
        GridSpec::from_bounds(options_.grid_min, options_.grid_max, options_.resolution_m),
        options_.map);
  } else {
    map_ = std::make_unique<SparseGridMap>(options_.resolution_m, options_.map, options_.sparse);
  }
  if (options_.octomap)
    octomap_ = std::make_unique<OctoMapLayer>(options_.resolution_m, options_.map.band_far_m);
}

MapBuilder::MapBuilder(std::unique_ptr<GridMap> resumed, const MapBuilderOptions& options)
    : options_(options), map_(std::move(resumed)) {
  if (!map_) throw InputError("no map to resume");
  map_->set_p_thd(options_.map.p_thd_pct);
  options_.resolution_m = map_->resolution();
  options_.fixed_grid = map_->layout() == MapLayout::kDense;
  options_.map = map_->options();
  options_.validate();
  if (options_.octomap)
    octomap_ = std::make_unique<OctoMapLayer>(options_.resolution_m, options_.map.band_far_m);
}

MapBuilder::MapBuilder(MapBuilder&&) noexcept = default;
MapBuilder& MapBuilder::operator=(MapBuilder&&) noexcept = default;
MapBuilder::~MapBuilder() = default;

Status MapBuilder::add(const DepthFrame& frame, long long sequence_index) {
  const double t0 = now_ms();
  try {
    map_->integrate(frame);
  } catch (const InputError& e) {
    return Status::error(e.what());
  }
  // A checkpoint survives even a killed run (written whole, then renamed); its frame count
  // says where to go on.
  if (options_.checkpoint_every > 0 && sequence_index >= 0 &&
      (sequence_index + 1) % options_.checkpoint_every == 0)
    map_->save(options_.checkpoint_path);
  const double t2 = now_ms();
  if (octomap_) octomap_->insert(frame);
  const double t3 = now_ms();
  map_ms_.push_back(t2 - t0);
  if (octomap_) octomap_ms_.push_back(t3 - t2);
  ++added_;
  return Status::ok();
}

DatasetDefaults dataset_defaults(const stereo::StereoDataset& d, double resolution_m) {
  DatasetDefaults r;
  const bool kitti = d.format == stereo::DatasetFormat::kKitti;
  r.resolution_m = resolution_m > 0 ? resolution_m : kitti ? 0.05 : 0.02;
  if (d.format == stereo::DatasetFormat::kGridwalk) {
    r.band_rule = "the paper's 2 m to 4 m";
    r.depth_rule = "the paper's 1 m to 10 m";
    return r;
  }
  const stereo::StereoGeometry g = stereo::Rectifier(d.calibration).geometry();
  r.band_far_m = std::sqrt(r.resolution_m * g.left.fx_px * g.baseline_m / kDisparityNoisePx);
  r.band_near_m = 0.5 * r.band_far_m;
  r.depth_near_m = 0.5 * r.band_near_m;
  r.depth_far_m = 2.5 * r.band_far_m;
  r.band_rule = "far: where the depth noise (0.2 px of disparity) is one cell, " +
                format_number(r.band_far_m) + " m; near: half of that";
  r.depth_rule = "half the band's near end to 2.5 times its far end";
  return r;
}

DatasetMapResult map_dataset(const stereo::StereoDataset& dataset, MapBuilder* builder,
                             const DatasetMapOptions& o) {
  DatasetMapResult r;
  r.stopped_at = dataset.size();
  std::unique_ptr<StereoDepth> stereo;
  PinholeCamera true_camera;
  if (o.true_depth) {
    true_camera = stereo::Rectifier(dataset.calibration).geometry().left;
  } else {
    stereo = std::make_unique<StereoDepth>(dataset.calibration, o.stereo);
  }
  for (std::size_t i = o.first_frame; i < dataset.size(); ++i) {
    if (o.interrupted && o.interrupted()) {
      r.interrupted = true;
      r.stopped_at = i;
      break;
    }
    const stereo::DatasetFrame& df = dataset.frames[i];
    const double t0 = now_ms();
    DepthFrame frame;
    std::string problem = df.problem;
    if (problem.empty() && !df.has_pose) problem = df.left_path + ": " + df.pose_note;
    try {
      if (!problem.empty()) {
        // reported below
      } else if (o.true_depth) {
        if (df.depth_path.empty())
          throw InputError(df.left_path + ": no true depth in this layout");
        frame.depth_m = stereo::read_pfm(df.depth_path);
        frame.camera = true_camera;
        frame.X_WC = df.X_WL;
        if (frame.depth_m.cols != true_camera.width_px ||
            frame.depth_m.rows != true_camera.height_px) {
          throw InputError(df.depth_path + " is " + std::to_string(frame.depth_m.cols) + "x" +
                           std::to_string(frame.depth_m.rows) + "; the calibration is for " +
                           std::to_string(true_camera.width_px) + "x" +
                           std::to_string(true_camera.height_px));
        }
      } else {
        const cv::Mat1b left = stereo::read_grey_image(df.left_path);
        const cv::Mat1b right = stereo::read_grey_image(df.right_path);
        if (Status s = stereo->compute(left, right, df.X_WL, &frame); !s)
          throw InputError(df.left_path + ": " + s.message());
      }
    } catch (const InputError& e) {
      problem = e.what();
    }
    const double t1 = now_ms();
    if (problem.empty()) {
      if (r.mapped == 0 && o.first_frame_hook) o.first_frame_hook(i, frame);
      if (Status s = builder->add(frame, static_cast<long long>(i)); !s)
        problem = df.left_path + ": " + s.message();
    }
    if (!problem.empty()) {
      r.failed.push_back({i, problem});
      if (o.on_failure) o.on_failure(r.failed.back());
      if (o.progress) o.progress(i + 1, dataset.size(), "skipped");
      continue;
    }
    ++r.mapped;
    r.depth_ms.push_back(t1 - t0);
    r.total_ms.push_back(now_ms() - t0);
    if (o.progress) {
      o.progress(i + 1, dataset.size(),
                 "depth " + std::to_string(static_cast<int>(t1 - t0)) + " ms, map " +
                     std::to_string(static_cast<int>(builder->map_ms().back())) + " ms");
    }
  }
  return r;
}

}  // namespace gridwalk::map
