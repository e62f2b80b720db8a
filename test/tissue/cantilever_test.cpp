// Cantilever beam of the issue: E = 1e5 Pa, ν = 0.45, ρ = 1000 kg/m³, 0.1 × 0.02 × 0.02 m, clamped
// at x = 0, loaded by its own weight.
//  - Small load (g/100): tip deflection vs Timoshenko, δ = qL⁴/(8EI) + qL²/(2κGA), κ = 10(1+ν)/(12+11ν)
//    (Cowper, J. Appl. Mech. 33, 1966), under refinement: quadratic tets converge, linear tets lock.
//    The root is a sliding clamp (u_x = 0 on the face, u_y = 0 on its y = 0 line, u_z = 0 on its
//    z = 0 line), the beam-theory support: a full clamp also blocks the Poisson contraction at the
//    root, which at ν = 0.45 makes the 3D continuum itself ~5 % stiffer than any beam theory.
//  - Large load (g): the warped law stays within 5 % of the Neo-Hookean reference on the same mesh
//    and keeps the volume, while small-strain linear FEM inflates it (rotational artefact).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fixtures.hpp"

namespace tessera::tissue {
namespace {

constexpr double kE = 1e5, kNu = 0.45, kRho = 1000, kL = 0.1, kH = 0.02, kG = 9.81;

double timoshenko_tip_m(double g) {
  const double q = kRho * g * kH * kH, I = kH * kH * kH * kH / 12.0, A = kH * kH;
  const double G = kE / (2 * (1 + kNu)), kappa = 10 * (1 + kNu) / (12 + 11 * kNu);
  return q * std::pow(kL, 4) / (8 * kE * I) + q * kL * kL / (2 * kappa * G * A);
}

struct Beam {
  mesh::TetMesh mesh;
  int tip = -1;  // corner node at (L, H/2, H/2) if the grid has it, else the centre of the tip face
};

Beam beam(int nx, int n) {
  Beam b{mesh::make_box(Eigen::Vector3d(0, -kH / 2, -kH / 2), Eigen::Vector3d(kL, kH, kH), nx, n, n), -1};
  double best = 1e9;
  for (int i = 0; i < b.mesh.num_nodes(); ++i) {
    const double d = (b.mesh.positions_m.col(i) - Eigen::Vector3d(kL, 0, 0)).norm();
    if (d < best) best = d, b.tip = i;
  }
  return b;
}

FemBody clamped(const Beam& b, MaterialLaw law, int order, double g, bool sliding = false) {
  FemSpec s;
  s.material = testing::material(law, kE, kNu);
  s.element_order = order;
  s.density_kg_m3 = kRho;
  s.gravity_m_s2 = Eigen::Vector3d(0, 0, -g);
  for (int i = 0; i < b.mesh.num_nodes(); ++i) {
    const Eigen::Vector3d x = b.mesh.positions_m.col(i);
    if (x.x() > 1e-12) continue;
    if (!sliding) {
      s.fixed_nodes.push_back(i);
      continue;
    }
    s.fixed_components.push_back({i, 0});
    if (std::abs(x.y()) < 1e-12) s.fixed_components.push_back({i, 1});
    if (std::abs(x.z()) < 1e-12) s.fixed_components.push_back({i, 2});
  }
  return testing::make_body(b.mesh, s);
}

double tip_deflection(const FemBody& body, const Beam& b) {
  return b.mesh.positions_m(2, b.tip) - body.positions_m()(2, b.tip);
}

TEST(Cantilever, SmallLoadQuadraticTetsConvergeToTimoshenkoLinearTetsLock) {
  const double g = kG / 100, ref = timoshenko_tip_m(g);
  const int levels[3][2] = {{5, 2}, {10, 4}, {15, 6}};
  double t10[2], t4[3], h[3];
  for (int k = 0; k < 3; ++k) {
    const Beam b = beam(levels[k][0], levels[k][1]);
    FemBody linear = clamped(b, MaterialLaw::kLinear, 1, g, true);
    linear.solve_static(2);
    t4[k] = tip_deflection(linear, b) / ref;
    h[k] = kL / levels[k][0];
    if (k < 2) {  // quadratic tets: the two coarse levels already suffice (the finest costs seconds)
      FemBody quadratic = clamped(b, MaterialLaw::kLinear, 2, g, true);
      quadratic.solve_static(2);
      t10[k] = tip_deflection(quadratic, b) / ref;
    }
    std::printf("cantilever %2dx%dx%d: T4 tip/Timoshenko %.4f", levels[k][0], levels[k][1], levels[k][1], t4[k]);
    if (k < 2) std::printf("   T10 tip/Timoshenko %.4f", t10[k]);
    std::printf("\n");
  }
  // Observed order p of the T4 error |1 − d/δ| ∝ h^p between the two finest levels.
  std::printf("T4 observed order of the deflection error: %.2f (locking: far below the nominal 2)\n",
              std::log((1 - t4[1]) / (1 - t4[2])) / std::log(h[1] / h[2]));
  std::printf("T10 error: %.2f%% -> %.2f%% (converged 3D value is ~0.8%% above Timoshenko)\n", 100 * (t10[0] - 1),
              100 * (t10[1] - 1));
  for (int k = 0; k < 2; ++k) EXPECT_NEAR(t10[k], 1.0, 0.02) << k;
  // Linear tets at ν = 0.45 lock: the finest mesh still misses a quarter of the deflection.
  EXPECT_LT(t4[2], 0.8);
  EXPECT_LT(t4[0], t4[1]);
  EXPECT_LT(t4[1], t4[2]);
}

TEST(Cantilever, LargeLoadWarpedMatchesHyperelasticLinearInflates) {
  const Beam b = beam(16, 4);
  FemBody hyp = clamped(b, MaterialLaw::kNeoHookean, 1, kG), wrp = clamped(b, MaterialLaw::kCorotational, 1, kG),
          lsd = clamped(b, MaterialLaw::kLinear, 1, kG);
  const StepReport rh = hyp.solve_static(100, 1e-10);
  const StepReport rw = wrp.solve_static(300, 1e-10);
  lsd.solve_static(2);
  const double V0 = kL * kH * kH;
  const double d_hyp = tip_deflection(hyp, b), d_wrp = tip_deflection(wrp, b), d_lsd = tip_deflection(lsd, b);
  const double dv_wrp = wrp.volume_m3() / V0 - 1, dv_lsd = lsd.volume_m3() / V0 - 1, dv_hyp = hyp.volume_m3() / V0 - 1;
  std::printf("large load: tip HYP %.4f m (%d it)  WRP %.4f m (%d it)  LSD %.4f m; volume change HYP %.3f%%  WRP %.3f%%  LSD %.3f%%\n",
              d_hyp, rh.iterations, d_wrp, rw.iterations, d_lsd, 100 * dv_hyp, 100 * dv_wrp, 100 * dv_lsd);
  EXPECT_LT(rh.residual, 1e-10);
  EXPECT_LT(rw.residual, 1e-10);
  EXPECT_GT(d_hyp, 0.1 * kL);  // a large deflection indeed
  EXPECT_NEAR(d_wrp, d_hyp, 0.05 * d_hyp);
  EXPECT_LT(std::abs(dv_wrp), 0.01);
  EXPECT_GT(dv_lsd, 5 * std::abs(dv_wrp));
}

}  // namespace
}  // namespace tessera::tissue
