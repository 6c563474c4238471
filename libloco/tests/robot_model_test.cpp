#include "gridwalk/loco/robot_model.hpp"

#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <thread>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"

namespace gridwalk::loco {
namespace {

const std::string kRobot = GRIDWALK_ROBOT_URDF;

Eigen::Isometry3d pose_of(const urdf::Pose& p) {
  double x, y, z, w;
  p.rotation.getQuaternion(x, y, z, w);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(w, x, y, z).toRotationMatrix();
  X.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return X;
}

// Mass and centre of mass straight from urdfdom with our own forward kinematics (no Simbody):
// the independent check of the model.
void urdf_mass_and_com(const std::string& path, const Eigen::Isometry3d& X_WRoot,
                       const std::map<std::string, double>& q, double* mass, Eigen::Vector3d* com) {
  const urdf::ModelInterfaceSharedPtr m = urdf::parseURDFFile(path);
  ASSERT_TRUE(m);
  *mass = 0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  std::function<void(const urdf::LinkConstSharedPtr&, const Eigen::Isometry3d&)> walk =
      [&](const urdf::LinkConstSharedPtr& l, const Eigen::Isometry3d& X_WL) {
        if (l->inertial) {
          *mass += l->inertial->mass;
          moment += l->inertial->mass * (X_WL * pose_of(l->inertial->origin).translation());
        }
        for (const urdf::LinkSharedPtr& c : l->child_links) {
          const urdf::JointConstSharedPtr& j = c->parent_joint;
          Eigen::Isometry3d X = X_WL * pose_of(j->parent_to_joint_origin_transform);
          auto it = q.find(j->name);
          const double angle = it == q.end() ? 0.0 : it->second;
          if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS) {
            X.rotate(Eigen::AngleAxisd(
                angle, Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z).normalized()));
          }
          walk(c, X);
        }
      };
  walk(m->getRoot(), X_WRoot);
  *com = moment / *mass;
}

TEST(RobotModelTest, TheProjectsRobotHasHrp2Figures) {
  RobotModel r = RobotModel::load(kRobot);
  EXPECT_EQ(r.num_joints(), 30);
  EXPECT_NEAR(r.mass(), 58.0, 1e-9);
  for (const char* j :
       {"CHEST_Y", "CHEST_P", "HEAD_Y", "HEAD_P", "LLEG_KNEE", "RARM_ELBOW", "LARM_HAND"}) {
    EXPECT_GE(r.joint_index(j), 0) << j;
  }
  // The stereo cameras are 0.144 m apart.
  const RobotState s(r);  // at the zero posture
  const Eigen::Vector3d cl = s.link_pose(r.require_link("CAMERA_L_OPTICAL")).translation();
  const Eigen::Vector3d cr = s.link_pose(r.require_link("CAMERA_R_OPTICAL")).translation();
  EXPECT_NEAR((cl - cr).norm(), 0.144, 1e-12);
  // The optical frame looks forward (+x) with x right and y down.
  const Eigen::Matrix3d R = s.link_pose(r.require_link("CAMERA_L_OPTICAL")).linear();
  EXPECT_NEAR(R.col(2).x(), 1.0, 1e-9);
  EXPECT_NEAR(R.col(0).y(), -1.0, 1e-9);
  EXPECT_NEAR(R.col(1).z(), -1.0, 1e-9);
  double mass;
  Eigen::Vector3d com;
  urdf_mass_and_com(kRobot, Eigen::Isometry3d::Identity(), {}, &mass, &com);
  EXPECT_NEAR((s.com() - com).norm(), 0.0, 1e-12);
}

TEST(RobotModelTest, Jvrc1MassAndHalfSittingCom) {
  const std::string path = std::string(GRIDWALK_SHARED_DIR) + "/datasets/jvrc1/urdf/jvrc1.urdf";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not found (../shared is absent)";
  RobotModel r = RobotModel::load(path);
  EXPECT_EQ(r.num_joints(), 44);
  // Half-sitting (REFERENCES.md): hip pitch -0.38, knee 0.72, ankle pitch -0.33, waist pitch 0.13.
  const std::map<std::string, double> half_sitting = {
      {"R_HIP_P", -0.38},   {"L_HIP_P", -0.38},   {"R_KNEE", 0.72}, {"L_KNEE", 0.72},
      {"R_ANKLE_P", -0.33}, {"L_ANKLE_P", -0.33}, {"WAIST_P", 0.13}};
  Posture p = r.zero_posture();
  for (const auto& [name, v] : half_sitting) p.q[r.require_joint(name)] = v;
  p.X_WB.translation() = Eigen::Vector3d(0, 0, 0.8275);
  const RobotState s(r, p);
  double mass;
  Eigen::Vector3d com;
  urdf_mass_and_com(path, p.X_WB, half_sitting, &mass, &com);
  EXPECT_NEAR(mass, 62.4, 0.05);
  EXPECT_NEAR(r.mass(), mass, 1e-9);
  EXPECT_NEAR((s.com() - com).norm(), 0.0, 1e-9);
  EXPECT_NEAR(com.z(), 0.86, 0.03);  // about 0.86 m above the soles (REFERENCES.md)
}

