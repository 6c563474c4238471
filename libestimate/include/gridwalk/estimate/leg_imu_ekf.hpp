#pragma once
/// @file
/// The robot's own estimate of where it is, from its sensors alone: an extended Kalman filter
/// fusing the trunk IMU with the legs' kinematics, in the style of Bloesch et al., "State
/// Estimation for Legged Robots: Consistent Fusion of Leg Kinematics and IMU" (RSS 2012). The
/// state: the root link's position r, velocity v and orientation R (world), the two soles'
/// points p_L, p_R (world) and the IMU's biases b_a, b_g. The IMU propagates r, v, R; a sole's
/// point stays put while it bears load (a random walk of stance_noise, for slip) and wanders
/// freely in the air (swing_noise); the encoders measure each sole from the root, R^T (p - r).
/// Roll and pitch are observable through gravity; position and yaw are not (they drift with
/// slip and the gyro's bias about the vertical): vision corrects them, either as a pose
/// (update_pose) or as a motion between two instants (clone_pose, then update_motion: the
/// stochastic cloning of Roumeliotis and Burdick, ICRA 2002, so that a relative measurement is
/// weighed against the filter's own motion between the two, not against its absolute pose).

#include <Eigen/Geometry>
#include <array>
#include <limits>

namespace gridwalk::estimate {

struct EkfOptions {
  // The IMU's noise (densities as in SensorOptions: EuRoC's ADIS16448 by default).
  double gyro_noise_density = 1.6968e-4;  //!< [rad/s/sqrt(Hz)]
  double gyro_random_walk = 1.9393e-5;    //!< [rad/s^2/sqrt(Hz)]
  double accel_noise_density = 2.0e-3;    //!< [m/s^2/sqrt(Hz)]
  double accel_random_walk = 3.0e-3;      //!< [m/s^3/sqrt(Hz)]
  /// A loaded sole's point moves by this much per sqrt(s) (slip) [m/sqrt(s)]; an unloaded one's
  /// by swing_noise.
  double stance_noise = 0.002;
  double swing_noise = 1.0;
  /// A loaded sole whose point moves faster than this (the root's velocity and turn through the
  /// legs' kinematics and their rates) slides: for that sample it is let go as in the air.
  double slip_speed = 0.05;  //!< [m/s]
  /// The kinematic measurement's noise (encoders through the legs, link lengths) [m].
  double kinematics_noise_m = 0.003;
  /// A loaded sole stands on a level floor at this height (a flat-ground prior: it makes the
  /// height and the tilt observable from the legs), with this noise [m]; NaN: no such prior.
  double floor_height_m = 0.0;
  double floor_noise_m = 0.002;
  /// A sole bears load above this normal force [N].
  double contact_force_n = 60.0;
  /// The sole and floor's vertical stiffness [N/m]: a loaded sole sinks by its normal force over
  /// this below the floor (the flat-ground prior's height); infinity: rigid.
  double sole_stiffness_n_per_m = std::numeric_limits<double>::infinity();
  /// The initial uncertainty: position [m], velocity [m/s], roll/pitch and yaw [rad], and the
  /// biases [rad/s, m/s^2] (the turn-on biases' spread).
  double initial_position_m = 1e-3, initial_velocity = 0.01;
  double initial_tilt_rad = 0.01, initial_yaw_rad = 1e-3;
  double initial_gyro_bias = 2e-3, initial_accel_bias = 2e-2;
  double gravity = 9.81;
  /// @throws InputError naming every bad field.
  void validate() const;
};

/// Both soles' poses in the root link's frame, from the encoders (left, right).
using SolesInBase = std::array<Eigen::Isometry3d, 2>;

class LegImuEkf {
 public:
  /// dr, dv, dphi (root frame), dp_L, dp_R, db_a, db_g, and a clone of the pose (dr, dphi) at
  /// the last clone_pose() (zero and unused before).
  static constexpr int kStates = 27;
  using Covariance = Eigen::Matrix<double, kStates, kStates>;

