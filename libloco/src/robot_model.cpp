#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/loco/simbody_robot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <mutex>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"

namespace gridwalk::loco {

struct RobotModel::Impl {
  RobotDescription d;
  std::string xml;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimbodyRobot robot;
  SimTK::State state;  //!< realized to Position at the zero posture: what each RobotState copies
  /// Simbody's System counts its realizations in mutable members: realizations of states of one
  /// shared model take turns (the rest of the kinematics reads only each state's own cache).
  mutable std::mutex realize_mutex;
};

RobotModel::RobotModel(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
RobotModel::~RobotModel() = default;

RobotModel RobotModel::load(const std::string& urdf_path) {
  return from_string(read_file(urdf_path), urdf_path);
}

RobotModel RobotModel::from_string(const std::string& xml, const std::string& source) {
  auto impl = std::make_shared<Impl>();
  impl->xml = xml;
  try {
    impl->robot = add_urdf_robot(xml, source, impl->matter, &impl->d);
    impl->state = impl->system.realizeTopology();
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {  // Simbody's checks of what the URDF describes
    std::string why = e.what();
    for (char& c : why)
      if (c == '\n') c = ' ';
    throw InputError("URDF " + source + ": Simbody refused the model: " + why.substr(0, 300));
  }
  // The state each RobotState starts from: the zero posture (joints clamped into their limits).
  for (std::size_t i = 0; i < impl->d.joints.size(); ++i) {
    const JointInfo& j = impl->d.joints[i];
    impl->robot.joint[i].setOneQ(impl->state, 0, std::clamp(0.0, j.lower, j.upper));
  }
  impl->system.realize(impl->state, SimTK::Stage::Position);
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

struct RobotState::Data {
  SimTK::State state;
};

// A copied Simbody state does not carry its lazily computed cache entries over as up to date
// (the CoM's would throw): every state sets its posture again, realizing its own cache.
RobotState::RobotState(const RobotModel& model)
    : model_(model), data_(std::make_unique<Data>(Data{model.impl_->state})) {
  set_posture(model.zero_posture());
}

RobotState::RobotState(const RobotModel& model, const Posture& posture)
    : model_(model), data_(std::make_unique<Data>(Data{model.impl_->state})) {
  set_posture(posture);  // one realization, not the zero posture's first
}

RobotState::RobotState(const RobotState& other)
    : model_(other.model_), data_(std::make_unique<Data>(Data{other.model_.impl_->state})) {
  set_posture(other.posture_);
}

RobotState& RobotState::operator=(const RobotState& other) {
  if (this != &other) {
    if (!model_.same_as(other.model_)) {
      model_ = other.model_;
      data_ = std::make_unique<Data>(Data{model_.impl_->state});
    }
    set_posture(other.posture_);
  }
  return *this;
}

RobotState::RobotState(RobotState&&) noexcept = default;
RobotState& RobotState::operator=(RobotState&&) noexcept = default;
RobotState::~RobotState() = default;

void RobotState::set_posture(const Posture& posture) {
  const RobotModel::Impl& m = *model_.impl_;
  SimTK::State& state = data_->state;
  if (posture.q.size() != model_.num_joints()) {
    throw InputError("posture has " + std::to_string(posture.q.size()) + " joint values; robot " +
                     m.d.source + " has " + std::to_string(model_.num_joints()));
  }
  m.robot.base.setQToFitTransform(state, to_simtk(posture.X_WB));
  for (int i = 0; i < model_.num_joints(); ++i) m.robot.joint[i].setOneQ(state, 0, posture.q[i]);
  {
    const std::lock_guard<std::mutex> lock(m.realize_mutex);
    m.system.realize(state, SimTK::Stage::Position);
  }
  posture_ = posture;
}

Eigen::Isometry3d RobotState::link_pose(int link) const {
  return to_eigen(model_.impl_->robot.link_transform(data_->state, static_cast<std::size_t>(link)));
}

Eigen::Vector3d RobotState::com() const {
  const SimTK::Vec3 c = model_.impl_->matter.calcSystemMassCenterLocationInGround(data_->state);
  return Eigen::Vector3d(c[0], c[1], c[2]);
}

Eigen::MatrixXd RobotState::point_jacobian(int link, const Eigen::Vector3d& p_L) const {
  const RobotModel::Impl& m = *model_.impl_;
  const SimTK::State& state = data_->state;
  const int n = model_.num_joints();
  SimTK::Matrix J;
  const std::size_t li = static_cast<std::size_t>(link);
  m.matter.calcStationJacobian(state, m.robot.link.at(li).getMobilizedBodyIndex(),
                               m.robot.link_offset.at(li) * SimTK::Vec3(p_L.x(), p_L.y(), p_L.z()),
                               J);
  // Simbody's u order: the base (Free: w, v in the ground), then each joint's mobilizer.
  Eigen::MatrixXd out(3, 6 + n);
  const SimTK::UIndex base_u = m.robot.base.getFirstUIndex(state);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 6; ++c) out(r, c) = J(r, base_u + c);
    for (int j = 0; j < n; ++j) out(r, 6 + j) = J(r, m.robot.joint[j].getFirstUIndex(state));
  }
  return out;
}

void RobotState::required_wrench(const Posture& posture, const PostureRates& rates,
                                 Eigen::Vector3d* moment_W, Eigen::Vector3d* force_W,
                                 double gravity) {
  const RobotModel::Impl& m = *model_.impl_;
  set_posture(posture);
  SimTK::State& state = data_->state;
  const int n = model_.num_joints();
  if (rates.qd.size() != n || rates.qdd.size() != n) {
    throw InputError("posture rates have " + std::to_string(rates.qd.size()) +
                     " joint values; expected " + std::to_string(n));
  }
  // Free mobilizer speeds: angular velocity and origin velocity, both in the ground frame.
  m.robot.base.setUToFitAngularVelocity(
      state, SimTK::Vec3(rates.w_WB.x(), rates.w_WB.y(), rates.w_WB.z()));
  m.robot.base.setUToFitLinearVelocity(state,
                                       SimTK::Vec3(rates.v_WB.x(), rates.v_WB.y(), rates.v_WB.z()));
  for (int i = 0; i < n; ++i) m.robot.joint[i].setOneU(state, 0, rates.qd[i]);
  {
    const std::lock_guard<std::mutex> lock(m.realize_mutex);
    m.system.realize(state, SimTK::Stage::Velocity);
  }
  SimTK::Vector udot(state.getNU(), 0.0);
  const SimTK::UIndex base_u = m.robot.base.getFirstUIndex(state);
  for (int k = 0; k < 3; ++k) {
    udot[base_u + k] = rates.wd_WB[k];
    udot[base_u + 3 + k] = rates.vd_WB[k];
  }
  // The base speeds are (w, v of the origin); d/dt of v as a mobility includes no extra terms
  // for the Free mobilizer in the ground frame.
  for (int i = 0; i < n; ++i) udot[m.robot.joint[i].getFirstUIndex(state)] = rates.qdd[i];
  // Gravity as applied body forces (at each body origin, in the ground frame).
  SimTK::Vector_<SimTK::SpatialVec> body_forces(m.matter.getNumBodies(),
                                                SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0)));
  for (std::size_t li = 0; li < m.robot.link.size(); ++li) {
    if (m.robot.merged[li]) continue;  // its body is its parent's, counted there
    const SimTK::MobilizedBody& mb = m.robot.link[li];
    const double mass = mb.getBodyMass(state);
    if (mass <= 0) continue;
    const SimTK::Vec3 r = mb.getBodyTransform(state).R() * mb.getBodyMassCenterStation(state);
    const SimTK::Vec3 f(0, 0, -mass * gravity);
    body_forces[mb.getMobilizedBodyIndex()] = SimTK::SpatialVec(r % f, f);
  }
  SimTK::Vector residual;
  m.matter.calcResidualForceIgnoringConstraints(state, SimTK::Vector(state.getNU(), 0.0),
                                                body_forces, udot, residual);
  // The base's residual is the wrench the environment must apply: moment about the base origin
  // and force, in the ground frame. Move the moment to the world origin.
  const SimTK::Vec3 tau(residual[base_u], residual[base_u + 1], residual[base_u + 2]);
  const SimTK::Vec3 f(residual[base_u + 3], residual[base_u + 4], residual[base_u + 5]);
  const SimTK::Vec3 o = m.robot.base.getBodyOriginLocation(state);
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
