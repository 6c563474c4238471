#include "gridwalk/loco/simbody_robot.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "mesh_bounds.hpp"

namespace gridwalk::loco {
namespace {

SimTK::Vec3 vec3(const urdf::Vector3& v) { return SimTK::Vec3(v.x, v.y, v.z); }

SimTK::Transform transform(const urdf::Pose& p) {
  double x, y, z, w;
  p.rotation.getQuaternion(x, y, z, w);
  return SimTK::Transform(SimTK::Rotation(SimTK::Quaternion(w, x, y, z)), vec3(p.position));
}

}  // namespace

Eigen::Isometry3d to_eigen(const SimTK::Transform& X) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = X.R().asMat33()(r, c);
    out.translation()[r] = X.p()[r];
  }
  return out;
}

SimTK::Transform to_simtk(const Eigen::Isometry3d& X) {
  SimTK::Mat33 R;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = X.linear()(r, c);
  }
  const Eigen::Vector3d t = X.translation();
  return SimTK::Transform(SimTK::Rotation(R, true), SimTK::Vec3(t.x(), t.y(), t.z()));
}

SimbodyRobot add_urdf_robot(const std::string& xml, const std::string& source,
                            SimTK::SimbodyMatterSubsystem& matter, RobotDescription* description,
                            double mass_scale) {
  if (xml.find("<robot") == std::string::npos)
    throw InputError("not a URDF (no <robot> element): " + source);
  urdf::ModelInterfaceSharedPtr model;
  // urdfdom reports through console_bridge on stderr; the error we throw says it once instead.
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    throw InputError("malformed URDF " + source + ": " + e.what());
  }
  if (!model || !model->getRoot())
    throw InputError("malformed URDF " + source + " (urdfdom could not parse it)");
  RobotDescription& m = *description;
  SimbodyRobot robot;
  m.name = model->getName();
  m.source = source;
  m.root = model->getRoot()->name;

  // Links in depth-first order from the root, so that parents come first.
  std::vector<urdf::LinkConstSharedPtr> order;
  std::function<void(const urdf::LinkConstSharedPtr&)> visit =
      [&](const urdf::LinkConstSharedPtr& l) {
        order.push_back(l);
        for (const urdf::LinkSharedPtr& c : l->child_links) visit(c);
      };
  visit(model->getRoot());
  for (const auto& l : order) {
    m.link_of[l->name] = static_cast<int>(m.links.size());
    m.links.push_back(l->name);
  }

  auto mass_properties = [&](const urdf::LinkConstSharedPtr& l, double* mass) {
    *mass = 0;
    if (!l->inertial) return SimTK::MassProperties(0, SimTK::Vec3(0), SimTK::Inertia(0));
    const urdf::Inertial& in = *l->inertial;
    if (!(in.mass >= 0) || !std::isfinite(in.mass)) {
      throw InputError("URDF " + source + ": link " + l->name + " has mass " +
                       format_number(in.mass));
    }
    *mass = in.mass * mass_scale;
    const SimTK::Transform X_LI = transform(in.origin);
    for (const double v : {in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz})
      if (!std::isfinite(v))
        throw InputError("URDF " + source + ": link " + l->name + " has inertia " +
                         format_number(v) + " (expected finite values)");
    // Central inertia in the inertial frame, re-expressed in the link frame, then about the
    // origin. Simbody refuses inertias no body has (the triangle inequality of the moments).
    try {
      const SimTK::Inertia I_C_I(SimTK::Vec3(in.ixx, in.iyy, in.izz),
                                 SimTK::Vec3(in.ixy, in.ixz, in.iyz));
      const SimTK::Inertia I_C_L = I_C_I.reexpress(~X_LI.R());
      const SimTK::Vec3 com = X_LI.p();
      return SimTK::MassProperties(*mass, com,
                                   (I_C_L * mass_scale).shiftFromMassCenter(com, *mass));
    } catch (const std::exception&) {
      throw InputError("URDF " + source + ": link " + l->name +
                       " has an inertia no body has (ixx " + format_number(in.ixx) + ", iyy " +
                       format_number(in.iyy) + ", izz " + format_number(in.izz) +
                       ": each moment must be at most the sum of the other two, and >= 0)");
    }
  };

  robot.link.resize(m.links.size());
  robot.link_offset.assign(m.links.size(), SimTK::Transform());
  robot.merged.assign(m.links.size(), false);
  for (const auto& l : order) {
    const int li = m.link_of[l->name];
    double mass = 0;
    const SimTK::MassProperties mp = mass_properties(l, &mass);
    m.link_mass.push_back(mass);
    const SimTK::Body::Rigid body(mp);
    if (l != model->getRoot() && l->parent_joint->type == urdf::Joint::FIXED && mass == 0) {
      // A massless frame on a fixed joint: its parent's body, offset.
      const int pi = m.link_of[l->getParent()->name];
      robot.link[li] = robot.link[pi];
      robot.link_offset[li] =
          robot.link_offset[pi] * transform(l->parent_joint->parent_to_joint_origin_transform);
      robot.merged[li] = true;
    } else if (l == model->getRoot()) {
      robot.base =
          SimTK::MobilizedBody::Free(matter.Ground(), SimTK::Transform(), body, SimTK::Transform());
      robot.link[li] = robot.base;
    } else {
      const urdf::JointConstSharedPtr& j = l->parent_joint;
      const int pi = m.link_of[l->getParent()->name];
      SimTK::MobilizedBody& parent = robot.link[pi];
      // The joint frame in the parent's body (the parent may ride on its own parent's body).
      const SimTK::Transform X_PJ =
          robot.link_offset[pi] * transform(j->parent_to_joint_origin_transform);
      const SimTK::Vec3 axis = vec3(j->axis);
      switch (j->type) {
        case urdf::Joint::FIXED:
          robot.link[li] = SimTK::MobilizedBody::Weld(parent, X_PJ, body, SimTK::Transform());
          break;
        case urdf::Joint::REVOLUTE:
        case urdf::Joint::CONTINUOUS:
        case urdf::Joint::PRISMATIC: {
          if (axis.norm() < 1e-9)
            throw InputError("URDF " + source + ": joint " + j->name + " has a zero axis");
          const bool slide = j->type == urdf::Joint::PRISMATIC;
          const SimTK::Rotation R_JA = slide ? SimTK::Rotation(SimTK::UnitVec3(axis), SimTK::XAxis)
                                             : SimTK::Rotation(SimTK::UnitVec3(axis), SimTK::ZAxis);
          const SimTK::Transform X_PF = X_PJ * SimTK::Transform(R_JA), X_BM(R_JA);
          SimTK::MobilizedBody mb;
          if (slide)
            mb = SimTK::MobilizedBody::Slider(parent, X_PF, body, X_BM);
          else
            mb = SimTK::MobilizedBody::Pin(parent, X_PF, body, X_BM);
          robot.link[li] = mb;
          JointInfo info;
          info.name = j->name;
          info.parent_link = l->getParent()->name;
          info.child_link = l->name;
          const bool limited = j->type != urdf::Joint::CONTINUOUS && j->limits;
          info.lower = limited ? j->limits->lower : -std::numeric_limits<double>::infinity();
          info.upper = limited ? j->limits->upper : std::numeric_limits<double>::infinity();
          if (limited && !(info.lower <= info.upper)) {
            throw InputError("URDF " + source + ": joint " + j->name + " has lower limit " +
                             format_number(info.lower) + " above upper " +
                             format_number(info.upper));
          }
          info.effort = j->limits ? j->limits->effort : 0;
          info.velocity = j->limits ? j->limits->velocity : 0;
          info.axis = Eigen::Vector3d(axis[0], axis[1], axis[2]).normalized();
          m.joint_of[info.name] = static_cast<int>(m.joints.size());
          m.joints.push_back(info);
          robot.joint.push_back(mb);
          break;
        }
        default:
          throw InputError("URDF " + source + ": joint " + j->name +
                           " has an unsupported type (floating or planar)");
      }
    }
    // Collision geometry as boxes in the link frame.
    for (const urdf::CollisionSharedPtr& c : l->collision_array) {
      if (!c || !c->geometry) continue;
      LinkBox b;
      b.link = li;
      b.X_LG = to_eigen(transform(c->origin));
      switch (c->geometry->type) {
        case urdf::Geometry::BOX: {
          const auto& g = static_cast<const urdf::Box&>(*c->geometry);
          b.size = Eigen::Vector3d(g.dim.x, g.dim.y, g.dim.z);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& g = static_cast<const urdf::Cylinder&>(*c->geometry);
          b.size = Eigen::Vector3d(2 * g.radius, 2 * g.radius, g.length);
          break;
        }
        case urdf::Geometry::SPHERE: {
          const auto& g = static_cast<const urdf::Sphere&>(*c->geometry);
          b.size = Eigen::Vector3d::Constant(2 * g.radius);
          break;
        }
        case urdf::Geometry::MESH: {
          // The mesh's bounds, a box in the link frame.
          const auto& g = static_cast<const urdf::Mesh&>(*c->geometry);
          std::string looked;
          const std::string path = detail::resolve_mesh_path(g.filename, source, &looked);
          if (path.empty()) {
            m.missing_geometry.push_back("link " + l->name + ": " + g.filename +
                                         " (not found: " + looked + ")");
            continue;
          }
          try {
            const detail::MeshBounds mb =
                detail::mesh_bounds(path, Eigen::Vector3d(g.scale.x, g.scale.y, g.scale.z));
            b.size = mb.max - mb.min;
            b.X_LG = b.X_LG * Eigen::Translation3d(0.5 * (mb.min + mb.max));
          } catch (const InputError& e) {
            m.missing_geometry.push_back("link " + l->name + ": " + e.what());
            continue;
          }
          break;
        }
        default:
          continue;
      }
      m.boxes.push_back(b);
    }
  }
  return robot;
}

}  // namespace gridwalk::loco
