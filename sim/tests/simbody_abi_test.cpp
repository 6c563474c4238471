// Simbody used as Debian built it: inline State code (updQ, updU, updTime) compiled here against
// the library. With NDEBUG this file would not compile (gridwalk/loco/simbody.hpp says why); had it
// compiled with NDEBUG anyway, the layouts of CacheEntryInfo would differ and this loop crash in
// ListOfDependents::notePrerequisiteChange (it did, before the flag was fixed).
#include <gtest/gtest.h>

#include "gridwalk/loco/simbody.hpp"

namespace gridwalk {
namespace {

TEST(SimbodyAbiTest, StateWritesAndRealizationsAgreeWithTheLibrary) {
  using namespace SimTK;
  MultibodySystem system;
  SimbodyMatterSubsystem matter(system);
  GeneralForceSubsystem forces(system);
  Force::Gravity(forces, matter, UnitVec3(0, -1, 0), 9.81);  // across the pins' z axes
  const Body::Rigid body(MassProperties(1.0, Vec3(0.0, 0.0, 0.0), Inertia(1.0, 1.0, 1.0)));
  MobilizedBody::Pin first(matter.Ground(), Transform(), body, Transform(Vec3(0, 1, 0)));
  MobilizedBody::Pin second(first, Transform(), body, Transform(Vec3(0, 1, 0)));
  MobilizedBody::Free free(matter.Ground(), Transform(), body, Transform());
  State s = system.realizeTopology();
  // A double pendulum at rest, q2 = 0, its first link turned by q1: unit masses and inertias,
  // each centre 1 m beyond its pin, the second pin at the first centre. The mass matrix is
  // [[7, 3], [3, 2]], the gravity torques -g sin q1 [3, 1], so qdd1 = -3/5 g sin q1.
  for (int i = 0; i < 2000; ++i) {
    const double q1 = 0.001 * (i % 500);
    s.updQ()[first.getFirstQIndex(s)] = q1;
    s.updQ()[second.getFirstQIndex(s)] = 0;  // (the free body's quaternion stays valid)
    s.updU() = 0;
    s.updTime() = 1e-3 * i;
    system.realize(s, Stage::Acceleration);
    const double expected = -0.6 * 9.81 * std::sin(q1);
    ASSERT_NEAR(s.getUDot()[first.getFirstUIndex(s)], expected, 1e-9) << "at q1 = " << q1;
  }
  // The free body falls freely.
  EXPECT_NEAR(free.getBodyOriginAcceleration(s)[1], -9.81, 1e-12);
}

}  // namespace
}  // namespace gridwalk
