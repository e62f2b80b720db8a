#include "tessera/world/simulation.hpp"

#include <gtest/gtest.h>

#include <cmath>


#include "../support/temp_file.hpp"
#include "tessera/common/error.hpp"
#include "tessera/world/tool_command.hpp"

namespace tessera::world {
namespace {

std::filesystem::path write_scene(const std::string& name, const std::string& text) {
  return test::write_temp_file("tessera_world_test", name, text);
}

const std::string kTissue = R"(  tissue:
    type: corotational_fem
    box: {origin_m: [0, 0, 0], size_m: [0.04, 0.04, 0.02], cells: [4, 4, 2]}
    young_modulus_Pa: 5000
    poisson_ratio: 0.45
    density_kg_m3: 1000
    gravity_m_s2: [0, 0, 0]
    fixed_below_z_m: 0.0005
)";
const std::string kTool = R"(  tool:
    type: sphere_tool
    rate: haptic
    frame_id: probe
    radius_m: 0.005
    initial_position_m: [0.02, 0.02, 0.03]
)";
const std::string kContact = R"(  contact:
    type: node_penalty
    rate: haptic
    stiffness_N_m: 200
    damping_N_s_m: 0.2
)";
const std::string kHeader = "scene: t\nrates_Hz: {main: 500, haptic: 1000}\ncomponents:\n";

Simulation make(const std::string& name, const std::string& components, const Registry& r = builtin_registry()) {
  return Simulation(scene::load_scene_file(write_scene(name, kHeader + components)), r);
}

Eigen::Isometry3d at(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

TEST(Registry, ComponentsTheSceneDoesNotNameAreNeverConstructed) {
  Registry r = builtin_registry();
  int counting_tool_calls = 0;
  r.add<ToolSetup>("tool", "counting_tool", [&](const scene::Params&, const BuildContext&) {
    ++counting_tool_calls;
    return std::make_unique<ToolSetup>();
  });
  const Simulation tissue_only = make("tissue_only.yaml", kTissue, r);
  EXPECT_EQ(r.constructed("corotational_fem"), 1);
  for (const char* unused :
       {"linear_fem", "neo_hookean_fem", "sphere_tool", "capsule_tool", "node_penalty", "stable_fluids", "counting_tool"})
    EXPECT_EQ(r.constructed(unused), 0) << unused;
  EXPECT_EQ(counting_tool_calls, 0);
  EXPECT_FALSE(tissue_only.has_tool());
  // The tissue's hand-over and main; haptic steps nothing here: no group for it.
  EXPECT_EQ(tissue_only.scheduler().num_groups(), 2);
  EXPECT_EQ(tissue_only.scheduler().group_name(0), "tissue_hand_over");

  const Simulation with_tool = make("counting.yaml", kTissue + "  tool: {type: counting_tool}\n", r);
  EXPECT_EQ(counting_tool_calls, 1);
  EXPECT_EQ(r.constructed("corotational_fem"), 2);
}

TEST(Registry, UnknownTypeNamesFileLineAndKey) {
  try {
    make("unknown_type.yaml", "  tissue:\n    type: jelly_fem\n");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().line, 5);
    EXPECT_EQ(e.context().field, "components.tissue.type");
    EXPECT_NE(e.message().find("unknown tissue type 'jelly_fem'"), std::string::npos) << e.what();
    EXPECT_NE(e.message().find("corotational_fem"), std::string::npos) << "the error lists the known types";
  }
}

TEST(Registry, UnknownComponentParameterIsRejectedWithItsLine) {
  try {
    make("typo.yaml", kTissue + kTool + "    radius_mm: 5\n");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "components.tool.radius_mm");
    EXPECT_EQ(e.context().line, 18);
  }
}

TEST(Registry, ContactWithoutToolIsAnError) {
  EXPECT_THROW(make("contact_alone.yaml", kTissue + kContact), Error);
}