// JVRC-1's collision geometry is COLLADA meshes: each becomes the box of its vertices in the
// link frame (assimp, package:// resolved to the dataset's folder). Checked against the convex
// hulls that come with the robot (convex/jvrc1/LINK-ch.txt, mc_rtc's point sets in the mesh's
// frame, made independently of the meshes' file format) placed by the URDF's collision origin
// (read here by urdfdom): each box's faces within 2 mm of the hull's bounds.
TEST(RobotModelTest, Jvrc1sMeshesAreBoundedAsTheirConvexHulls) {
  const std::string dir = std::string(GRIDWALK_SHARED_DIR) + "/datasets/jvrc1";
  const std::string path = dir + "/urdf/jvrc1.urdf";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not found (../shared is absent)";
  const RobotModel r = RobotModel::load(path);
  EXPECT_TRUE(r.missing_collision_geometry().empty());
  EXPECT_EQ(r.collision_boxes().size(), 35u);  // the URDF's 35 <collision> meshes
  const urdf::ModelInterfaceSharedPtr u = urdf::parseURDFFile(path);
  ASSERT_TRUE(u);
  int compared = 0;
  double worst = 0;
  std::string worst_link;
  for (const LinkBox& b : r.collision_boxes()) {
    const std::string link = r.links()[b.link];
    const urdf::LinkConstSharedPtr ul = u->getLink(link);
    ASSERT_TRUE(ul && ul->collision) << link;
    const Eigen::Isometry3d X_LM = pose_of(ul->collision->origin);
    std::ifstream in(dir + "/convex/jvrc1/" + link + "-ch.txt");
    if (!in) continue;
    int dim = 0;
    std::size_t n = 0, facets = 0, ridges = 0;
    in >> dim >> n >> facets >> ridges;
    ASSERT_EQ(dim, 3) << link;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
    for (std::size_t i = 0; i < n; ++i) {
      Eigen::Vector3d p;
      in >> p.x() >> p.y() >> p.z();
      p = X_LM * p;
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    ASSERT_TRUE(in) << link;
    // The box's corners in the link frame.
    Eigen::Vector3d blo = Eigen::Vector3d::Constant(1e9), bhi = -blo;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d p = b.X_LG * Eigen::Vector3d(((c & 1) ? 0.5 : -0.5) * b.size.x(),
                                                         ((c & 2) ? 0.5 : -0.5) * b.size.y(),
                                                         ((c & 4) ? 0.5 : -0.5) * b.size.z());
      blo = blo.cwiseMin(p);
      bhi = bhi.cwiseMax(p);
    }
    const double d = std::max((blo - lo).cwiseAbs().maxCoeff(), (bhi - hi).cwiseAbs().maxCoeff());
    if (d > worst) worst = d, worst_link = link;
    ++compared;
  }
  std::printf("  jvrc1: %d meshes' boxes against their convex hulls, worst face %.2e m (%s)\n",
              compared, worst, worst_link.c_str());
  EXPECT_EQ(compared, 35);
  EXPECT_LT(worst, 2e-3) << worst_link;
}

// A mesh the URDF names but nobody can find: the model loads (a pattern needs no geometry) and
// says which; the planner refuses it (PlannerOptionsTest.ARobotWithAMissingMeshIsRefused).
TEST(RobotModelTest, AMissingMeshIsNamed) {
  const std::string urdf =
      "<robot name='m'><link name='base'><inertial><mass value='1'/><inertia ixx='1' ixy='0' "
      "ixz='0' iyy='1' iyz='0' izz='1'/></inertial><collision><geometry><mesh "
      "filename='package://nowhere_pkg/meshes/base.dae'/></geometry></collision></link></robot>";
  const RobotModel r = RobotModel::from_string(urdf, "/tmp/m.urdf");
  ASSERT_EQ(r.missing_collision_geometry().size(), 1u);
  const std::string& m = r.missing_collision_geometry()[0];
  EXPECT_NE(m.find("link base: package://nowhere_pkg/meshes/base.dae"), std::string::npos) << m;
  EXPECT_NE(m.find("no folder named nowhere_pkg"), std::string::npos) << m;
  EXPECT_TRUE(r.collision_boxes().empty());
}

