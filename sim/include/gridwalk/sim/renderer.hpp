#pragma once
/// @file
/// A CPU ray caster for stereo pairs and true depth of a Scene (what OpenHRP rendered for the
/// paper): textured boxes and floor, a pinhole stereo head.

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>

#include "gridwalk/core/camera.hpp"
#include "gridwalk/sim/scene.hpp"
#include "gridwalk/stereo/calibration.hpp"

namespace gridwalk::sim {

/// A rectified pinhole stereo head; the right camera sits baseline_m along the left camera's +x.
/// Defaults: the paper's HRP-2 head.
/// The simulated head's stereo pair, by its images and field of view: square pixels, the
/// principal point in the middle, the right camera baseline_m to the left one's right (identity
/// rectification). The cameras themselves are the project's one model: pinhole(), stereo().
struct CameraModel {
  int width_px = 616;
  int height_px = 472;
  double vfov_deg = 25.4;  //!< vertical field of view [deg]
  double baseline_m = 0.144;

  /// The left camera.
  PinholeCamera pinhole() const;
  /// The rectified pair (doffs 0).
  StereoCamera stereo() const;
  /// The calibration of this head (identity rectification).
  stereo::StereoCalibration calibration() const;
  /// @throws InputError naming every bad field.
  void validate() const;
};

/// The pose of a camera (x right, y down, z forward) at `position` looking along world +x turned
/// by `yaw` about world z and tilted down by `pitch_down` [rad].
Eigen::Isometry3d camera_pose(const Eigen::Vector3d& position, double yaw, double pitch_down);

struct RenderOptions {
  double noise_sigma = 1.0;       //!< Gaussian image noise [grey levels]
  std::uint32_t noise_seed = 1;   //!< with the frame index, seeds the noise of each image
  double texture_scale_m = 0.02;  //!< size of the finest texture blob [m]
  /// Where rays hit nothing: a textured panorama at infinity (disparity 0, as a distant world
  /// would give), or a plain grey that stereo cannot match. The true depth is +inf either way.
  /// The scene's `sky: textured` turns it on too.
  bool textured_sky = false;
  double sky_texture_rad = 0.01;  //!< size of the panorama's finest blob [rad]
  int threads = 1;
};

struct RenderedFrame {
  cv::Mat1b left, right;
  cv::Mat1f
      depth_m;  //!< left camera: distance along the optical axis [m]; +inf where nothing is hit
};

/// A box at any pose, for snapshots (the robot's link boxes).
struct OrientedBox {
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();  //!< box centre and axes
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();
  cv::Vec3b bgr{200, 200, 200};
};

class Renderer {
 public:
  /// @throws InputError when the camera or options are invalid.
  Renderer(const Scene& scene, const CameraModel& camera,
           const RenderOptions& options = RenderOptions());

  /// Renders the pair whose left camera is at X_WC; `frame` varies the noise from frame to frame.
  RenderedFrame render_stereo(const Eigen::Isometry3d& X_WC, std::uint64_t frame = 0) const;

  /// One camera: grey image (no noise) and depth along the optical axis.
  void render_view(const Eigen::Isometry3d& X_WC, cv::Mat1b* image, cv::Mat1f* depth_m) const;

  /// A colour picture for people (the paper's Fig. 14): floor tiles of 1 m, the scene's solids
  /// see-through (`scene_alpha` opaque) so that what is inside the openings shows, and `boxes`
  /// opaque, shaded by a light from above.
  cv::Mat3b render_snapshot(const Eigen::Isometry3d& X_WC, const std::vector<OrientedBox>& boxes,
                            double scene_alpha = 0.45) const;

  const CameraModel& camera() const { return camera_; }
  const Scene& scene() const { return scene_; }

 private:
  void add_noise(cv::Mat1b* image, std::uint64_t seed) const;
  Scene scene_;
  std::vector<Box> solids_;
  CameraModel camera_;
  RenderOptions options_;
};

}  // namespace gridwalk::sim
