// Mass conservation of the projection, hydrostatic balance, quiescence, unconditional stability and
// thread determinism (spec §8.2 items 1, 2, 3, 6, 9).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fluid_cases.hpp"

namespace tessera::fluid {
namespace {

using testing::accurate;
using testing::no_ports;

StableFluidsModel closed_box(int n, double h) {
  StableFluidsModel m;
  m.grid.cells = {n, n, n};
  m.grid.spacing_m = h;
  return no_ports(m);
}

// A swirling, strongly divergent field.
Eigen::Vector3d rough(const Eigen::Vector3d& x) {
  return {std::sin(300 * x.y()) + 0.5 * std::cos(200 * x.x() * x.z() * 1e2), std::cos(250 * x.z()) + x.x() * 40,
          std::sin(170 * x.x() + 90 * x.y())};
}

TEST(Projection, ConvergedSolverMakesFieldDivergenceFreeInEllipsoid) {
  StableFluidsModel m = accurate(closed_box(20, 1e-3));
  m.pressure.tolerance = 1e-13;
  StableFluids f(m, testing::ellipsoid(m.grid, {0.01, 0.01, 0.01}, {0.009, 0.007, 0.0085}));
  f.set_velocity(rough);
  const double div0 = f.max_divergence_1_s();
  const FluidStepReport r = f.project(0.01);
  double umax = 0.0;
  for (int a = 0; a < 3; ++a)
    for (double v : f.state().velocity_m_s[a]) umax = std::max(umax, std::abs(v));
  const double rel = r.max_divergence_1_s * m.grid.spacing_m / umax;
  std::printf("max|div| before %.3g 1/s, after %.3g 1/s, max|div| h / max|u| = %.3g\n", div0, r.max_divergence_1_s, rel);
  EXPECT_GT(div0 * m.grid.spacing_m / umax, 0.1);
  EXPECT_LT(rel, 1e-6);
}

// Residual after Jacobi and red-black GS sweeps falls with the sweep count; at 80 sweeps GS beats Jacobi.
TEST(Projection, ResidualFallsWithIterationCount) {
  double last_jacobi = 1.0, last_gs = 1.0;
  for (int iters : {5, 20, 80}) {
    double res[2];
    for (int s = 0; s < 2; ++s) {
      StableFluidsModel m = closed_box(16, 1e-3);
      m.pressure = {s == 0 ? LinearSolver::kJacobi : LinearSolver::kRedBlackGS, iters, 1e-6};
      StableFluids f(m, testing::all_fluid(m.grid));
      f.set_velocity(rough);
      res[s] = f.project(0.01).pressure_residual;
    }
    std::printf("%2d sweeps: residual Jacobi %.4f, red-black GS %.4f\n", iters, res[0], res[1]);
    EXPECT_LT(res[0], last_jacobi);
    last_jacobi = res[0];
    last_gs = res[1] < last_gs ? res[1] : -1.0;
    ASSERT_GT(last_gs, 0.0);
  }
  EXPECT_LT(last_jacobi, 0.25);
  EXPECT_LT(last_gs, 0.7 * last_jacobi);
  // Over-relaxed red-black sweeps (SOR, ω = 1.8): 20 of them beat 80 Jacobi sweeps.
  StableFluidsModel m = closed_box(16, 1e-3);
  m.pressure = {LinearSolver::kRedBlackGS, 20, 1e-6, 1.8};
  StableFluids f(m, testing::all_fluid(m.grid));
  f.set_velocity(rough);
  const double sor = f.project(0.01).pressure_residual;
  std::printf("20 sweeps red-black SOR 1.8: residual %.4f\n", sor);
  EXPECT_LT(sor, 0.85 * last_jacobi);
}

// A uniform body force (gravity) in a closed box is a pure gradient: the projection absorbs all of it.
TEST(Projection, HydrostaticBalanceLeavesNoFlow) {
  StableFluidsModel m = accurate(closed_box(12, 1e-3));
  m.pressure.tolerance = 1e-14;
  m.gravity_m_s2.setZero();  // gravity enters here as one step's body force only
  StableFluids f(m, testing::all_fluid(m.grid));
  const double dt = 0.03, g = 9.81;
  f.set_velocity([&](const Eigen::Vector3d&) { return Eigen::Vector3d(0, 0, -g * dt); });
  f.project(dt);
  double umax = 0.0;
  for (int a = 0; a < 3; ++a)
    for (double v : f.state().velocity_m_s[a]) umax = std::max(umax, std::abs(v));
  EXPECT_LT(umax, 1e-8);
  // The pressure is hydrostatic: p(z) − p(z') = ρ g (z' − z).
  const auto& p = f.state().pressure_Pa;
  const double dp = p[m.grid.index(5, 5, 2)] - p[m.grid.index(5, 5, 9)];
  EXPECT_NEAR(dp, 1000.0 * g * 7 * 1e-3, 1e-6);
}

TEST(Projection, QuiescentFluidStaysExactlyAtRest) {
  StableFluidsModel m = closed_box(8, 1e-3);
  StableFluids f(m, testing::ellipsoid(m.grid, {0.004, 0.004, 0.004}, {0.0035, 0.003, 0.0038}));
  for (int s = 0; s < 10000; ++s) f.step(0.03);
  for (int a = 0; a < 3; ++a)
    for (double v : f.state().velocity_m_s[a]) ASSERT_EQ(v, 0.0);
}

// Closed cavity, valves shut: the field stays divergence-free, the lumped volume is constant, and the
// net volume flux through the walls is zero.
TEST(Projection, ClosedCavityKeepsVolume) {
  StableFluidsModel m = accurate(closed_box(16, 1e-3));
  m.initial_cavity_pressure_Pa = 5000.0;
  m.hydraulics.rest_volume_m3 = 2e-6;
  StableFluids f(m, testing::ellipsoid(m.grid, {0.008, 0.008, 0.008}, {0.007, 0.006, 0.0075}));
  f.set_velocity([](const Eigen::Vector3d& x) -> Eigen::Vector3d { return Eigen::Vector3d(-(x.y() - 0.008), x.x() - 0.008, 0.2 * (x.x() - 0.008)) * 10.0; });
  const double v0 = f.cavity_volume_m3();
  double max_div = 0.0;
  for (int s = 0; s < 50; ++s) max_div = std::max(max_div, f.step(0.03).max_divergence_1_s);
  EXPECT_NEAR(f.cavity_volume_m3() / v0, 1.0, 1e-6);
  EXPECT_EQ(f.hydraulics().cavity_pressure_Pa, 5000.0);
  // Σ div h³ = net boundary flux; relative to the cell flux scale |u| h².
  EXPECT_LT(max_div * 1e-3 / 0.08, 1e-6);
}

// Δt at 10× the CFL limit: semi-Lagrangian advection is bounded, the kinetic energy never grows.
TEST(Projection, TenTimesCflStaysBoundedAndDissipative) {
  for (int variant = 0; variant < 3; ++variant) {
    StableFluidsModel m = closed_box(16, 1e-3);
    m.advection = variant == 1 ? Advection::kMacCormack : Advection::kSemiLagrangian;
    m.intermediate_projection = variant == 2;  // Stam 2003
    m.pressure = {LinearSolver::kPCG, 500, 1e-10};
    StableFluids f(m, testing::ellipsoid(m.grid, {0.008, 0.008, 0.008}, {0.0075, 0.0075, 0.0075}));
    f.set_velocity([](const Eigen::Vector3d& x) -> Eigen::Vector3d { return Eigen::Vector3d(-(x.y() - 0.008), x.x() - 0.008, 0) * 50.0; });
    f.project(0.01);
    double umax = 0.0;
    for (int a = 0; a < 3; ++a)
      for (double v : f.state().velocity_m_s[a]) umax = std::max(umax, std::abs(v));
    double e_prev = 1e300;
    const double dt = 10.0 * 1e-3 / umax;
    for (int s = 0; s < 30; ++s) {
      const FluidStepReport r = f.step(dt);
      ASSERT_TRUE(std::isfinite(r.kinetic_energy_J));
      EXPECT_LE(r.kinetic_energy_J, e_prev * (1 + 1e-9)) << "step " << s;
      if (s == 0) {
        EXPECT_GT(r.cfl, 5.0);
      }
      e_prev = r.kinetic_energy_J;
    }
  }
}

// Jacobi, red-black GS and PCG: 1 and 2 slabs/threads give bitwise identical fields.
TEST(Determinism, OneAndTwoThreadsGiveIdenticalFields) {
  for (LinearSolver solver : {LinearSolver::kJacobi, LinearSolver::kRedBlackGS, LinearSolver::kPCG}) {
    StableFluidsState st[2];
    for (int t = 0; t < 2; ++t) {
      StableFluidsModel m = closed_box(12, 1.6e-3);
      m.grid.cells.z() = 11;
      m.threads = t + 1;
      m.pressure.solver = m.diffusion.solver = solver;
      m.viscosity_Pa_s = 0.05;
      m.advection = Advection::kMacCormack;
      m.initial_commands = {1.0, 1.0, 13332.0};
      Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();
      tip.translation() = Eigen::Vector3d(0.01, 0.01, 0.006);
      m.initial_T_world_tip = tip;
      StableFluids f(m, testing::ellipsoid(m.grid, {0.01, 0.01, 0.009}, {0.009, 0.008, 0.008}));
      f.add_bleeding_source({{0.012, 0.01, 0.01}, 1e-3, 5.0});
      Eigen::Matrix3Xd seeds(3, 2);
      seeds << 0.01, 0.011, 0.01, 0.009, 0.01, 0.008;
      f.seed_particles(seeds);
      for (int s = 0; s < 3; ++s) f.step(0.03);
      st[t] = f.state();
    }
    for (int a = 0; a < 3; ++a) EXPECT_EQ(st[0].velocity_m_s[a], st[1].velocity_m_s[a]);
    EXPECT_EQ(st[0].q_m2_s, st[1].q_m2_s);
    EXPECT_EQ(st[0].blood, st[1].blood);
    EXPECT_TRUE(st[0].particle_positions_m == st[1].particle_positions_m);
    double vmax = 0.0;
    for (double v : st[0].velocity_m_s[0]) vmax = std::max(vmax, std::abs(v));
    EXPECT_GT(vmax, 1e-3);  // something happened
  }
}

}  // namespace
}  // namespace tessera::fluid
