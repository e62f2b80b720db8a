// make_fluid from a scene-file block: parameters through scene::Params, errors with file:line:field.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "tessera/common/error.hpp"
#include "tessera/fluid/factory.hpp"

namespace tessera::fluid {
namespace {

scene::Params block(const std::string& yaml) { return scene::Params(YAML::Load(yaml), "scene.yaml", "components.fluid"); }

const char* kBlock = R"(
domain_min_m: [0.0, 0.0, 0.0]
domain_max_m: [0.012, 0.010, 0.008]
spacing_m: 1.0e-3
cavity_shape: ellipsoid
pressure_solver: red_black_gs
pressure_iterations: 30
advection: maccormack
pump_pressure_Pa: 10000
outflow_open: 0.0
scope_tip_m: [0.004, 0.005, 0.004]
scope_axis: [1, 0, 0]
particle_count: 10
bleeding: {position_m: [0.008, 0.005, 0.004], radius_m: 0.001, rate_1_s: 2.0}
)";

TEST(Factory, BuildsStableFluidsFromSceneBlock) {
  const auto f = make_fluid("stable_fluids", block(kBlock));
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->model_name(), "stable_fluids");
  const auto& sf = dynamic_cast<const StableFluids&>(*f);
  EXPECT_EQ(sf.model().grid.cells, Eigen::Vector3i(14, 12, 10));  // box + one ghost layer per side
  EXPECT_EQ(sf.model().pressure.solver, LinearSolver::kRedBlackGS);
  EXPECT_EQ(sf.model().pressure.iterations, 30);
  EXPECT_EQ(sf.model().advection, Advection::kMacCormack);
  EXPECT_EQ(f->commands().outflow_open, 0.0);
  EXPECT_EQ(f->commands().pump_pressure_Pa, 10000.0);
  EXPECT_EQ(f->particle_positions_m().cols(), 10);
  // Rest volume = voxelised ellipsoid volume, within the voxel error of (4/3)π abc.
  EXPECT_NEAR(sf.model().hydraulics.rest_volume_m3 / (4.0 / 3.0 * 3.14159265 * 0.006 * 0.005 * 0.004), 1.0, 0.1);
  f->step(0.03);
  EXPECT_GT(f->hydraulics().cavity_pressure_Pa, 0.0);
  EXPECT_GT(f->blood_concentration({0.008, 0.005, 0.004}), 0.0);
}

TEST(Factory, UnknownKeyAndBadRangeAreReportedWithField) {
  try {
    make_fluid("stable_fluids", block(std::string(kBlock) + "viscosity_pa_s: 0.001\n"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().file, "scene.yaml");
    EXPECT_NE(e.context().field.find("viscosity_pa_s"), std::string::npos);
  }
  try {
    make_fluid("stable_fluids", block(std::string(kBlock) + "density_kg_m3: -5\n"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "components.fluid.density_kg_m3");
    EXPECT_GT(e.context().line, 0);
  }
  EXPECT_THROW(make_fluid("lattice_boltzmann", block(kBlock)), Error);
}

}  // namespace
}  // namespace tessera::fluid
