// Reference flows: plane Poiseuille (analytic) and the lid-driven cavity at Re = 100 (Ghia, Ghia &
// Shin 1982, J. Comput. Phys. 48, Tables I and II).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fluid_cases.hpp"

namespace tessera::fluid {
namespace {

using testing::accurate;
using testing::planar;

// Channel of height H = 16 h between no-slip plates (rows j = 0 and ny − 1), length 64 h. The end
// columns are walls moving at U along x: a plug inflow and outflow. Far from the ends the profile is
// the plane Poiseuille parabola with the same flux, u(y) = 6 U y (H − y)/H², and the pressure
// gradient is dp/dx = −12 μ U/H² (Re = U H/ν = 1.6, entrance length < 1 H).
TEST(Poiseuille, SteadyProfileMatchesParabolaWithinTwoPercent) {
  const int nx = 64, nf = 16;
  const double h = 1e-3, H = nf * h, U = 1e-3;
  StableFluidsModel m = accurate(planar(nx, nf + 2, h));
  m.viscosity_Pa_s = 1e-2;  // ν = 1e-5 m²/s, diffusion time H²/ν = 25.6 s
  m.incremental_pressure = true;  // steady state free of the splitting slip at νΔt/h² = 10
  m.advection = Advection::kMacCormack;
  CellMask mask(m.grid.num_cells(), 0);
  for (int j = 1; j <= nf; ++j)
    for (int i = 1; i + 1 < nx; ++i) mask[m.grid.dense_index(i, j, 0)] = 1;
  StableFluids f(m, mask);
  for (int j = 1; j <= nf; ++j) {
    f.set_wall_velocity(0, j, 0, {U, 0, 0});
    f.set_wall_velocity(nx - 1, j, 0, {U, 0, 0});
  }
  for (int s = 0; s < 150; ++s) f.step(1.0);  // t = 150 s ≈ 6 diffusion times
  double err = 0.0;
  const double umax = 1.5 * U;
  for (int j = 1; j <= nf; ++j) {
    const double y = (j - 0.5) * h;  // from the lower plate
    const double exact = 6.0 * U * y * (H - y) / (H * H);
    const double u = f.state().velocity_m_s[0][m.grid.index(nx / 2, j, 0)];
    err = std::max(err, std::abs(u - exact) / umax);
  }
  std::printf("Poiseuille 64x16: max |u - parabola| / u_max = %.4f\n", err);
  EXPECT_LT(err, 0.02);
  // Pressure gradient along the centre line between x = 24 h and 40 h.
  const auto& p = f.state().pressure_Pa;
  const double dpdx = (p[m.grid.index(40, nf / 2, 0)] - p[m.grid.index(24, nf / 2, 0)]) / (16 * h);
  const double exact_dpdx = -12.0 * m.viscosity_Pa_s * U / (H * H);
  std::printf("Poiseuille dp/dx = %.6g Pa/m, analytic %.6g Pa/m\n", dpdx, exact_dpdx);
  EXPECT_NEAR(dpdx / exact_dpdx, 1.0, 0.02);
}

// Lid-driven square cavity, Re = U L/ν = 100, N × N fluid cells inside a wall frame, lid = the top
// frame row moving at U. Centre-line velocities against Ghia et al. (1982) Table I (u on x = 0.5) and
// Table II (v on y = 0.5), interior points; the error is |u − u_Ghia| / U.
TEST(LidDrivenCavity, Re100CentreLinesMatchGhiaWithinFivePercent) {
  const int N = 32;
  const double L = 1.0, U = 1.0, h = L / N;
  StableFluidsModel m = accurate(planar(N + 2, N + 2, h));
  m.density_kg_m3 = 1.0;
  m.viscosity_Pa_s = U * L / 100.0;
  m.advection = Advection::kMacCormack;
  m.backtrace = Backtrace::kRK2;
  m.incremental_pressure = true;
  StableFluids f(m, testing::framed(m.grid));
  for (int i = 1; i <= N; ++i) f.set_wall_velocity(i, N + 1, 0, {U, 0, 0});
  const double dt = h / U;
  for (int s = 0; s < static_cast<int>(20.0 / dt); ++s) f.step(dt);

  const double yu[] = {0.9766, 0.9688, 0.9609, 0.9531, 0.8516, 0.7344, 0.6172, 0.5, 0.4531, 0.2813, 0.1719, 0.1016, 0.0703, 0.0625, 0.0547};
  const double ug[] = {0.84123, 0.78871, 0.73722, 0.68717, 0.23151, 0.00332, -0.13641, -0.20581, -0.21090, -0.15662, -0.10150, -0.06434, -0.04775, -0.04192, -0.03717};
  const double xv[] = {0.9688, 0.9609, 0.9531, 0.9453, 0.9063, 0.8594, 0.8047, 0.5, 0.2344, 0.2266, 0.1563, 0.0938, 0.0781, 0.0703, 0.0625};
  const double vg[] = {-0.05906, -0.07391, -0.08864, -0.10313, -0.16914, -0.22445, -0.24533, 0.05454, 0.17527, 0.17507, 0.16077, 0.12317, 0.10890, 0.10091, 0.09233};
  double eu = 0.0, ev = 0.0;
  for (int p = 0; p < 15; ++p) {
    const Eigen::Vector3d a(h + 0.5 * L, h + yu[p] * L, 0.5 * h), b(h + xv[p] * L, h + 0.5 * L, 0.5 * h);
    eu = std::max(eu, std::abs(f.velocity_m_s(a).x() - ug[p] * U) / U);
    ev = std::max(ev, std::abs(f.velocity_m_s(b).y() - vg[p] * U) / U);
  }
  std::printf("lid-driven cavity Re=100, %dx%d: max centre-line error u %.4f, v %.4f (of U)\n", N, N, eu, ev);
  EXPECT_LT(eu, 0.05);
  EXPECT_LT(ev, 0.05);
}

}  // namespace
}  // namespace tessera::fluid

