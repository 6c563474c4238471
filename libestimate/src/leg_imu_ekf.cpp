#include "gridwalk/estimate/leg_imu_ekf.hpp"

#include <cmath>
#include <limits>

#include "gridwalk/core/error.hpp"

namespace gridwalk::estimate {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return S;
}

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-12) return Eigen::Matrix3d::Identity() + skew(w);
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

Eigen::Vector3d log_so3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// The error state's blocks.
constexpr int kR = 0, kV = 3, kPhi = 6, kP0 = 9, kBa = 15, kBg = 18, kCr = 21, kCphi = 24;

}  // namespace

void EkfOptions::validate() const {
  FieldErrors e;
  auto non_negative = [&](const char* name, double v) {
    if (!(v >= 0) || !std::isfinite(v)) e.add(name, format_number(v), ">= 0");
  };
  auto positive = [&](const char* name, double v) {
    if (!(v > 0) || !std::isfinite(v)) e.add(name, format_number(v), "> 0");
  };
  non_negative("gyro-noise-density", gyro_noise_density);
  non_negative("gyro-random-walk", gyro_random_walk);
  non_negative("accel-noise-density", accel_noise_density);
  non_negative("accel-random-walk", accel_random_walk);
  positive("stance-noise", stance_noise);
  positive("swing-noise", swing_noise);
  positive("slip-speed", slip_speed);
  positive("kinematics-noise", kinematics_noise_m);
  positive("floor-noise", floor_noise_m);
  if (std::isinf(floor_height_m))
    e.add("floor-height", format_number(floor_height_m), "finite or NaN (none)");
  non_negative("contact-force", contact_force_n);
  if (!(sole_stiffness_n_per_m > 0))
    e.add("sole-stiffness", format_number(sole_stiffness_n_per_m), "> 0 N/m (infinity: rigid)");
  positive("initial-position", initial_position_m);
  positive("initial-velocity", initial_velocity);
  positive("initial-tilt", initial_tilt_rad);
  positive("initial-yaw", initial_yaw_rad);
  positive("initial-gyro-bias", initial_gyro_bias);
  positive("initial-accel-bias", initial_accel_bias);
  positive("gravity", gravity);
  e.throw_if_any("bad estimator options");
}

LegImuEkf::LegImuEkf(const EkfOptions& options) : o_(options) { o_.validate(); }

void LegImuEkf::reset(double t, const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& v_W,
                      const SolesInBase& soles) {
  t_ = t;
  started_ = true;
  R_ = X_WB.linear();
  r_ = X_WB.translation();
  v_ = v_W;
  for (int i = 0; i < 2; ++i) p_[i] = r_ + R_ * soles[static_cast<std::size_t>(i)].translation();
  ba_.setZero();
  bg_.setZero();
  sliding_ = {false, false};
  has_last_soles_ = false;
  has_clone_ = false;
  P_.setZero();
  const auto sq = [](double x) { return x * x; };
  P_.block<3, 3>(kR, kR).diagonal().setConstant(sq(o_.initial_position_m));
  P_.block<3, 3>(kV, kV).diagonal().setConstant(sq(o_.initial_velocity));
  P_.block<3, 3>(kPhi, kPhi).diagonal() << sq(o_.initial_tilt_rad), sq(o_.initial_tilt_rad),
      sq(o_.initial_yaw_rad);
  for (int i = 0; i < 2; ++i)
    P_.block<3, 3>(kP0 + 3 * i, kP0 + 3 * i)
        .diagonal()
        .setConstant(sq(o_.initial_position_m) + sq(o_.kinematics_noise_m));
  P_.block<3, 3>(kBa, kBa).diagonal().setConstant(sq(o_.initial_accel_bias));
  P_.block<3, 3>(kBg, kBg).diagonal().setConstant(sq(o_.initial_gyro_bias));
}

