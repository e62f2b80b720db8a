// The readers on files written by third-party tools (test/mesh/data/, made by make_reference_files.py
// with Gmsh 4.15.2 and meshio 5.3.5): two boxes of 2e-6 m³ (region 3) and 1e-6 m³ (region 4) sharing
// a face, 313 nodes and 960 tets.
#include <gtest/gtest.h>

#include "tessera/mesh/io.hpp"
#include "tessera/mesh/quality.hpp"
#include "tessera/mesh/surface.hpp"

namespace tessera::mesh {
namespace {

const std::filesystem::path kData = std::filesystem::path(TESSERA_TEST_DIR) / "mesh" / "data";

TEST(ReferenceFiles, GmshVersion22And41GiveTheSameMeshWithRegionVolumes) {
  const TetMesh v2 = read_tet_mesh(kData / "gmsh_two_boxes_v22.msh");
  const TetMesh v4 = read_tet_mesh(kData / "gmsh_two_boxes_v41.msh");
  ASSERT_EQ(v4.num_nodes(), 313);
  ASSERT_EQ(v4.num_tets(), 960);  // triangles and lines of the physical surface are skipped
  EXPECT_EQ(v2.positions_m, v4.positions_m);
  EXPECT_EQ(v2.tets, v4.tets);
  EXPECT_EQ(v2.region, v4.region);
  double volume[2] = {0, 0};
  for (int e = 0; e < v4.num_tets(); ++e) {
    ASSERT_TRUE(v4.region[e] == 3 || v4.region[e] == 4) << e;
    volume[v4.region[e] - 3] += signed_volume_m3(v4, e);
  }
  EXPECT_NEAR(volume[0], 0.02 * 0.01 * 0.01, 1e-18);
  EXPECT_NEAR(volume[1], 0.01 * 0.01 * 0.01, 1e-18);
  const Surface s = extract_surface(v4);
  EXPECT_NEAR(enclosed_volume_m3(s.mesh), 3e-6, 1e-18);
  EXPECT_EQ(s.mesh.num_vertices() - 3 * s.mesh.num_triangles() / 2 + s.mesh.num_triangles(), 2);  // V − E + F
}

TEST(ReferenceFiles, MeshioLegacyVtkMatchesTheGmshFile) {
  const TetMesh vtk = read_tet_mesh(kData / "meshio_two_boxes_v42.vtk");
  const TetMesh msh = read_tet_mesh(kData / "gmsh_two_boxes_v41.msh");
  EXPECT_EQ(vtk.positions_m, msh.positions_m);
  EXPECT_EQ(vtk.tets, msh.tets);
  EXPECT_EQ(vtk.region.size(), 0);
}

}  // namespace
}  // namespace tessera::mesh