  explicit LegImuEkf(const EkfOptions& options = EkfOptions());

  /// Starts at a known pose and velocity, the soles where the kinematics put them.
  void reset(double t, const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& v_W,
             const SolesInBase& soles);
  /// Propagates to time t with the IMU's readings there (the means since the last ones) and the
  /// soles' normal forces [N] (left, right; a sole is loaded above contact_force_n).
  /// @throws InputError when t is not after the last time.
  void predict(double t, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel,
               const std::array<double, 2>& normal_force_n);
  /// The encoders' soles (each in the root frame).
  void update_kinematics(const SolesInBase& soles);
  /// A measured root pose (from vision) with its 6x6 covariance (rotation [rad] in the root
  /// frame first, then position [m] in the world); returns the normalised innovation squared
  /// (chi-square with 6 degrees of freedom) or a negative value when it was rejected as larger
  /// than `gate`.
  double update_pose(const Eigen::Isometry3d& X_WB, const Eigen::Matrix<double, 6, 6>& cov,
                     double gate = 1e9);
  /// Keeps the pose now (with its correlations) for a later update_motion().
  void clone_pose();
  /// Forgets the clone (the next motion has no start).
  void drop_clone();
  bool has_clone() const { return has_clone_; }
  /// The cloned pose as corrected since (a motion's update moves both ends).
  Eigen::Isometry3d cloned_pose() const;
  /// A measured motion of the root from the cloned instant to now, X_B0B1 (the root now in the
  /// root then), with its 6x6 covariance (a perturbation on the right: rotation, then
  /// translation, both in the root's frame now); returns the normalised innovation squared, or
  /// a negative value when rejected as larger than `gate`.
  /// @throws InputError without a clone.
  double update_motion(const Eigen::Isometry3d& X_B0B1, const Eigen::Matrix<double, 6, 6>& cov,
                       double gate = 1e9);

  double time() const { return t_; }
  Eigen::Isometry3d pose() const;  //!< X_WB
  const Eigen::Vector3d& velocity() const { return v_; }
  const Eigen::Vector3d& sole(int i) const { return p_[i]; }
  const Eigen::Vector3d& gyro_bias() const { return bg_; }
  const Eigen::Vector3d& accel_bias() const { return ba_; }
  const Covariance& covariance() const { return P_; }
  /// The 6x6 covariance of pose() (rotation in the root frame, then position).
  Eigen::Matrix<double, 6, 6> pose_covariance() const;

 private:
  void correct(const Eigen::Matrix<double, kStates, 1>& dx);
  // The Kalman update with measurement Jacobian H, innovation y and noise Rm (Joseph form);
  // skipped when the normalised innovation squared is above gate. Returns it (or -1 skipped).
  double update(const Eigen::MatrixXd& H, const Eigen::VectorXd& y, const Eigen::MatrixXd& Rm,
                double gate);
  EkfOptions o_;
  double t_ = 0;
  bool started_ = false;
  Eigen::Vector3d r_ = Eigen::Vector3d::Zero(), v_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  Eigen::Vector3d ba_ = Eigen::Vector3d::Zero(), bg_ = Eigen::Vector3d::Zero();
  std::array<bool, 2> loaded_{{true, true}};
  std::array<double, 2> force_{{0, 0}};
  bool has_clone_ = false;
  Eigen::Vector3d r_clone_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_clone_ = Eigen::Matrix3d::Identity();
  std::array<bool, 2> sliding_{{false, false}};
  double dt_ = 0;                                // of the last prediction
  Eigen::Vector3d w_ = Eigen::Vector3d::Zero();  // the last bias-corrected turn rate
  SolesInBase last_soles_;
  bool has_last_soles_ = false;
  Covariance P_ = Covariance::Identity();
};

}  // namespace gridwalk::estimate
