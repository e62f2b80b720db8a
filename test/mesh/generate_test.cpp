#include "tessera/mesh/generate.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <map>
#include <set>

namespace tessera::mesh {
namespace {

double volume(const TetMesh& m, int e) {
  const auto& x = m.positions_m;
  const auto t = m.tets.col(e);
  return (x.col(t[1]) - x.col(t[0])).dot((x.col(t[2]) - x.col(t[0])).cross(x.col(t[3]) - x.col(t[0]))) / 6.0;
}

// Both splits: positive volumes summing to the box volume, and a conforming mesh (every interior
// face shared by exactly two tets, so the boundary faces tile the box surface exactly).
class BoxSplit : public ::testing::TestWithParam<HexSplit> {};

TEST_P(BoxSplit, PositiveVolumesSumToBoxAndFacesConform) {
  const Eigen::Vector3d size(0.1, 0.02, 0.03);
  const TetMesh m = make_box(Eigen::Vector3d(1, 2, 3), size, 5, 3, 4, GetParam());
  EXPECT_EQ(m.num_nodes(), 6 * 4 * 5);
  EXPECT_EQ(m.num_tets(), 5 * 3 * 4 * (GetParam() == HexSplit::kSix ? 6 : 5));
  double total = 0;
  std::map<std::set<int>, int> faces;
  for (int e = 0; e < m.num_tets(); ++e) {
    const double v = volume(m, e);
    EXPECT_GT(v, 0.0) << "tet " << e;
    total += v;
    for (int skip = 0; skip < 4; ++skip) {
      std::set<int> f;
      for (int a = 0; a < 4; ++a)
        if (a != skip) f.insert(m.tets(a, e));
      ++faces[f];
    }
  }
  EXPECT_NEAR(total, size.prod(), 1e-15);
  double boundary_area = 0;
  for (const auto& [f, count] : faces) {
    ASSERT_LE(count, 2);
    if (count == 1) {
      std::vector<int> n(f.begin(), f.end());
      const auto& x = m.positions_m;
      boundary_area += 0.5 * (x.col(n[1]) - x.col(n[0])).cross(x.col(n[2]) - x.col(n[0])).norm();
    }
  }
  EXPECT_NEAR(boundary_area, 2 * (size.x() * size.y() + size.y() * size.z() + size.x() * size.z()), 1e-14);
}

INSTANTIATE_TEST_SUITE_P(Splits, BoxSplit, ::testing::Values(HexSplit::kFive, HexSplit::kSix));

}  // namespace
}  // namespace tessera::mesh