void LegImuEkf::predict(double t, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel,
                        const std::array<double, 2>& normal_force_n) {
  if (!started_) throw InputError("estimator: predict() before reset()");
  const std::array<bool, 2> loaded = {normal_force_n[0] > o_.contact_force_n,
                                      normal_force_n[1] > o_.contact_force_n};
  const double dt = t - t_;
  if (!(dt > 0))
    throw InputError("estimator: IMU time " + format_number(t) + " s is not after " +
                     format_number(t_) + " s");
  const Eigen::Vector3d w = gyro - bg_, f = accel - ba_;
  const Eigen::Vector3d g(0, 0, -o_.gravity);
  // The readings are means over the interval: the specific force in the frame halfway through
  // the turn.
  const Eigen::Matrix3d R_mid = R_ * exp_so3(0.5 * dt * w);
  const Eigen::Vector3d a = R_mid * f + g;
  // The error state's transition, to first order (and the position's second-order terms).
  Covariance F = Covariance::Identity();
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d Rf = R_mid * skew(f);
  F.block<3, 3>(kR, kV) = dt * I;
  F.block<3, 3>(kR, kPhi) = -0.5 * dt * dt * Rf;
  F.block<3, 3>(kR, kBa) = -0.5 * dt * dt * R_mid;
  F.block<3, 3>(kV, kPhi) = -dt * Rf;
  F.block<3, 3>(kV, kBa) = -dt * R_mid;
  F.block<3, 3>(kPhi, kPhi) = exp_so3(-dt * w);
  F.block<3, 3>(kPhi, kBg) = -dt * I;
  Covariance Q = Covariance::Zero();
  const auto sq = [](double x) { return x * x; };
  Q.block<3, 3>(kV, kV).diagonal().setConstant(sq(o_.accel_noise_density) * dt);
  Q.block<3, 3>(kR, kR).diagonal().setConstant(sq(o_.accel_noise_density) * dt * dt * dt / 3);
  Q.block<3, 3>(kPhi, kPhi).diagonal().setConstant(sq(o_.gyro_noise_density) * dt);
  for (int i = 0; i < 2; ++i) {
    const double s = loaded[static_cast<std::size_t>(i)] ? o_.stance_noise : o_.swing_noise;
    Q.block<3, 3>(kP0 + 3 * i, kP0 + 3 * i).diagonal().setConstant(sq(s) * dt);
  }
  Q.block<3, 3>(kBa, kBa).diagonal().setConstant(sq(o_.accel_random_walk) * dt);
  Q.block<3, 3>(kBg, kBg).diagonal().setConstant(sq(o_.gyro_random_walk) * dt);
  P_ = F * P_ * F.transpose() + Q;
  P_ = 0.5 * (P_ + P_.transpose());
  r_ += dt * v_ + 0.5 * dt * dt * a;
  v_ += dt * a;
  R_ = R_ * exp_so3(dt * w);
  loaded_ = loaded;
  force_ = normal_force_n;
  dt_ = dt;
  w_ = w;
  t_ = t;
}

void LegImuEkf::correct(const Eigen::Matrix<double, kStates, 1>& dx) {
  r_ += dx.segment<3>(kR);
  v_ += dx.segment<3>(kV);
  R_ = R_ * exp_so3(dx.segment<3>(kPhi));
  for (int i = 0; i < 2; ++i) p_[i] += dx.segment<3>(kP0 + 3 * i);
  ba_ += dx.segment<3>(kBa);
  bg_ += dx.segment<3>(kBg);
  // Keep R a rotation.
  const Eigen::Quaterniond q(R_);
  R_ = q.normalized().toRotationMatrix();
  if (has_clone_) {
    r_clone_ += dx.segment<3>(kCr);
    R_clone_ = Eigen::Quaterniond(R_clone_ * exp_so3(dx.segment<3>(kCphi)))
                   .normalized()
                   .toRotationMatrix();
  }
}

