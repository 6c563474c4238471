#include "gridwalk/loco/robot_model.hpp"

#include <Simbody.h>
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

namespace gridwalk::loco {
namespace {

SimTK::Vec3 vec3(const urdf::Vector3& v) { return SimTK::Vec3(v.x, v.y, v.z); }

SimTK::Transform transform(const urdf::Pose& p) {
  double x, y, z, w;
  p.rotation.getQuaternion(x, y, z, w);
  return SimTK::Transform(SimTK::Rotation(SimTK::Quaternion(w, x, y, z)), vec3(p.position));
}

Eigen::Isometry3d eigen(const SimTK::Transform& X) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = X.R().asMat33()(r, c);
    out.translation()[r] = X.p()[r];
  }
  return out;
}

SimTK::Transform simtk(const Eigen::Isometry3d& X) {
  SimTK::Mat33 R;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = X.linear()(r, c);
  }
  const Eigen::Vector3d t = X.translation();
  return SimTK::Transform(SimTK::Rotation(R, true), SimTK::Vec3(t.x(), t.y(), t.z()));
}

}  // namespace

struct RobotModel::Impl {
  std::string name, source, root;
  std::vector<JointInfo> joints;
  std::vector<std::string> links;
  std::map<std::string, int> link_of, joint_of;
  std::vector<double> link_mass;
  std::vector<LinkBox> boxes;

  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  std::vector<SimTK::MobilizedBody> mobod_of_link;
  std::vector<SimTK::MobilizedBody> mobod_of_joint;
  SimTK::MobilizedBody::Free base;
  SimTK::State state;
};

RobotModel::RobotModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RobotModel::RobotModel(RobotModel&&) noexcept = default;
RobotModel& RobotModel::operator=(RobotModel&&) noexcept = default;
RobotModel::~RobotModel() = default;

RobotModel RobotModel::load(const std::string& urdf_path) {
  return from_string(read_file(urdf_path), urdf_path);
}

RobotModel RobotModel::from_string(const std::string& xml, const std::string& source) {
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
  auto impl = std::make_unique<Impl>();
  Impl& m = *impl;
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
    *mass = in.mass;
    const SimTK::Transform X_LI = transform(in.origin);
    // Central inertia in the inertial frame, re-expressed in the link frame, then about the origin.
    const SimTK::Inertia I_C_I(SimTK::Vec3(in.ixx, in.iyy, in.izz),
                               SimTK::Vec3(in.ixy, in.ixz, in.iyz));
    const SimTK::Inertia I_C_L = I_C_I.reexpress(~X_LI.R());
    const SimTK::Vec3 com = X_LI.p();
    return SimTK::MassProperties(in.mass, com, I_C_L.shiftFromMassCenter(com, in.mass));
  };

  m.mobod_of_link.resize(m.links.size());
  for (const auto& l : order) {
    const int li = m.link_of[l->name];
    double mass = 0;
    const SimTK::MassProperties mp = mass_properties(l, &mass);
    m.link_mass.push_back(mass);
    const SimTK::Body::Rigid body(mp);
    if (l == model->getRoot()) {
      m.base = SimTK::MobilizedBody::Free(m.matter.Ground(), SimTK::Transform(), body,
                                          SimTK::Transform());
      m.mobod_of_link[li] = m.base;
    } else {
      const urdf::JointConstSharedPtr& j = l->parent_joint;
      SimTK::MobilizedBody& parent = m.mobod_of_link[m.link_of[l->getParent()->name]];
      const SimTK::Transform X_PJ = transform(j->parent_to_joint_origin_transform);
      const SimTK::Vec3 axis = vec3(j->axis);
      switch (j->type) {
        case urdf::Joint::FIXED:
          m.mobod_of_link[li] = SimTK::MobilizedBody::Weld(parent, X_PJ, body, SimTK::Transform());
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
          m.mobod_of_link[li] = mb;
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
          m.joint_of[info.name] = static_cast<int>(m.joints.size());
          m.joints.push_back(info);
          m.mobod_of_joint.push_back(mb);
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
      b.X_LG = eigen(transform(c->origin));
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
        default:
          continue;  // meshes: not used for the silhouette
      }
      m.boxes.push_back(b);
    }
  }
  m.state = m.system.realizeTopology();
  m.system.realize(m.state, SimTK::Stage::Position);
  return RobotModel(std::move(impl));
}

