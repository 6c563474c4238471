#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/loco/simbody_robot.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"

namespace gridwalk::loco {

struct RobotModel::Impl {
  RobotDescription d;
  std::string xml;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimbodyRobot robot;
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
  auto impl = std::make_unique<Impl>();
  impl->xml = xml;
  try {
    impl->robot = add_urdf_robot(xml, source, impl->matter, &impl->d);
    impl->state = impl->system.realizeTopology();
    impl->system.realize(impl->state, SimTK::Stage::Position);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {  // Simbody's checks of what the URDF describes
    std::string why = e.what();
    for (char& c : why)
      if (c == '\n') c = ' ';
    throw InputError("URDF " + source + ": Simbody refused the model: " + why.substr(0, 300));
  }
  return RobotModel(std::move(impl));
}

const std::string& RobotModel::name() const { return impl_->d.name; }
const std::string& RobotModel::source() const { return impl_->d.source; }
const std::string& RobotModel::urdf_xml() const { return impl_->xml; }
const std::string& RobotModel::root_link() const { return impl_->d.root; }
const std::vector<JointInfo>& RobotModel::joints() const { return impl_->d.joints; }
const std::vector<std::string>& RobotModel::links() const { return impl_->d.links; }
const std::vector<LinkBox>& RobotModel::collision_boxes() const { return impl_->d.boxes; }
const std::vector<std::string>& RobotModel::missing_collision_geometry() const {
  return impl_->d.missing_geometry;
}
double RobotModel::link_mass(int link) const {
  return impl_->d.link_mass.at(static_cast<std::size_t>(link));
}

double RobotModel::mass() const {
  double m = 0;
  for (double v : impl_->d.link_mass) m += v;
  return m;
}

int RobotModel::joint_index(const std::string& name) const {
  auto it = impl_->d.joint_of.find(name);
  return it == impl_->d.joint_of.end() ? -1 : it->second;
}

int RobotModel::require_joint(const std::string& name) const {
  const int i = joint_index(name);
  if (i < 0) throw InputError("robot " + impl_->d.source + " has no joint " + name);
  return i;
}

int RobotModel::link_index(const std::string& name) const {
  auto it = impl_->d.link_of.find(name);
  return it == impl_->d.link_of.end() ? -1 : it->second;
}

int RobotModel::require_link(const std::string& name) const {
  const int i = link_index(name);
  if (i < 0) throw InputError("robot " + impl_->d.source + " has no link " + name);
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
                     m.d.source + " has " + std::to_string(num_joints()));
  }
  m.robot.base.setQToFitTransform(m.state, to_simtk(posture.X_WB));
  for (int i = 0; i < num_joints(); ++i) m.robot.joint[i].setOneQ(m.state, 0, posture.q[i]);
  m.system.realize(m.state, SimTK::Stage::Position);
}

Eigen::Isometry3d RobotModel::link_pose(int link) const {
  return to_eigen(impl_->robot.link_transform(impl_->state, static_cast<std::size_t>(link)));
}

Eigen::Vector3d RobotModel::com() const {
  const SimTK::Vec3 c = impl_->matter.calcSystemMassCenterLocationInGround(impl_->state);
  return Eigen::Vector3d(c[0], c[1], c[2]);
}

Eigen::MatrixXd RobotModel::point_jacobian(int link, const Eigen::Vector3d& p_L) const {
  const Impl& m = *impl_;
  SimTK::Matrix J;
  const std::size_t li = static_cast<std::size_t>(link);
  m.matter.calcStationJacobian(m.state, m.robot.link.at(li).getMobilizedBodyIndex(),
                               m.robot.link_offset.at(li) * SimTK::Vec3(p_L.x(), p_L.y(), p_L.z()),
                               J);
  // Simbody's u order: the base (Free: w, v in the ground), then each joint's mobilizer.
  Eigen::MatrixXd out(3, 6 + num_joints());
  const SimTK::UIndex base_u = m.robot.base.getFirstUIndex(m.state);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 6; ++c) out(r, c) = J(r, base_u + c);
    for (int j = 0; j < num_joints(); ++j)
      out(r, 6 + j) = J(r, m.robot.joint[j].getFirstUIndex(m.state));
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
  m.robot.base.setUToFitAngularVelocity(
      m.state, SimTK::Vec3(rates.w_WB.x(), rates.w_WB.y(), rates.w_WB.z()));
  m.robot.base.setUToFitLinearVelocity(m.state,
                                       SimTK::Vec3(rates.v_WB.x(), rates.v_WB.y(), rates.v_WB.z()));
  for (int i = 0; i < n; ++i) m.robot.joint[i].setOneU(m.state, 0, rates.qd[i]);
  m.system.realize(m.state, SimTK::Stage::Velocity);
  SimTK::Vector udot(m.state.getNU(), 0.0);
  const SimTK::UIndex base_u = m.robot.base.getFirstUIndex(m.state);
  for (int k = 0; k < 3; ++k) {
    udot[base_u + k] = rates.wd_WB[k];
    udot[base_u + 3 + k] = rates.vd_WB[k];
  }
  // The base speeds are (w, v of the origin); d/dt of v as a mobility includes no extra terms
  // for the Free mobilizer in the ground frame.
  for (int i = 0; i < n; ++i) udot[m.robot.joint[i].getFirstUIndex(m.state)] = rates.qdd[i];
  // Gravity as applied body forces (at each body origin, in the ground frame).
  SimTK::Vector_<SimTK::SpatialVec> body_forces(m.matter.getNumBodies(),
                                                SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0)));
  for (std::size_t li = 0; li < m.robot.link.size(); ++li) {
    if (m.robot.merged[li]) continue;  // its body is its parent's, counted there
    const SimTK::MobilizedBody& mb = m.robot.link[li];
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
  const SimTK::Vec3 o = m.robot.base.getBodyOriginLocation(m.state);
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
