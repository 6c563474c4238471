#pragma once
/// @file
/// The Simbody adapter of the robot model: a URDF's links and joints added to a Simbody matter
/// subsystem (fixed -> Weld, revolute and continuous -> Pin, prismatic -> Slider, the root ->
/// Free). One builder serves the planner's kinematics (RobotModel) and the physics simulation.
/// The only loco header that includes Simbody.

#include "gridwalk/loco/simbody.hpp"

#include <map>
#include <string>
#include <vector>

#include "gridwalk/loco/robot_model.hpp"

namespace gridwalk::loco {

/// What a URDF says, without Simbody types.
struct RobotDescription {
  std::string name, source, root;
  std::vector<JointInfo> joints;
  std::vector<std::string> links;
  std::map<std::string, int> link_of, joint_of;
  std::vector<double> link_mass;
  std::vector<LinkBox> boxes;  //!< boxes, cylinders, spheres and meshes' bounds
  /// Collision meshes that could not be found or read: "link L: URI (why)".
  std::vector<std::string> missing_geometry;
};

/// The mobilized bodies of a robot, by link and by movable joint (RobotDescription order). A
/// massless link on a fixed joint (a sole or camera frame) is no body of its own: it rides on its
/// parent's body at a fixed offset (fewer bodies, less work a realization).
struct SimbodyRobot {
  std::vector<SimTK::MobilizedBody> link;     //!< the body that carries each link
  std::vector<SimTK::Transform> link_offset;  //!< each link's frame in that body's
  std::vector<bool> merged;                   //!< the link shares its parent's body
  std::vector<SimTK::MobilizedBody> joint;
  SimTK::MobilizedBody::Free base;
  /// The link's frame in the ground (the state realized to Position).
  SimTK::Transform link_transform(const SimTK::State& s, std::size_t link_index) const {
    return link[link_index].getBodyTransform(s) * link_offset[link_index];
  }
};

/// Parses `urdf_xml` and adds the robot to `matter` (link masses and inertias times `mass_scale`).
/// @throws InputError naming `source` and what is wrong.
SimbodyRobot add_urdf_robot(const std::string& urdf_xml, const std::string& source,
                            SimTK::SimbodyMatterSubsystem& matter, RobotDescription* description,
                            double mass_scale = 1.0);

/// Conversions between Eigen and Simbody transforms.
Eigen::Isometry3d to_eigen(const SimTK::Transform& X);
SimTK::Transform to_simtk(const Eigen::Isometry3d& X);

}  // namespace gridwalk::loco