namespace tessera::fluid {
namespace {

// Taylor–Green vortex u = (sin x cos y, −cos x sin y) in the free-slip box [0, π]², an exact
// Navier–Stokes solution whose kinetic energy decays as exp(−4νt) (spec §8.2 item 5, |k|² = 2).
// The split scheme's extra dissipation is first order in Δt: with MacCormack + RK2 on 32², the decay
// is within 3 % at Δt = h/4 and the error halves from Δt = h/2 to h/4; first-order semi-Lagrangian
// advection dissipates more (reported, and asserted to be larger).
double taylor_green_energy_ratio(Advection advection, double dt_over_h) {
  const int N = 32;
  const double pi = 3.14159265358979323846, h = pi / N, nu = 0.05, T = 2.0, dt = dt_over_h * h;
  StableFluidsModel m = accurate(planar(N, N, h));
  m.density_kg_m3 = 1.0;
  m.viscosity_Pa_s = nu;
  m.wall = WallSlip::kFreeSlip;
  m.slip_box_faces = {true, true, true};
  m.advection = advection;
  m.backtrace = advection == Advection::kMacCormack ? Backtrace::kRK2 : Backtrace::kEuler;
  StableFluids f(m, testing::all_fluid(m.grid));
  f.set_velocity([](const Eigen::Vector3d& x) -> Eigen::Vector3d {
    return {std::sin(x.x()) * std::cos(x.y()), -std::cos(x.x()) * std::sin(x.y()), 0.0};
  });
  f.project(dt);  // discretely divergence-free start
  double e0 = 0.0, e = 0.0;
  for (int a = 0; a < 2; ++a)
    for (double u : f.state().velocity_m_s[a]) e0 += u * u;
  e0 *= 0.5 * h * h * h;  // the normalisation of kinetic_energy_J (ρ = 1)
  const int steps = static_cast<int>(std::round(T / dt));
  for (int s = 0; s < steps; ++s) e = f.step(dt).kinetic_energy_J;
  return e / (e0 * std::exp(-4.0 * nu * T));
}

TEST(TaylorGreen, EnergyDecayConvergesToViscousRate) {
  const double mac_half = taylor_green_energy_ratio(Advection::kMacCormack, 0.5);
  const double mac_quarter = taylor_green_energy_ratio(Advection::kMacCormack, 0.25);
  const double sl_quarter = taylor_green_energy_ratio(Advection::kSemiLagrangian, 0.25);
  std::printf("Taylor-Green E(T)/E_exact(T): MacCormack dt=h/2 %.4f, dt=h/4 %.4f; semi-Lagrangian dt=h/4 %.4f\n",
              mac_half, mac_quarter, sl_quarter);
  EXPECT_NEAR(mac_quarter, 1.0, 0.03);
  EXPECT_LT(std::abs(mac_quarter - 1.0), 0.6 * std::abs(mac_half - 1.0));
  EXPECT_LT(sl_quarter, mac_quarter);
}

}  // namespace
}  // namespace tessera::fluid
