// Every shipped mesh in data/meshes/ reads, validates (read_tet_mesh runs validate()) and has the
// size data/meshes/README.md states.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "tessera/mesh/generate.hpp"
#include "tessera/mesh/io.hpp"
#include "tessera/mesh/quality.hpp"

namespace tessera::mesh {
namespace {

const std::filesystem::path kDir = std::filesystem::path(TESSERA_DATA_DIR) / "meshes";

TEST(ShippedMeshes, EveryMshFileReadsAndValidates) {
  std::set<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(kDir))
    if (entry.path().extension() == ".msh") {
      names.insert(entry.path().filename().string());
      EXPECT_NO_THROW(read_tet_mesh(entry.path())) << entry.path();
    }
  EXPECT_EQ(names, (std::set<std::string>{"beam.msh", "polyp.msh", "soft_block.msh", "uterus_cavity.msh"}));
}

TEST(ShippedMeshes, BeamAndBlockDimensions) {
  const QualityReport beam = quality(read_tet_mesh(kDir / "beam.msh"));
  EXPECT_EQ(beam.num_tets, 1920);
  EXPECT_TRUE(beam.bbox_min_m.isApprox(Eigen::Vector3d(0, -0.01, -0.01)));
  EXPECT_TRUE(beam.bbox_max_m.isApprox(Eigen::Vector3d(0.1, 0.01, 0.01)));
  EXPECT_NEAR(beam.total_volume_m3, 0.1 * 0.02 * 0.02, 1e-18);
  const QualityReport block = quality(read_tet_mesh(kDir / "soft_block.msh"));
  EXPECT_EQ(block.num_tets, 1536);
  EXPECT_EQ(block.bbox_min_m, Eigen::Vector3d::Zero());
  EXPECT_TRUE(block.bbox_max_m.isApprox(Eigen::Vector3d(0.04, 0.04, 0.02)));
}

// The shipped uterus and polyp are what the generators give for the README's commands.
TEST(ShippedMeshes, UterusAndPolypMatchTheirGenerators) {
  const TetMesh uterus = read_tet_mesh(kDir / "uterus_cavity.msh");
  const TetMesh expected = make_uterus(UterusSpec{});
  EXPECT_EQ(uterus.num_tets(), 3312);
  // Same nodes to well below the 17-digit print precision (libm may differ in the last bit elsewhere).
  EXPECT_LT((uterus.positions_m - expected.positions_m).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(uterus.tets, expected.tets);

  const TetMesh polyp = read_tet_mesh(kDir / "polyp.msh");
  const WallPoint wall = UterusProfile(UterusSpec{}).inner_wall(0.6, 0);
  PolypSpec spec;
  spec.base_center_m = wall.position_m;
  spec.axis = wall.normal;
  EXPECT_EQ(polyp.num_tets(), 192);
  EXPECT_LT((polyp.positions_m - make_polyp(spec).positions_m).cwiseAbs().maxCoeff(), 1e-15);
  // The polyp rises into the cavity: every node is on the cavity side of the base plane.
  for (int j = 0; j < polyp.num_nodes(); ++j) EXPECT_GT((polyp.positions_m.col(j) - wall.position_m).dot(wall.normal), -1e-15);
}

}  // namespace
}  // namespace tessera::mesh