TEST(Simulation, RateGroupsRunAtTheirRatesInLockStep) {
  Simulation sim = make("rates.yaml", kTissue + kTool + kContact);
  sim.step(10);
  EXPECT_EQ(sim.now_ns(), 20'000'000);
  const auto& s = sim.scheduler();
  EXPECT_EQ(s.stats(s.find_group("main")).steps, 10);
  EXPECT_EQ(s.stats(s.find_group("haptic")).steps, 20);
}

// A sphere has no preferred orientation: yawing the tool frame must only rotate the reported
// wrench (tool frame), never change the world-frame force.
TEST(Simulation, PressedProbeWrenchIsReportedInTheToolFrame) {
  auto press = [](double yaw_rad) {
    Simulation sim = make("press.yaml", kTissue + kTool + kContact);
    Eigen::Isometry3d T = at(0.02, 0.02, 0.0235);  // 1.5 mm into the top face (z = 0.02)
    T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    sim.command_tool_pose(T);
    sim.step(50);
    return sim.tool_wrench();
  };
  const ToolWrench straight = press(0.0), yawed = press(0.4);
  ASSERT_GT(straight.num_contacts, 0);
  EXPECT_GT(straight.force_N.z(), 0.0);  // the block pushes the probe up
  EXPECT_LE(straight.max_penetration_m, 0.0015 + 1e-12);
  // Each node force is at most k · (largest penetration).
  EXPECT_LE(straight.force_N.norm(), straight.num_contacts * 200.0 * straight.max_penetration_m * (1 + 1e-12));
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_NEAR((R * yawed.force_N - straight.force_N).norm(), 0.0, 1e-9 * straight.force_N.norm());
  EXPECT_NEAR((R * yawed.torque_Nm - straight.torque_Nm).norm(), 0.0, 1e-9 * straight.force_N.norm() * 0.005);
}

TEST(Simulation, LockStepRunsAreBitIdenticalAndResetRestoresTheStart) {
  auto run = [](double z) {
    Simulation sim = make("det.yaml", kTissue + kTool + kContact);
    const std::uint64_t start = sim.state_hash();
    sim.command_tool_pose(at(0.02, 0.02, z));
    sim.step(25);
    const std::uint64_t end = sim.state_hash();
    sim.reset();
    EXPECT_EQ(sim.state_hash(), start);
    return end;
  };
  EXPECT_EQ(run(0.024), run(0.024));
  EXPECT_NE(run(0.024), run(0.0241));
}

TEST(Simulation, BadToolCommandsAreRejectedAndTheLastGoodOneKept) {
  Simulation sim = make("bad.yaml", kTissue + kTool + kContact);
  sim.command_tool_pose(at(0.02, 0.02, 0.024));
  Eigen::Isometry3d nan_pose = at(0.02, 0.02, std::nan(""));
  EXPECT_THROW(sim.command_tool_pose(nan_pose), Error);
  Eigen::Isometry3d sheared = at(0.02, 0.02, 0.02);
  sheared.linear()(0, 1) = 0.3;
  EXPECT_THROW(sim.command_tool_pose(sheared), Error);
  sim.step(1);
  EXPECT_NEAR(sim.tool_state().T_world_tool.translation().z(), 0.024, 0.0);
}

TEST(ToolCommand, ValidatesFrameFinitenessAndQuaternionNorm) {
  const Eigen::Quaterniond unit(1, 0, 0, 0);
  EXPECT_NO_THROW(validate_pose_command({0, 0, 0}, unit, "world", "world"));
  try {
    validate_pose_command({0, 0, 0}, unit, "camera", "world");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "header.frame_id");
  }
  EXPECT_THROW(validate_pose_command({0, std::nan(""), 0}, unit, "world", "world"), Error);
  EXPECT_THROW(validate_pose_command({0, 0, 0}, Eigen::Quaterniond(0.5, 0, 0, 0), "world", "world"), Error);
  // Within tolerance: accepted and renormalised to a proper rotation.
  const Eigen::Isometry3d T = validate_pose_command({0, 0, 0}, Eigen::Quaterniond(1.0005, 0, 0, 0), "world", "world");
  EXPECT_NEAR((T.linear() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-15);
}

}  // namespace
}  // namespace tessera::world

