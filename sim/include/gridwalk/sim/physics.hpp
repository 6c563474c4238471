#pragma once
/// @file
/// The humanoid in Simbody physics: a free-floating base, joints driven by PD torques (with the
/// URDF's effort limits) tracking a whole-body pattern, brick soles in compliant contact with the
/// floor, an optional light stabilizer, and the measurements that decide whether it fell.
///
/// Two schemes (PhysicsOptions::scheme):
/// - "fixed-step" (default): a penalty force at each penetrating corner of the sole bricks (a
///   linear spring with Hunt-Crossley dissipation, as Simbody's BrickHalfSpacePenalty) and
///   friction as a tangential spring-damper per corner anchored where the corner touched down,
///   capped by Coulomb's cone (the anchor slides when the cone is exceeded): soles stick with no
///   velocity regularisation. Integrated by semi-explicit Euler at a fixed step, one force
///   evaluation (one realization to Acceleration) a step.
/// - "simbody": Simbody's CompliantContactSubsystem with BrickHalfSpacePenalty (friction
///   regularised by a transition velocity) and its error-controlled integrators.

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "gridwalk/loco/pattern_generator.hpp"
#include "gridwalk/loco/robot_config.hpp"
#include "gridwalk/sim/scene.hpp"

namespace gridwalk::sim {

/// The robot's sensors, sampled at every trace row (record_dt_s; 5 ms: 200 Hz, the rate of
/// EuRoC's ADIS16448). The IMU sits at the root link's origin, axes along it: the gyro gives
/// the angular velocity, the accelerometer the specific force (acceleration less gravity), both
/// in that frame, as means over the sample interval (the delta angle and delta velocity of an
/// IMU's decimation filter), each with white noise (density sigma: sigma sqrt(rate) a sample) and a
/// bias that starts at a draw of N(0, initial sigma) per axis and then walks (density sigma: sigma
/// sqrt(dt) a sample). Defaults: the ADIS16448 of EuRoC's imu0/sensor.yaml (the turn-on biases
/// of its data sheet's order). Encoders: every joint's angle rounded to the resolution. The
/// soles' force sensors: the normal force with white noise.
struct SensorOptions {
  bool enabled = false;
  double gyro_noise_density = 1.6968e-4;      //!< [rad/s/sqrt(Hz)]
  double gyro_random_walk = 1.9393e-5;        //!< [rad/s^2/sqrt(Hz)]
  double gyro_bias_initial = 2e-3;            //!< [rad/s]
  double accel_noise_density = 2.0e-3;        //!< [m/s^2/sqrt(Hz)]
  double accel_random_walk = 3.0e-3;          //!< [m/s^3/sqrt(Hz)]
  double accel_bias_initial = 2e-2;           //!< [m/s^2]
  double encoder_resolution_rad = 9.5874e-5;  //!< 2 pi / 2^16: a 16-bit encoder at the joint
  double force_noise_n = 2.0;                 //!< [N]
  std::uint64_t seed = 1;
  /// @throws InputError naming every bad field.
  void validate() const;
};

/// What the sensors read at one time (never the truth: see BaseTruth).
struct SensorSample {
  double t = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   //!< [rad/s], IMU frame
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  //!< specific force [m/s^2], IMU frame
  Eigen::VectorXd joints;  //!< encoder angles [rad], in the robot model's joint order
  double force_left_n = 0, force_right_n = 0;  //!< the soles' normal forces [N]
};

/// The truth at a sensor sample: for scoring and tests, never for an estimator.
struct BaseTruth {
  double t = 0;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();  //!< root link in the world
  Eigen::Vector3d v_WB = Eigen::Vector3d::Zero();          //!< its origin's velocity, world
  Eigen::Vector3d omega_B = Eigen::Vector3d::Zero();       //!< angular velocity, root frame
  Eigen::Vector3d a_WB = Eigen::Vector3d::Zero();          //!< origin acceleration, world
  /// What an ideal IMU reads: the means since the last sample (the angle turned over the
  /// interval; the velocity gained less gravity, in the frame halfway through the turn).
  Eigen::Vector3d omega_mean_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d specific_force_mean_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero(), accel_bias = Eigen::Vector3d::Zero();
  Eigen::Isometry3d X_WS[2];  //!< the soles (left, right) in the world
};

struct PhysicsOptions {
  std::string scheme = "fixed-step";  //!< "fixed-step" or "simbody" (see the file's comment)
  double fixed_step_s = 1.0 / 2400;   //!< the fixed-step scheme's step [s]; divides record_dt_s
  // The simbody scheme:
  std::string integrator = "semi-explicit-euler2";  //!< or "runge-kutta-merson", "cpodes"
  double accuracy = 1e-3;                           //!< integrator accuracy
  double max_step_s = 1e-3;                         //!< largest integration step [s]
  double record_dt_s = 0.005;                       //!< measurements and trace every 5 ms
  /// The pose of every link's collision box this often (a multiple of record_dt_s; 0: never),
  /// for the report's snapshots and 3D view.
  double posture_dt_s = 0.1;
  double mass_scale = 1.0;  //!< every link's mass and inertia times this (robustness checks)
  // Contact: Simbody's BrickHalfSpacePenalty between brick soles and the floor.
  /// [N/m] the material's stiffness at a penetrating corner; the sole and the floor are of it,
  /// in series, so that a corner's spring is half of it (as Simbody combines two surfaces)
  double contact_stiffness = 1e5;
  double contact_dissipation = 2.0;  //!< Hunt-Crossley dissipation [s/m]
  double static_friction = 1.0, dynamic_friction = 0.8;
  /// One coefficient for both (`--friction MU`): static MU, dynamic kDynamicToStatic MU, the
  /// ratio of the defaults.
  static constexpr double kDynamicToStatic = 0.8;
  void set_friction(double mu) {
    static_friction = mu;
    dynamic_friction = kDynamicToStatic * mu;
  }
  /// [m/s] (simbody scheme) friction's stick-slip regularisation: loaded soles creep at a fraction
  /// of it; 1e-3 halves the slip but needs ten times smaller steps.
  double transition_velocity = 1e-2;
  /// (fixed-step scheme) the anchored friction spring and its damper, per corner.
  double friction_stiffness = 1e5;  //!< [N/m]
  double friction_damping = 100;    //!< [N s/m]
  // Joint servo: tau = kp (q_ref - q) + kd (qd_ref - qd), clamped to the URDF effort.
  double kp_leg = 10000, kd_leg = 100;  //!< [N m/rad], [N m s/rad]
  double kp_body = 600, kd_body = 12;   //!< trunk, neck and arms
  /// Caps of each joint's gains by its effective inertia I: kp <= I w^2, kd <= I / tau.
  double servo_bandwidth_max = 1000;        //!< w [rad/s]
  double servo_time_constant_min_s = 5e-4;  //!< tau [s]
  /// The stabilizer: the stance ankles' references move with the trunk's tilt error and rate.
  bool stabilizer = true;
  double stabilizer_gain = 0.5, stabilizer_damping = 0.05;  //!< [rad/rad], [rad s/rad]
  double extra_stand_s = 0.0;  //!< keep standing this long after the pattern ends
  /// The feet: links named here, or (empty) the children of LLEG_ANKLE_R and RLEG_ANKLE_R.
  std::string left_foot, right_foot;
  /// The sole bricks in the foot link frames (centre, half sizes) for robots whose feet carry no
  /// collision box (meshes); size zero: the feet's collision boxes.
  Eigen::Vector3d left_sole_center = Eigen::Vector3d::Zero(),
                  right_sole_center = Eigen::Vector3d::Zero();
  Eigen::Vector3d sole_half_size = Eigen::Vector3d::Zero();
  // The measurements' thresholds.
  double load_threshold_n = 10;       //!< a sole loaded with more counts in the CoP's support [N]
  double stance_load_fraction = 0.1;  //!< of the weight: a planned stance sole's slip is counted
  double floor_touch_m = 0.003;       //!< a body other than the soles this low touches the floor
  double fall_tilt_deg = 20;          //!< fallen: the trunk tilts more ...
  double fall_height_fraction = 0.6;  //!< ... or the base sinks below this share of its height
  double gravity = 9.81;              //!< [m/s^2]
  SensorOptions sensors;              //!< off by default
  /// @throws InputError naming every bad field.
  void validate() const;
};

/// One row of the trace (every record_dt_s).
struct TraceRow {
  double t = 0;
  Eigen::Vector3d base = Eigen::Vector3d::Zero();  //!< root link origin, world [m]
  double trunk_roll_deg = 0, trunk_pitch_deg = 0;
  Eigen::Vector2d cop = Eigen::Vector2d::Zero();  //!< from the measured sole contact forces
  double cop_margin_m = 0;  //!< CoP to the edges of the soles in contact (negative: outside)
  double normal_force_left = 0, normal_force_right = 0;  //!< [N]
  double slip_m = 0;  //!< horizontal drift of the stance soles since the stance began
  bool scene_contact = false, floor_contact_other = false;
};

/// Every link collision box's world pose at one time.
struct PostureSample {
  double t = 0;
  std::vector<Eigen::Isometry3d> boxes;  //!< in the order of WalkResult::box_links
};

struct WalkResult {
  bool fell = false;
  std::string fall_reason;
  double fall_time_s = -1;
  double max_trunk_tilt_deg = 0, max_trunk_roll_deg = 0, max_trunk_pitch_deg = 0;
  double max_slip_m = 0;   //!< largest drift of a sole during one stance [m]
  int scene_contacts = 0;  //!< samples with a robot link touching a scene body
  /// The smallest distance between a robot link's collision box and a scene body, every 5 ms
  /// (0 while touching; -1 without scene bodies) [m].
  double min_clearance_m = -1;
  std::string min_clearance_link;  //!< the robot link and when [s]
  double min_clearance_t_s = 0;
  std::vector<std::string> scene_contact_links;
  bool other_body_on_floor = false;
  double standing_height_m = 0, min_base_height_m = 0;
  double min_cop_margin_m = 0;  //!< over samples with at least one sole loaded
  double sim_time_s = 0, wall_time_s = 0;
  std::string scheme;  //!< the scheme that ran
  long integrator_steps = 0, force_evaluations = 0;
  long measured_steps = 0;  //!< states measured: every internal integration step
  /// Joints whose servo hit the URDF's effort limit, with the share of measured steps it did.
  std::vector<std::pair<std::string, double>> saturated_joints;
  std::vector<TraceRow> trace;
  /// The robot's collision boxes: their links, half sizes, and poses every posture_dt_s.
  std::vector<std::string> box_links;
  std::vector<Eigen::Vector3d> box_half_sizes;
  std::vector<PostureSample> postures;
  loco::SoleShape sole;  //!< the sole rectangle in its sole frame
  /// With options.sensors.enabled: the sensors and the truth at every trace row.
  std::vector<SensorSample> sensors;
  std::vector<BaseTruth> truth;
};

/// Runs a pattern in physics. The robot is the model's (its URDF, built again in its own Simbody
/// system); its legs as the pattern generator reads them; the scene's boxes and gates are
/// obstacles whose touches are counted.
/// The robot configuration's feet (the legs' last joints' links), servo gains and (where it
/// gives them) sole bricks, their bottom faces at the sole frames.
void apply_robot_config(const loco::RobotConfig& config, const loco::RobotModel& model,
                        PhysicsOptions* options);

namespace detail {
/// The spectral radius of the fixed step's servo iteration, linearized: the servoed joints'
/// semi-explicit Euler step u+ = u + h M^-1 (-Kp x - Kd u), x+ = x + h u+ (M^-1 the joints'
/// block of the inverse mass matrix, Kp and Kd the gains): above 1 the servos chatter.
double servo_step_radius(const Eigen::MatrixXd& Minv_joints, double h,
                         const std::vector<double>& kp, const std::vector<double>& kd);
/// Lowers the gains (both by 0.8 a round) of the joints the worst unstable mode moves most, until
/// the radius is at most 1 (50 rounds at most). Each joint's own caps keep it stable alone;
/// light joints in a chain (a wrist and its fingers) coupled through the mass matrix can still
/// be unstable together. Returns the rounds taken (0: the gains were stable as given).
int stabilize_servo_gains(const Eigen::MatrixXd& Minv_joints, double h, std::vector<double>* kp,
                          std::vector<double>* kd);
}  // namespace detail

class WalkSimulator {
 public:
  /// @throws InputError when the robot, scene or options are bad.
  WalkSimulator(const loco::RobotModel& robot, const Scene& scene, const PhysicsOptions& options);
  ~WalkSimulator();
  /// The whole pattern (and options().extra_stand_s), then the summary.
  WalkResult run(const loco::Pattern& pattern);

  /// The soles' contact against the robot's weight standing on one of them at `posture` (start()
  /// checks its first posture so): standing on one sole, its corners' springs (each half the
  /// contact stiffness k) hold 4 (k/2) h^2 against its tipping (h the brick's half width or
  /// length), and the weight tips it with m g z (z the mass centre's height).
  /// @throws InputError naming both figures and the stiffness that would hold it, where the
  /// springs hold less (the robot would rock over the sole's edge whatever its ankles do).
  void check_soles(const loco::Posture& posture) const;
  // Step by step, for a closed loop: start() at the pattern's first posture; advance_to() as far
  // as wanted (false once the robot fell); the pattern may grow or be spliced between calls past
  // the current time (it is read by reference); finish() for the summary.
  void start(const loco::Pattern& pattern);
  bool advance_to(double t);
  WalkResult finish();
  double time() const;
  const WalkResult& result() const;  //!< so far
  int link_index(const std::string& name) const;
  Eigen::Isometry3d link_pose(int link) const;  //!< now, in the world
  /// The world-frame bounds of every link's collision box now.
  void link_bounds(Eigen::Vector3d* min, Eigen::Vector3d* max) const;

  struct Impl;  // (public so that the servo force element in the .cpp can see it)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace gridwalk::sim