TEST(RobotModelTest, StaticZmpIsTheComProjectionAndTranslationFollowsTheCartTable) {
  RobotModel r = RobotModel::load(kRobot);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  Posture p = r.zero_posture();
  for (int i = 0; i < r.num_joints(); ++i)
    p.q[i] = std::clamp(u(rng), r.joints()[i].lower, r.joints()[i].upper);
  p.X_WB = Eigen::Translation3d(0.3, -0.2, 0.75) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ());
  PostureRates rates;
  rates.qd = rates.qdd = Eigen::VectorXd::Zero(r.num_joints());
  Eigen::Vector3d moment, force;
  RobotState s(r);
  s.required_wrench(p, rates, &moment, &force);
  const Eigen::Vector3d com = s.com();
  EXPECT_NEAR(force.z(), 58.0 * 9.81, 1e-9);
  EXPECT_NEAR(std::hypot(force.x(), force.y()), 0.0, 1e-9);
  const Eigen::Vector2d zmp = zmp_of_wrench(moment, force);
  EXPECT_NEAR(zmp.x(), com.x(), 1e-9);
  EXPECT_NEAR(zmp.y(), com.y(), 1e-9);
  // The whole body accelerating as one rigid body: x_zmp = x - z a_x / (g + a_z), the cart-table.
  rates.vd_WB = Eigen::Vector3d(1.5, -0.7, 0.8);
  s.required_wrench(p, rates, &moment, &force);
  const Eigen::Vector2d moving = zmp_of_wrench(moment, force);
  EXPECT_NEAR(moving.x(), com.x() - com.z() * 1.5 / (9.81 + 0.8), 1e-9);
  EXPECT_NEAR(moving.y(), com.y() - com.z() * -0.7 / (9.81 + 0.8), 1e-9);
  EXPECT_NEAR(force.z(), 58.0 * (9.81 + 0.8), 1e-9);
}

