// make_tissue reads a scene block through scene::Params and rejects bad or unknown keys.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>

#include "tessera/common/error.hpp"
#include "tessera/mesh/generate.hpp"
#include "tessera/mesh/io.hpp"
#include "tessera/tissue/factory.hpp"
#include "tessera/tissue/fem_body.hpp"

namespace tessera::tissue {
namespace {

scene::Params block(const std::string& yaml) { return scene::Params(YAML::Load(yaml), "scene.yaml", "components.tissue"); }

const char* kDemo =
    "{box: {size_m: [0.04, 0.04, 0.02], cells: [4, 4, 2]}, young_modulus_Pa: 5000, poisson_ratio: 0.45,"
    " density_kg_m3: 1000, rayleigh_alpha_1_s: 1.0, rayleigh_beta_s: 0.01, gravity_m_s2: [0, 0, -9.81],"
    " fixed_below_z_m: 0.0001, integrator: implicit_euler, solver: cg_jacobi, tolerance: 1e-8}";

TEST(TissueFactory, BuildsEveryTypeFromASceneBlock) {
  ASSERT_EQ(tissue_types().size(), 4u);
  auto body = make_tissue("corotational_fem", block(kDemo));
  EXPECT_EQ(body->model_name(), "corotational_fem");
  EXPECT_EQ(body->positions_m().cols(), 5 * 5 * 3);
  auto* fem = dynamic_cast<FemBody*>(body.get());
  ASSERT_NE(fem, nullptr);
  EXPECT_EQ(std::count(fem->model().fixed_dof.begin(), fem->model().fixed_dof.end(), true), 3 * 25);
  EXPECT_EQ(fem->options().solver.kind, solve::SolverKind::kCgJacobi);
  body->step(0.002);
  EXPECT_LT(body->positions_m().row(2).minCoeff(), 0.0201);
  EXPECT_NO_THROW(make_tissue("linear_fem", block(kDemo)));
  EXPECT_NO_THROW(make_tissue("neo_hookean_fem", block(kDemo)));
  EXPECT_NO_THROW(make_tissue("yeoh_fem", block("{box: {size_m: [0.04, 0.04, 0.02], cells: [2, 2, 1]}, c1_Pa: 1152,"
                                                " c2_Pa: 540, poisson_ratio: 0.49, element_order: 2}")));
}

TEST(TissueFactory, ReadsTheMeshFileRelativeToTheScene) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "tessera_tissue_factory_test";
  std::filesystem::create_directories(dir);
  const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.02, 0.02, 0.01), 2, 2, 1);
  mesh::write_tet_mesh(dir / "block.msh", box);
  const scene::Params p(YAML::Load("{mesh: block.msh, young_modulus_Pa: 5000, poisson_ratio: 0.45, fixed_below_z_m: 0}"),
                        dir / "scene.yaml", "components.tissue");
  auto body = make_tissue("corotational_fem", p);
  EXPECT_EQ(body->positions_m().cols(), box.num_nodes());
  EXPECT_EQ(body->rest_mesh().num_tets(), box.num_tets());
  EXPECT_EQ(body->surface_triangles().cols(), 2 * (2 * 2 * 2 + 2 * 2 + 2 * 2));  // 2 triangles per boundary quad
  std::filesystem::remove_all(dir);
}

TEST(TissueFactory, RejectsUnknownKeysBadRangesAndUnknownTypes) {
  auto expect_field = [](const std::string& type, const std::string& yaml, const std::string& field) {
    try {
      make_tissue(type, block(yaml));
      ADD_FAILURE() << "accepted " << yaml;
    } catch (const Error& e) {
      EXPECT_EQ(e.context().field, field) << e.what();
      EXPECT_EQ(e.context().file, "scene.yaml");
    }
  };
  const std::string box = "box: {size_m: [0.04, 0.04, 0.02], cells: [2, 2, 1]}, ";
  expect_field("corotational_fem", "{" + box + "young_modulus_Pa: 5000, poisson_ratio: 0.5}", "components.tissue.poisson_ratio");
  expect_field("corotational_fem", "{" + box + "young_modulus_Pa: 5000, poisson_ratio: 0.3, youngs: 3}", "components.tissue.youngs");
  expect_field("linear_fem", "{" + box + "young_modulus_Pa: 5000, poisson_ratio: 0.3, c1_Pa: 3}", "components.tissue.c1_Pa");
  expect_field("linear_fem", "{" + box + "young_modulus_Pa: -1, poisson_ratio: 0.3}", "components.tissue.young_modulus_Pa");
  expect_field("linear_fem", "{" + box + "young_modulus_Pa: 5, poisson_ratio: 0.3, solver: pardiso}", "components.tissue.solver");
  expect_field("corotational_fem", "{box: {size_m: [0.04, 0.04, 0.02], cells: [2, 0, 1]}, young_modulus_Pa: 5, poisson_ratio: 0.3}",
               "components.tissue.box.cells");
  expect_field("mass_spring", "{" + box + "young_modulus_Pa: 5, poisson_ratio: 0.3}", "components.tissue.type");
}

}  // namespace
}  // namespace tessera::tissue