namespace tessera::world {
namespace {

// The shipped default scene: a probe held 2 mm deep settles to a steady upward force (the contact
// stiffness, 500 N/m per node, is implicit in the tissue step).
TEST(DefaultScene, HeldProbeForceSettles) {
  Simulation sim(scene::load_scene_file(std::filesystem::path(TESSERA_DATA_DIR) / "scenes/tissue_probe.yaml"),
                 builtin_registry());
  sim.command_tool_pose(at(0.02, 0.02, 0.023));
  sim.step(300);  // 0.6 s
  const ToolWrench a = sim.tool_wrench();
  sim.step(50);
  const ToolWrench b = sim.tool_wrench();
  ASSERT_GT(a.num_contacts, 0);
  // At most k · penetration per contact node, and a real fraction of it once the block has yielded.
  EXPECT_GT(a.force_N.z(), 0.25 * 500.0 * a.max_penetration_m * a.num_contacts);
  EXPECT_LE(a.force_N.norm(), 500.0 * a.max_penetration_m * a.num_contacts * (1 + 1e-9));
  EXPECT_NEAR(b.force_N.z(), a.force_N.z(), 0.01 * a.force_N.z());
}

}  // namespace
}  // namespace tessera::world

namespace tessera::world {
namespace {

const std::string kFluidHeader = "scene: f\nrates_Hz: {main: 100, fluid: 25}\ncomponents:\n";
const std::string kFluid = R"(  fluid:
    type: stable_fluids
    rate: fluid
    domain_min_m: [-0.01, -0.01, -0.01]
    domain_max_m: [0.01, 0.01, 0.01]
    spacing_m: 0.002
    outflow_open: 0
)";

// The fluid is stepped by its own rate group, and the valve and pump commands reach it: with the
// outflow shut the cavity fills towards the pump pressure as P(t) = P_pump (1 − e^(−t/τ)), τ = R_in C
// (the lumped hydraulics of the hysteroscopy spec), which the lock-step run reproduces at its ticks.
TEST(Fluid, StepsAtItsRateAndFollowsValveAndPumpCommands) {
  Simulation sim(scene::load_scene_file(write_scene("fluid.yaml", kFluidHeader + kFluid)), builtin_registry());
  ASSERT_NE(sim.fluid(), nullptr);
  sim.command_pump_pressure(10000.0);
  sim.step(20);  // 0.2 s of main time: 5 fluid steps at 25 Hz
  const auto& s = sim.scheduler();
  EXPECT_EQ(s.stats(s.find_group("fluid")).steps, 5);
  EXPECT_NEAR(sim.fluid()->time_s(), 0.2, 1e-12);
  const double tau_s = 3.2e9 * 3.75e-10;  // default R_in · C_cav = 1.2 s
  EXPECT_NEAR(sim.fluid()->hydraulics().cavity_pressure_Pa, 10000.0 * (1 - std::exp(-0.2 / tau_s)), 0.01 * 10000.0 * 0.2 / tau_s);
  // Inflow shut too: the pressure holds (closed cavity).
  sim.command_valves(0.0, 0.0);
  const double held = sim.fluid()->hydraulics().cavity_pressure_Pa;
  sim.step(20);
  EXPECT_NEAR(sim.fluid()->hydraulics().cavity_pressure_Pa, held, 1e-9 * held);
  EXPECT_THROW(sim.command_valves(1.5, 0.0), Error);
}

TEST(Fluid, CavityWallFromTissueNeedsATissue) {
  try {
    Simulation sim(scene::load_scene_file(write_scene("fluid_wall.yaml", kFluidHeader + kFluid + "    cavity_wall: tissue\n")),
                   builtin_registry());
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "components.fluid.cavity_wall");
  }
}

}  // namespace
}  // namespace tessera::world