TEST(RobotModelTest, PointJacobianMatchesFiniteDifferences) {
  RobotModel r = RobotModel::load(kRobot);
  Posture p = r.zero_posture();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int i = 0; i < r.num_joints(); ++i)
    p.q[i] = std::clamp(u(rng), r.joints()[i].lower, r.joints()[i].upper);
  const int hand = r.require_link("RARM_LINK6");
  const Eigen::Vector3d station(0.01, 0.02, -0.05);
  RobotState s(r, p);
  const Eigen::MatrixXd J = s.point_jacobian(hand, station);
  const Eigen::Vector3d p0 = s.link_pose(hand) * station;
  const double h = 1e-6;
  for (int j = 0; j < r.num_joints(); ++j) {
    Posture q = p;
    q.q[j] += h;
    s.set_posture(q);
    const Eigen::Vector3d d = (s.link_pose(hand) * station - p0) / h;
    EXPECT_LT((d - J.col(6 + j)).norm(), 1e-5) << r.joints()[j].name;
  }
  // Base linear velocity moves every point one for one.
  EXPECT_LT((J.block<3, 3>(0, 3) - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

// Random postures of the project's robot within its joint limits, the root moved and turned.
std::vector<Posture> random_postures(const RobotModel& r, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::vector<Posture> out;
  for (int k = 0; k < n; ++k) {
    Posture p = r.zero_posture();
    for (int i = 0; i < r.num_joints(); ++i)
      p.q[i] = std::clamp(u(rng), r.joints()[i].lower, r.joints()[i].upper);
    p.X_WB = Eigen::Translation3d(u(rng), u(rng), 0.7 + u(rng)) *
             Eigen::AngleAxisd(2 * u(rng), Eigen::Vector3d::UnitZ());
    out.push_back(p);
  }
  return out;
}

std::map<std::string, double> joint_values(const RobotModel& r, const Posture& p) {
  std::map<std::string, double> q;
  for (int i = 0; i < r.num_joints(); ++i) q[r.joints()[i].name] = p.q[i];
  return q;
}

// The model is immutable and shared (copies are one description); a posture is a state's. Two
// states of one model hold two postures at once: each gives its own posture's CoM, checked
// against urdfdom's kinematics without Simbody (1e-9 m), unchanged by what the other (or a copy
// of it) does.
TEST(RobotStateTest, StatesOfOneModelHoldTheirOwnPostures) {
  const RobotModel r = RobotModel::load(kRobot);
  const RobotModel shared = r;
  EXPECT_TRUE(shared.same_as(r));
  EXPECT_FALSE(RobotModel::load(kRobot).same_as(r));
  const std::vector<Posture> p = random_postures(r, 3, 21);
  RobotState a(r, p[0]);
  RobotState b(shared, p[1]);
  double mass;
  Eigen::Vector3d com0, com1;
  urdf_mass_and_com(kRobot, p[0].X_WB, joint_values(r, p[0]), &mass, &com0);
  urdf_mass_and_com(kRobot, p[1].X_WB, joint_values(r, p[1]), &mass, &com1);
  EXPECT_NEAR((a.com() - com0).norm(), 0.0, 1e-9);
  EXPECT_NEAR((b.com() - com1).norm(), 0.0, 1e-9);
  EXPECT_GT((com0 - com1).norm(), 0.05);  // the two postures are apart
  const Eigen::Vector3d a_before = a.com();
  const int hand = r.require_link("LARM_LINK6");
  const Eigen::Isometry3d hand_before = a.link_pose(hand);
  RobotState c = a;  // a copy is a state of its own
  c.set_posture(p[2]);
  b.set_posture(p[2]);
  EXPECT_EQ(a.com(), a_before);
  EXPECT_TRUE(a.link_pose(hand).isApprox(hand_before, 0.0));
  EXPECT_EQ(c.com(), b.com());
  EXPECT_GT((c.com() - a.com()).norm(), 0.05);
  // A posture of the wrong size is named, and the state keeps its posture.
  Posture wrong = p[2];
  wrong.q.resize(3);
  EXPECT_THROW(a.set_posture(wrong), InputError);
  EXPECT_EQ(a.com(), a_before);
}

// Two threads, each with its own state of one shared model, compute the CoM and a hand's pose
// of 200 postures each: the same to the bit as one state computing them in turn.
TEST(RobotStateTest, ThreadsShareOneModel) {
  const RobotModel r = RobotModel::load(kRobot);
  const int hand = r.require_link("RARM_LINK6");
  const std::vector<Posture> p = random_postures(r, 400, 22);
  std::vector<Eigen::Vector3d> com_seq(p.size()), hand_seq(p.size());
  {
    RobotState s(r);
    for (std::size_t k = 0; k < p.size(); ++k) {
      s.set_posture(p[k]);
      com_seq[k] = s.com();
      hand_seq[k] = s.link_pose(hand).translation();
    }
  }
  std::vector<Eigen::Vector3d> com_par(p.size()), hand_par(p.size());
  auto work = [&](std::size_t from, std::size_t to) {
    RobotState s(r);
    for (std::size_t k = from; k < to; ++k) {
      s.set_posture(p[k]);
      com_par[k] = s.com();
      hand_par[k] = s.link_pose(hand).translation();
    }
  };
  std::thread t1(work, 0, p.size() / 2), t2(work, p.size() / 2, p.size());
  t1.join();
  t2.join();
  int differ = 0;
  for (std::size_t k = 0; k < p.size(); ++k)
    differ += (com_par[k] != com_seq[k]) + (hand_par[k] != hand_seq[k]);
  EXPECT_EQ(differ, 0);
  EXPECT_GT((com_seq[0] - com_seq[1]).norm(), 1e-3);
}

TEST(RobotModelTest, BadUrdfsAreNamed) {
  auto error = [](const std::string& xml) {
    try {
      RobotModel::from_string(xml, "R.urdf");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("not xml at all").find("R.urdf"), std::string::npos);
  EXPECT_NE(error("<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent "
                  "link='a'/></joint></robot>")
                .find("R.urdf"),
            std::string::npos);
  EXPECT_NE(error("<robot name='x'><link name='a'/><link name='b'><inertial><mass "
                  "value='1'/><inertia ixx='1' ixy='0' ixz='0' "
                  "iyy='1' iyz='0' izz='1'/></inertial></link><joint name='j' "
                  "type='planar'><parent link='a'/>"
                  "<child link='b'/></joint></robot>")
                .find("joint j"),
            std::string::npos);
  EXPECT_THROW(RobotModel::load("/nonexistent/robot.urdf"), InputError);
  RobotModel r = RobotModel::load(kRobot);
  try {
    r.require_joint("NO_SUCH_JOINT");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("NO_SUCH_JOINT"), std::string::npos);
  }
}

}  // namespace
}  // namespace gridwalk::loco
