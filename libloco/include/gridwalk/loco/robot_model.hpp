#pragma once
/// @file
/// A humanoid loaded from URDF (urdfdom): its joints, link geometry and masses, and its
/// kinematics and inverse dynamics computed by Simbody.

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

namespace gridwalk::loco {

/// A movable (revolute, continuous or prismatic) joint of the model.
struct JointInfo {
  std::string name;
  std::string parent_link, child_link;
  double lower = 0, upper = 0;  //!< position limits [rad or m] (+-inf when continuous)
  double effort = 0;            //!< torque or force limit [N m or N] (0 = none given)
  double velocity = 0;          //!< speed limit [rad/s or m/s] (0 = none given)
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  //!< unit axis in the child link's frame
};

/// A box of a link's collision geometry (other URDF shapes are stored as their bounding boxes).
struct LinkBox {
  int link = 0;
  Eigen::Isometry3d X_LG =
      Eigen::Isometry3d::Identity();               //!< the box centre and axes in the link frame
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  //!< edge lengths [m]
};

/// A whole-body configuration: the root link's pose and every joint's position (model order).
struct Posture {
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q;
};

/// Velocities and accelerations of a posture: base angular and linear velocity in the world
/// frame (of the root link's origin), then the joint rates.
struct PostureRates {
  Eigen::Vector3d w_WB = Eigen::Vector3d::Zero(), v_WB = Eigen::Vector3d::Zero();
  Eigen::VectorXd qd;
  Eigen::Vector3d wd_WB = Eigen::Vector3d::Zero(), vd_WB = Eigen::Vector3d::Zero();
  Eigen::VectorXd qdd;
};

class RobotState;

/// A humanoid as its URDF describes it: joints, links, masses, collision geometry, and the
/// Simbody multibody system that computes its kinematics and dynamics. Immutable once loaded;
/// copies share one description, so one model serves the planner, the generator, the estimator
/// and the simulator, from any number of threads (Simbody's realizations of their states take
/// turns: its System counts them). A posture and what follows from it (link poses, the CoM,
/// Jacobians) live in a RobotState, one per user (as Pinocchio's Model and Data, or Drake's
/// System and Context).
class RobotModel {
 public:
  /// @throws InputError naming the file and what is wrong (unreadable, not URDF, unsupported
  /// joint type, a link without a mass where one is needed).
  static RobotModel load(const std::string& urdf_path);
  static RobotModel from_string(const std::string& urdf_xml, const std::string& source);

  RobotModel(const RobotModel&) = default;
  RobotModel& operator=(const RobotModel&) = default;
  RobotModel(RobotModel&&) noexcept = default;
  RobotModel& operator=(RobotModel&&) noexcept = default;
  ~RobotModel();

  const std::string& name() const;
  const std::string& source() const;
  /// The URDF the model was read from.
  const std::string& urdf_xml() const;
  const std::string& root_link() const;
  const std::vector<JointInfo>& joints() const;
  int num_joints() const { return static_cast<int>(joints().size()); }
  /// -1 when there is no such movable joint.
  int joint_index(const std::string& name) const;
  /// @throws InputError naming the joint when it does not exist.
  int require_joint(const std::string& name) const;
  const std::vector<std::string>& links() const;
  int link_index(const std::string& name) const;
  int require_link(const std::string& name) const;
  double link_mass(int link) const;
  /// Total mass of the links [kg].
  double mass() const;
  /// The links' collision geometry as boxes: boxes, cylinders and spheres bounded, meshes by
  /// their vertices' bounds in the link frame (read by assimp; `package://` URIs resolved as
  /// detail::resolve_mesh_path says).
  const std::vector<LinkBox>& collision_boxes() const;
  /// Collision meshes that could not be found or read ("link L: URI (why)"): the planner and the
  /// gate simulation refuse a robot with any.
  const std::vector<std::string>& missing_collision_geometry() const;

  /// A posture with every joint at 0 (clamped into its limits) and the root at the origin.
  Posture zero_posture() const;
  /// Whether two models share one description (copies of one loaded model).
  bool same_as(const RobotModel& other) const { return impl_ == other.impl_; }

 private:
  friend class RobotState;
  struct Impl;
  explicit RobotModel(std::shared_ptr<const Impl> impl);
  std::shared_ptr<const Impl> impl_;
};

/// A posture of one robot and its kinematics (a Simbody state realized to positions): what a
/// user of the model changes. Copyable; each copy is independent. Not for two threads at once
/// (give each its own).
class RobotState {
 public:
  /// At the model's zero posture.
  explicit RobotState(const RobotModel& model);
  RobotState(const RobotModel& model, const Posture& posture);
  RobotState(const RobotState& other);
  RobotState& operator=(const RobotState& other);
  RobotState(RobotState&&) noexcept;
  RobotState& operator=(RobotState&&) noexcept;
  ~RobotState();

  const RobotModel& model() const { return model_; }
  /// @throws InputError when the posture's joint count is not the model's.
  void set_posture(const Posture& posture);
  const Posture& posture() const { return posture_; }
  /// The link's frame in the world at the posture.
  Eigen::Isometry3d link_pose(int link) const;
  /// Centre of mass in the world frame [m].
  Eigen::Vector3d com() const;
  /// d p_WP / d (base twist [w, v] in the world, joint rates) for a point fixed in a link: 3 x (6 +
  /// n).
  Eigen::MatrixXd point_jacobian(int link, const Eigen::Vector3d& p_L) const;

  /// Inverse dynamics: sets the posture and its rates, and gives the wrench the environment must
  /// apply to the robot (about the world origin, in the world frame: moment, force) to produce
  /// these accelerations under gravity g along -z.
  void required_wrench(const Posture& posture, const PostureRates& rates, Eigen::Vector3d* moment_W,
                       Eigen::Vector3d* force_W, double gravity = 9.81);

 private:
  struct Data;
  RobotModel model_;
  Posture posture_;
  std::unique_ptr<Data> data_;
};

/// The project's own robot (datasets/robot/gridwalker.urdf): $GRIDWALK_ROBOT_URDF if set, else the
/// source tree's copy, else the installed one (<prefix>/share/gridwalk/robot/gridwalker.urdf).
std::string default_robot_path();

/// The zero-moment point on the floor z = 0 of a wrench (moment about the world origin, force).
Eigen::Vector2d zmp_of_wrench(const Eigen::Vector3d& moment_W, const Eigen::Vector3d& force_W);

}  // namespace gridwalk::loco
