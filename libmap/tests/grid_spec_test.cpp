#include "gridwalk/map/grid_spec.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "gridwalk/core/error.hpp"

namespace gridwalk::map {
namespace {

TEST(GridSpecTest, ThePapersGridHas2560451CellsOnTheOctoMapLattice) {
  const GridSpec g =
      GridSpec::from_bounds(Eigen::Vector3d(2.5, -1.0, -0.5), Eigen::Vector3d(7.5, 1.0, 1.5), 0.02);
  EXPECT_EQ(g.size, Eigen::Vector3i(251, 101, 101));
  EXPECT_EQ(g.cell_count(), 2560451);
  for (int a = 0; a < 3; ++a) {
    const double n = g.origin[a] / g.resolution - 0.5;  // an integer on OctoMap's lattice
    EXPECT_NEAR(n, std::round(n), 1e-9);
    EXPECT_LE(std::abs(g.origin[a] - Eigen::Vector3d(2.5, -1.0, -0.5)[a]),
              0.5 * g.resolution + 1e-12);
  }
  EXPECT_EQ(g.describe(), "251x101x101 cells at 0.02 m");
}

TEST(GridSpecTest, KeysIndicesAndCentresAgree) {
  const GridSpec g =
      GridSpec::from_bounds(Eigen::Vector3d(-1, -2, 0), Eigen::Vector3d(1, 2, 1), 0.1);
  for (std::int64_t i : {std::int64_t{0}, std::int64_t{17}, g.cell_count() - 1}) {
    const CellKey k = g.key(i);
    EXPECT_EQ(g.index(k), i);
    CellKey back;
    ASSERT_TRUE(g.key_of(g.center(k) + Eigen::Vector3d(0.049, -0.049, 0.01), &back));
    EXPECT_EQ(g.index(back), i);
  }
  CellKey out;
  EXPECT_FALSE(g.key_of(g.min_corner() - Eigen::Vector3d(0.001, 0, 0), &out));
  EXPECT_FALSE(g.key_of(g.max_corner() + Eigen::Vector3d(0, 0, 0.001), &out));
}

TEST(GridSpecTest, RefusesBadAndHugeGridsNamingThem) {
  EXPECT_THROW(GridSpec::from_bounds(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1), 0.0),
               InputError);
  EXPECT_THROW(GridSpec::from_bounds(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, -1, 1), 0.1),
               InputError);
  const GridSpec huge =
      GridSpec::from_bounds(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(100, 100, 10), 0.01);
  try {
    huge.validate(std::int64_t{1} << 28);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("10001x10001x1001"), std::string::npos) << e.what();
  }
  Eigen::Vector3d lo, hi;
  parse_bounds("--grid", "2.5:7.5,-1:1,-0.5:1.5", &lo, &hi);
  EXPECT_EQ(lo, Eigen::Vector3d(2.5, -1, -0.5));
  EXPECT_EQ(hi, Eigen::Vector3d(7.5, 1, 1.5));
  EXPECT_THROW(parse_bounds("--grid", "1:2,3:4", &lo, &hi), InputError);
  EXPECT_THROW(parse_bounds("--grid", "1:2,3:x,5:6", &lo, &hi), InputError);
}

}  // namespace
}  // namespace gridwalk::map