const std::string& RobotModel::name() const { return impl_->name; }
const std::string& RobotModel::source() const { return impl_->source; }
const std::string& RobotModel::root_link() const { return impl_->root; }
const std::vector<JointInfo>& RobotModel::joints() const { return impl_->joints; }
const std::vector<std::string>& RobotModel::links() const { return impl_->links; }
const std::vector<LinkBox>& RobotModel::collision_boxes() const { return impl_->boxes; }
double RobotModel::link_mass(int link) const {
  return impl_->link_mass.at(static_cast<std::size_t>(link));
}

double RobotModel::mass() const {
  double m = 0;
  for (double v : impl_->link_mass) m += v;
  return m;
}

int RobotModel::joint_index(const std::string& name) const {
  auto it = impl_->joint_of.find(name);
  return it == impl_->joint_of.end() ? -1 : it->second;
}

int RobotModel::require_joint(const std::string& name) const {
  const int i = joint_index(name);
  if (i < 0) throw InputError("robot " + impl_->source + " has no joint " + name);
  return i;
}

int RobotModel::link_index(const std::string& name) const {
  auto it = impl_->link_of.find(name);
  return it == impl_->link_of.end() ? -1 : it->second;
}

int RobotModel::require_link(const std::string& name) const {
  const int i = link_index(name);
  if (i < 0) throw InputError("robot " + impl_->source + " has no link " + name);
  return i;
}

Posture RobotModel::zero_posture() const {
  Posture p;
  p.q = Eigen::VectorXd::Zero(num_joints());
  for (int i = 0; i < num_joints(); ++i)
    p.q[i] = std::clamp(0.0, joints()[i].lower, joints()[i].upper);
  return p;
}

void RobotModel::set_posture(const Posture& posture) {
  Impl& m = *impl_;
  if (posture.q.size() != num_joints()) {
    throw InputError("posture has " + std::to_string(posture.q.size()) + " joint values; robot " +
                     m.source + " has " + std::to_string(num_joints()));
  }
  m.base.setQToFitTransform(m.state, simtk(posture.X_WB));
  for (int i = 0; i < num_joints(); ++i) m.mobod_of_joint[i].setOneQ(m.state, 0, posture.q[i]);
  m.system.realize(m.state, SimTK::Stage::Position);
}

Eigen::Isometry3d RobotModel::link_pose(int link) const {
  return eigen(
      impl_->mobod_of_link.at(static_cast<std::size_t>(link)).getBodyTransform(impl_->state));
}

Eigen::Vector3d RobotModel::com() const {
  const SimTK::Vec3 c = impl_->matter.calcSystemMassCenterLocationInGround(impl_->state);
  return Eigen::Vector3d(c[0], c[1], c[2]);
}

Eigen::MatrixXd RobotModel::point_jacobian(int link, const Eigen::Vector3d& p_L) const {
  const Impl& m = *impl_;
  SimTK::Matrix J;
  m.matter.calcStationJacobian(
      m.state, m.mobod_of_link.at(static_cast<std::size_t>(link)).getMobilizedBodyIndex(),
      SimTK::Vec3(p_L.x(), p_L.y(), p_L.z()), J);
  // Simbody's u order: the base (Free: w, v in the ground), then each joint's mobilizer.
  Eigen::MatrixXd out(3, 6 + num_joints());
  const SimTK::UIndex base_u = m.base.getFirstUIndex(m.state);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 6; ++c) out(r, c) = J(r, base_u + c);
    for (int j = 0; j < num_joints(); ++j)
      out(r, 6 + j) = J(r, m.mobod_of_joint[j].getFirstUIndex(m.state));
  }
  return out;
}