void LegImuEkf::update_kinematics(const SolesInBase& soles) {
  if (!started_) throw InputError("estimator: update_kinematics() before reset()");
  // A loaded sole sliding: its point's velocity from the root's and the legs' rates.
  for (int i = 0; i < 2; ++i) {
    const std::size_t f = static_cast<std::size_t>(i);
    sliding_[f] = false;
    if (!loaded_[f] || !has_last_soles_ || !(dt_ > 0)) continue;
    const Eigen::Vector3d s = soles[f].translation();
    const Eigen::Vector3d s_rate = (s - last_soles_[f].translation()) / dt_;
    const Eigen::Vector3d u = v_ + R_ * (w_.cross(s) + s_rate);
    if (u.norm() > o_.slip_speed) {
      sliding_[f] = true;
      P_.block<3, 3>(kP0 + 3 * i, kP0 + 3 * i).diagonal().array() +=
          (o_.swing_noise * o_.swing_noise - o_.stance_noise * o_.stance_noise) * dt_;
    }
  }
  last_soles_ = soles;
  has_last_soles_ = true;
  // The kinematics of both soles, then the floor under each loaded one that does not slide.
  const bool floor = !std::isnan(o_.floor_height_m);
  int n_floor = 0;
  for (int i = 0; i < 2; ++i)
    n_floor +=
        floor && loaded_[static_cast<std::size_t>(i)] && !sliding_[static_cast<std::size_t>(i)];
  const int M = 6 + n_floor;
  Eigen::Matrix<double, Eigen::Dynamic, kStates> H =
      Eigen::Matrix<double, Eigen::Dynamic, kStates>::Zero(M, kStates);
  Eigen::VectorXd y(M);
  Eigen::VectorXd noise = Eigen::VectorXd::Constant(M, o_.kinematics_noise_m);
  const Eigen::Matrix3d Rt = R_.transpose();
  for (int i = 0, row = 6; i < 2; ++i) {
    const std::size_t f = static_cast<std::size_t>(i);
    if (!(floor && loaded_[f] && !sliding_[f])) continue;
    H(row, kP0 + 3 * i + 2) = 1;
    const double sink = std::isinf(o_.sole_stiffness_n_per_m)
                            ? 0.0
                            : std::max(0.0, force_[f]) / o_.sole_stiffness_n_per_m;
    y(row) = o_.floor_height_m - sink - p_[i].z();
    noise(row) = o_.floor_noise_m;
    ++row;
  }
  for (int i = 0; i < 2; ++i) {
    const Eigen::Vector3d h = Rt * (p_[i] - r_);
    y.segment<3>(3 * i) = soles[static_cast<std::size_t>(i)].translation() - h;
    H.block<3, 3>(3 * i, kR) = -Rt;
    H.block<3, 3>(3 * i, kPhi) = skew(h);
    H.block<3, 3>(3 * i, kP0 + 3 * i) = Rt;
  }
  update(H, y, noise.array().square().matrix().asDiagonal(),
         std::numeric_limits<double>::infinity());
}

double LegImuEkf::update(const Eigen::MatrixXd& H, const Eigen::VectorXd& y,
                         const Eigen::MatrixXd& Rm, double gate) {
  const Eigen::MatrixXd S_inv = (H * P_ * H.transpose() + Rm).inverse();
  const double nis = y.dot(S_inv * y);
  if (!(nis <= gate)) return -1.0;
  const Eigen::Matrix<double, kStates, Eigen::Dynamic> K = P_ * H.transpose() * S_inv;
  const Covariance IKH = Covariance::Identity() - K * H;
  P_ = IKH * P_ * IKH.transpose() + K * Rm * K.transpose();
  correct(K * y);
  return nis;
}

double LegImuEkf::update_pose(const Eigen::Isometry3d& X_WB, const Eigen::Matrix<double, 6, 6>& cov,
                              double gate) {
  if (!started_) throw InputError("estimator: update_pose() before reset()");
  Eigen::Matrix<double, 6, kStates> H = Eigen::Matrix<double, 6, kStates>::Zero();
  H.block<3, 3>(0, kPhi).setIdentity();
  H.block<3, 3>(3, kR).setIdentity();
  Eigen::Matrix<double, 6, 1> y;
  y.head<3>() = log_so3(R_.transpose() * X_WB.linear());
  y.tail<3>() = X_WB.translation() - r_;
  return update(H, y, cov, gate);
}

