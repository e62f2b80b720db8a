#include "tessera/mesh/surface.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <numeric>
#include <set>
#include <utility>

#include "tessera/mesh/generate.hpp"
#include "tessera/mesh/quality.hpp"

namespace tessera::mesh {
namespace {

struct Topology {
  int vertices = 0, edges = 0, faces = 0, components = 0;
  bool closed_and_consistent = true;  // every edge in exactly 2 triangles, traversed once each way
  int euler() const { return vertices - edges + faces; }
};

Topology topology(const TriMesh& s) {
  Topology t;
  t.vertices = s.num_vertices();
  t.faces = s.num_triangles();
  std::map<std::pair<int, int>, int> directed;
  std::vector<int> parent(static_cast<std::size_t>(s.num_vertices()));
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int v) {
    while (parent[static_cast<std::size_t>(v)] != v) v = parent[static_cast<std::size_t>(v)];
    return v;
  };
  for (int f = 0; f < s.num_triangles(); ++f)
    for (int a = 0; a < 3; ++a) {
      const int i = s.triangles(a, f), j = s.triangles((a + 1) % 3, f);
      ++directed[{i, j}];
      parent[static_cast<std::size_t>(root(i))] = root(j);
    }
  for (const auto& [e, n] : directed) {
    if (n != 1 || directed.count({e.second, e.first}) != 1) t.closed_and_consistent = false;
    if (e.first < e.second) ++t.edges;
  }
  std::set<int> roots;
  for (int v = 0; v < s.num_vertices(); ++v) roots.insert(root(v));
  t.components = static_cast<int>(roots.size());
  return t;
}

TEST(Surface, BoxIsClosedSphereWithOutwardNormalsAndExactVolume) {
  const Eigen::Vector3d size(0.1, 0.02, 0.03);
  const TetMesh m = make_box(Eigen::Vector3d(1, 2, 3), size, 5, 3, 4, HexSplit::kFive);
  const Surface s = extract_surface(m);
  const Topology t = topology(s.mesh);
  EXPECT_TRUE(t.closed_and_consistent);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.euler(), 2);
  EXPECT_EQ(t.faces, 2 * 2 * (5 * 3 + 3 * 4 + 5 * 4));
  EXPECT_EQ(t.vertices, 6 * 4 * 5 - 4 * 2 * 3);  // all nodes but the interior ones
  EXPECT_NEAR(enclosed_volume_m3(s.mesh), size.prod(), 1e-18);
  EXPECT_NEAR(enclosed_volume_m3(s.mesh), quality(m).total_volume_m3, 1e-18);
  const Eigen::Vector3d centre = Eigen::Vector3d(1, 2, 3) + size / 2;
  for (int f = 0; f < s.mesh.num_triangles(); ++f) {
    const auto& x = s.mesh.positions_m;
    const Eigen::Vector3d a = x.col(s.mesh.triangles(0, f)), b = x.col(s.mesh.triangles(1, f)), c = x.col(s.mesh.triangles(2, f));
    EXPECT_GT((b - a).cross(c - a).dot((a + b + c) / 3 - centre), 0) << "triangle " << f;
  }
}

TEST(Surface, VerticesMapToNodesAndTrianglesToOwningTets) {
  const TetMesh m = make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), 3, 3, 3);
  const Surface s = extract_surface(m);
  ASSERT_EQ(s.nodes.size(), static_cast<std::size_t>(s.mesh.num_vertices()));
  EXPECT_TRUE(std::is_sorted(s.nodes.begin(), s.nodes.end()));
  for (int v = 0; v < s.mesh.num_vertices(); ++v) EXPECT_EQ(s.mesh.positions_m.col(v), m.positions_m.col(s.nodes[static_cast<std::size_t>(v)]));
  ASSERT_EQ(s.tet_of_triangle.size(), s.mesh.num_triangles());
  for (int f = 0; f < s.mesh.num_triangles(); ++f)
    for (int a = 0; a < 3; ++a) {
      const int node = s.nodes[static_cast<std::size_t>(s.mesh.triangles(a, f))];
      const auto tet = m.tets.col(s.tet_of_triangle[f]);
      EXPECT_TRUE(tet[0] == node || tet[1] == node || tet[2] == node || tet[3] == node);
    }
}

// A closed shell has two boundary spheres: χ = 2 + 2, and the divergence theorem over both (the inner
// one wound into the cavity) gives the tissue volume.
TEST(Surface, EllipsoidShellHasTwoSpheresEnclosingTheTissueVolume) {
  EllipsoidShellSpec spec;
  spec.inner_radii_m = {0.02, 0.025, 0.03};
  spec.outer_radii_m = {0.03, 0.035, 0.04};
  spec.cells = 6;
  const TetMesh m = make_ellipsoid_shell(spec);
  const Surface s = extract_surface(m);
  const Topology t = topology(s.mesh);
  EXPECT_TRUE(t.closed_and_consistent);
  EXPECT_EQ(t.components, 2);
  EXPECT_EQ(t.euler(), 4);
  EXPECT_EQ(t.faces, 2 * 2 * 6 * 36);
  EXPECT_NEAR(enclosed_volume_m3(s.mesh), quality(m).total_volume_m3, 1e-16);
}

// The uterus opens through its cervical canal: inner surface, the external os' annulus and outer
// surface form one closed sphere-like surface.
TEST(Surface, UterusWallSurfaceIsClosed) {
  const TetMesh m = make_uterus(UterusSpec{});
  const Surface s = extract_surface(m);
  const Topology t = topology(s.mesh);
  EXPECT_TRUE(t.closed_and_consistent);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.euler(), 2);
  EXPECT_EQ(t.faces, 1200);
  EXPECT_NEAR(enclosed_volume_m3(s.mesh), quality(m).total_volume_m3, 1e-16);
}

}  // namespace
}  // namespace tessera::mesh
