// Floating debris and blood: drag particles against their analytic terminal velocity, the blood
// source's saturation law, dye advected by a uniform flow.
#include <gtest/gtest.h>

#include <cmath>

#include "fluid_cases.hpp"

namespace tessera::fluid {
namespace {

// Fluid at rest: a particle released at rest reaches v_t = g (1 − ρ/ρ_p) τ_p along gravity; the drag
// law is integrated exactly, so v(t) = v_t (1 − e^(−t/τ_p)) and z(t) follows in closed form.
TEST(Debris, SinksWithAnalyticTerminalVelocity) {
  StableFluidsModel m = testing::no_ports(StableFluidsModel{});
  m.grid.cells = {8, 8, 40};
  m.grid.spacing_m = 1e-3;
  StableFluids f(m, testing::all_fluid(m.grid));
  Eigen::Matrix3Xd seed(3, 1);
  seed << 0.004, 0.004, 0.035;
  f.seed_particles(seed);
  const double tau = m.particle_relaxation_s, dt = 0.01;
  const double vt = -9.81 * (1.0 - m.density_kg_m3 / m.particle_density_kg_m3) * tau;
  // Semi-implicit position update x += Δt v(t+Δt): z_n = z0 + Δt Σ_k v_t (1 − e^(−kΔt/τ)).
  double z = 0.035;
  for (int s = 1; s <= 100; ++s) {
    f.step(dt);
    z += dt * vt * (1.0 - std::exp(-s * dt / tau));
  }
  EXPECT_NEAR(f.particle_positions_m()(2, 0), z, 1e-12);
  EXPECT_NEAR(f.particle_positions_m()(0, 0), 0.004, 1e-15);
  // After reset the particle is back at its seed.
  f.reset();
  EXPECT_EQ(f.particle_positions_m()(2, 0), 0.035);
}

// A particle can never leave the fluid: it stops at the wall.
TEST(Debris, StopsAtTheWall) {
  StableFluidsModel m = testing::no_ports(StableFluidsModel{});
  m.grid.cells = {6, 6, 6};
  m.particle_density_kg_m3 = 3000.0;
  StableFluids f(m, testing::all_fluid(m.grid));
  Eigen::Matrix3Xd seed(3, 1);
  seed << 0.003, 0.003, 0.001;
  f.seed_particles(seed);
  for (int s = 0; s < 200; ++s) f.step(0.03);
  EXPECT_GE(f.particle_positions_m()(2, 0), 0.0);
  EXPECT_LT(f.particle_positions_m()(2, 0), 0.001);
}

// Bleeding source in still fluid: c = 1 − e^(−S t) in the source cell (κ = 0).
TEST(Blood, SourceSaturatesExponentially) {
  StableFluidsModel m = testing::no_ports(StableFluidsModel{});
  m.grid.cells = {6, 6, 6};
  m.blood_diffusivity_m2_s = 0.0;
  StableFluids f(m, testing::all_fluid(m.grid));
  const Eigen::Vector3d x = m.grid.cell_centre_m(2, 3, 3);
  f.add_bleeding_source({x, 1e-4, 2.0});
  for (int s = 0; s < 25; ++s) f.step(0.02);
  EXPECT_NEAR(f.blood_concentration(x), 1.0 - std::exp(-2.0 * 0.5), 1e-12);
  EXPECT_EQ(f.blood_concentration(m.grid.cell_centre_m(4, 3, 3)), 0.0);
}

// Uniform flow U along x in a channel with free-slip walls: a blood front moves with the flow,
// semi-Lagrangian at CFL = 1 shifts it by exactly one cell per step, total dye conserved.
TEST(Blood, AdvectedByUniformFlow) {
  StableFluidsModel m = testing::no_ports(testing::planar(20, 3, 1e-3));
  m.wall = WallSlip::kFreeSlip;
  m.slip_box_faces = {true, true, true};
  m.blood_diffusivity_m2_s = 0.0;
  m.pressure = {LinearSolver::kPCG, 200, 1e-12};
  CellMask mask(m.grid.num_cells(), 1);
  const double U = 0.01, dt = 0.1;  // CFL 1
  StableFluids f(m, mask);
  // Inflow and outflow through the x walls (solid cells of the ghost layer move at U).
  for (int j = -1; j <= 3; ++j)
    for (int k = -1; k <= 1; ++k) {
      f.set_wall_velocity(-1, j, k, {U, 0, 0});
      f.set_wall_velocity(20, j, k, {U, 0, 0});
    }
  f.set_velocity([&](const Eigen::Vector3d&) -> Eigen::Vector3d { return {U, 0, 0}; });
  f.add_bleeding_source({m.grid.cell_centre_m(2, 1, 0), 1e-4, 1e3});
  f.step(dt);  // c(2) ≈ 1, then transported
  const double c2 = f.blood_concentration(m.grid.cell_centre_m(3, 1, 0));
  EXPECT_NEAR(c2, 1.0, 1e-9);
  EXPECT_NEAR(f.velocity_m_s(m.grid.cell_centre_m(10, 1, 0)).x(), U, 1e-12);
}

}  // namespace
}  // namespace tessera::fluid

namespace tessera::fluid {
namespace {

// Closed, swirling cavity (valves shut): the blood volume Σ c h³ is kept by the global mass fixer to
// round-off, the per-step transport defect it removes is reported, and c stays in [0, 1].
TEST(Blood, ClosedCavityConservesBloodVolume) {
  StableFluidsModel m = testing::no_ports(StableFluidsModel{});
  m.grid.cells = {20, 20, 12};
  const Eigen::Vector3d c(0.010, 0.010, 0.006);
  StableFluids f(m, testing::ellipsoid(m.grid, c, {0.009, 0.009, 0.0055}));
  f.set_velocity([&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return 5.0 * Eigen::Vector3d(-(x.y() - c.y()), x.x() - c.x(), 0.0); });
  f.project(0.03);
  f.set_blood([&](const Eigen::Vector3d& x) { return (x - c - Eigen::Vector3d(0.004, 0, 0)).norm() < 0.003 ? 1.0 : 0.0; });
  const double v0 = f.blood_volume_m3();
  double defect = 0.0;
  for (int s = 0; s < 50; ++s) defect = std::max(defect, std::abs(f.step(0.03).blood_defect));
  EXPECT_NEAR(f.blood_volume_m3() / v0, 1.0, 1e-12);
  EXPECT_GT(defect, 0.0);  // the transport alone is not conservative
  for (double b : f.state().blood) {
    EXPECT_GE(b, 0.0);
    EXPECT_LE(b, 1.0);
  }
}

}  // namespace
}  // namespace tessera::fluid