void LegImuEkf::clone_pose() {
  if (!started_) throw InputError("estimator: clone_pose() before reset()");
  r_clone_ = r_;
  R_clone_ = R_;
  has_clone_ = true;
  // The clone's error is the pose's error now: its rows and columns are the pose's.
  Eigen::Matrix<int, 6, 1> from;
  from << kR, kR + 1, kR + 2, kPhi, kPhi + 1, kPhi + 2;
  for (int a = 0; a < 6; ++a) {
    const int ca = kCr + a;
    for (int j = 0; j < kStates; ++j) P_(ca, j) = j >= kCr ? 0.0 : P_(from(a), j);
  }
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b) P_(kCr + a, kCr + b) = P_(from(a), from(b));
  for (int a = 0; a < 6; ++a)
    for (int j = 0; j < kStates; ++j) P_(j, kCr + a) = P_(kCr + a, j);
}

void LegImuEkf::drop_clone() {
  has_clone_ = false;
  P_.middleRows<6>(kCr).setZero();
  P_.middleCols<6>(kCr).setZero();
}

double LegImuEkf::update_motion(const Eigen::Isometry3d& X_B0B1,
                                const Eigen::Matrix<double, 6, 6>& cov, double gate) {
  if (!has_clone_) throw InputError("estimator: update_motion() without clone_pose()");
  // The predicted motion: rotation R_c^T R, translation R_c^T (r - r_c) (in the clone's frame).
  const Eigen::Matrix3d dR = R_clone_.transpose() * R_;
  const Eigen::Vector3d dt = R_clone_.transpose() * (r_ - r_clone_);
  Eigen::Matrix<double, 6, kStates> H = Eigen::Matrix<double, 6, kStates>::Zero();
  // Rotation residual log(dR^T Z) ~ dphi - dR^T dphi_c.
  H.block<3, 3>(0, kPhi).setIdentity();
  H.block<3, 3>(0, kCphi) = -dR.transpose();
  // Translation residual R_c^T (dr - dr_c) + [dt]x dphi_c, in the clone's frame.
  H.block<3, 3>(3, kR) = R_clone_.transpose();
  H.block<3, 3>(3, kCr) = -R_clone_.transpose();
  H.block<3, 3>(3, kCphi) = skew(dt);
  Eigen::Matrix<double, 6, 1> y;
  y.head<3>() = log_so3(dR.transpose() * X_B0B1.linear());
  y.tail<3>() = X_B0B1.translation() - dt;
  // The measurement's translation perturbation is in the root's frame now: into the clone's.
  Eigen::Matrix<double, 6, 6> T = Eigen::Matrix<double, 6, 6>::Identity();
  T.block<3, 3>(3, 3) = X_B0B1.linear();
  return update(H, y, T * cov * T.transpose(), gate);
}

Eigen::Isometry3d LegImuEkf::cloned_pose() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R_clone_;
  X.translation() = r_clone_;
  return X;
}

Eigen::Isometry3d LegImuEkf::pose() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R_;
  X.translation() = r_;
  return X;
}

Eigen::Matrix<double, 6, 6> LegImuEkf::pose_covariance() const {
  Eigen::Matrix<double, 6, 6> C;
  C.block<3, 3>(0, 0) = P_.block<3, 3>(kPhi, kPhi);
  C.block<3, 3>(0, 3) = P_.block<3, 3>(kPhi, kR);
  C.block<3, 3>(3, 0) = P_.block<3, 3>(kR, kPhi);
  C.block<3, 3>(3, 3) = P_.block<3, 3>(kR, kR);
  return C;
}

}  // namespace gridwalk::estimate