void RobotModel::required_wrench(const Posture& posture, const PostureRates& rates,
                                 Eigen::Vector3d* moment_W, Eigen::Vector3d* force_W,
                                 double gravity) {
  Impl& m = *impl_;
  set_posture(posture);
  const int n = num_joints();
  if (rates.qd.size() != n || rates.qdd.size() != n) {
    throw InputError("posture rates have " + std::to_string(rates.qd.size()) +
                     " joint values; expected " + std::to_string(n));
  }
  // Free mobilizer speeds: angular velocity and origin velocity, both in the ground frame.
  m.base.setUToFitAngularVelocity(m.state,
                                  SimTK::Vec3(rates.w_WB.x(), rates.w_WB.y(), rates.w_WB.z()));
  m.base.setUToFitLinearVelocity(m.state,
                                 SimTK::Vec3(rates.v_WB.x(), rates.v_WB.y(), rates.v_WB.z()));
  for (int i = 0; i < n; ++i) m.mobod_of_joint[i].setOneU(m.state, 0, rates.qd[i]);
  m.system.realize(m.state, SimTK::Stage::Velocity);
  SimTK::Vector udot(m.state.getNU(), 0.0);
  const SimTK::UIndex base_u = m.base.getFirstUIndex(m.state);
  for (int k = 0; k < 3; ++k) {
    udot[base_u + k] = rates.wd_WB[k];
    udot[base_u + 3 + k] = rates.vd_WB[k];
  }
  // The base speeds are (w, v of the origin); d/dt of v as a mobility includes no extra terms
  // for the Free mobilizer in the ground frame.
  for (int i = 0; i < n; ++i) udot[m.mobod_of_joint[i].getFirstUIndex(m.state)] = rates.qdd[i];
  // Gravity as applied body forces (at each body origin, in the ground frame).
  SimTK::Vector_<SimTK::SpatialVec> body_forces(m.matter.getNumBodies(),
                                                SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0)));
  for (const SimTK::MobilizedBody& mb : m.mobod_of_link) {
    const double mass = mb.getBodyMass(m.state);
    if (mass <= 0) continue;
    const SimTK::Vec3 r = mb.getBodyTransform(m.state).R() * mb.getBodyMassCenterStation(m.state);
    const SimTK::Vec3 f(0, 0, -mass * gravity);
    body_forces[mb.getMobilizedBodyIndex()] = SimTK::SpatialVec(r % f, f);
  }
  SimTK::Vector residual;
  m.matter.calcResidualForceIgnoringConstraints(m.state, SimTK::Vector(m.state.getNU(), 0.0),
                                                body_forces, udot, residual);
  // The base's residual is the wrench the environment must apply: moment about the base origin
  // and force, in the ground frame. Move the moment to the world origin.
  const SimTK::Vec3 tau(residual[base_u], residual[base_u + 1], residual[base_u + 2]);
  const SimTK::Vec3 f(residual[base_u + 3], residual[base_u + 4], residual[base_u + 5]);
  const SimTK::Vec3 o = m.base.getBodyOriginLocation(m.state);
  const SimTK::Vec3 tau0 = tau + o % f;
  *moment_W = Eigen::Vector3d(tau0[0], tau0[1], tau0[2]);
  *force_W = Eigen::Vector3d(f[0], f[1], f[2]);
}

std::string default_robot_path() {
  if (const char* env = std::getenv("GRIDWALK_ROBOT_URDF"); env && *env) return env;
  std::error_code ec;
  if (std::filesystem::exists(GRIDWALK_ROBOT_URDF, ec)) return GRIDWALK_ROBOT_URDF;
  return std::string(GRIDWALK_INSTALLED_ROBOT_URDF);
}

Eigen::Vector2d zmp_of_wrench(const Eigen::Vector3d& moment_W, const Eigen::Vector3d& force_W) {
  return Eigen::Vector2d(-moment_W.y() / force_W.z(), moment_W.x() / force_W.z());
}

}  // namespace gridwalk::loco
