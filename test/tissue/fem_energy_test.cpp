// Energy behaviour of the integrators (spec tissue/README §5.5, tongue §8.8) and the stability
// extremes of the issue: every run stays finite with bounded energy or stops with an Error.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fixtures.hpp"
#include "tessera/common/error.hpp"
#include "tessera/tissue/tongue.hpp"

namespace tessera::tissue {
namespace {

using testing::make_body;
using testing::material;

// A free 0.02 × 0.01 × 0.01 m block whose nodes start stretched 5 % along x, at rest.
Eigen::Matrix3Xd stretched(const Eigen::Matrix3Xd& X) {
  Eigen::Matrix3Xd x = X;
  x.row(0) *= 1.05;
  return x;
}

double total_energy(const FemBody& b) { return b.kinetic_energy_J() + b.elastic_energy_J(); }

TEST(FemEnergy, UndampedSymplecticEulerConservesEnergyOver1e4Steps) {
  const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.02, 0.01, 0.01), 4, 2, 2);
  for (MaterialLaw law : {MaterialLaw::kLinear, MaterialLaw::kCorotational, MaterialLaw::kNeoHookean}) {
    FemSpec s;
    s.material = material(law, 1e4, 0.3);
    FemOptions o;
    o.integrator = Integrator::kSymplecticEuler;
    FemBody body = make_body(box, s, o);
    body.set_state(stretched(box.positions_m), Eigen::Matrix3Xd::Zero(3, box.num_nodes()));
    const double E0 = total_energy(body);
    double worst = 0.0;
    for (int k = 0; k < 10000; ++k) {
      body.step(1e-5);
      if (k % 100 == 99) worst = std::max(worst, std::abs(total_energy(body) / E0 - 1));
    }
    std::printf("symplectic Euler, %s: max |E/E0 - 1| over 1e4 steps = %.3g\n", material_law_name(law).c_str(), worst);
    EXPECT_LT(worst, 0.01) << material_law_name(law);
    EXPECT_GT(body.kinetic_energy_J(), 1e-3 * E0);  // it really oscillates
  }
}

TEST(FemEnergy, ImplicitEulerEnergyDecaysMonotonically) {
  const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.02, 0.01, 0.01), 4, 2, 2);
  for (double alpha : {0.0, 5.0}) {
    for (MaterialLaw law : {MaterialLaw::kLinear, MaterialLaw::kCorotational}) {
      FemSpec s;
      s.material = material(law, 1e4, 0.3);
      s.rayleigh_alpha_1_s = alpha;
      s.rayleigh_beta_s = alpha > 0 ? 1e-3 : 0.0;
      FemBody body = make_body(box, s);
      body.set_state(stretched(box.positions_m), Eigen::Matrix3Xd::Zero(3, box.num_nodes()));
      double E = total_energy(body);
      const double E0 = E;
      for (int k = 0; k < 200; ++k) {
        body.step(1e-3);
        const double En = total_energy(body);
        ASSERT_LE(En, E * (1 + 1e-12) + 1e-12 * E0) << material_law_name(law) << " step " << k;
        E = En;
      }
      EXPECT_LT(E, 0.5 * E0);
    }
  }
}

// ν ∈ {0, 0.45, 0.49, 0.499} × E ∈ {1e2, 1e5, 1e9} × dt ∈ {1e-5, 1e-3, 5e-2}: corotational implicit
// Euler on a block standing on its fixed base under 1 g and 1e4 g; positions stay finite and the
// mechanical energy stays below the work gravity has done.
TEST(FemStability, WarpedImplicitEulerStaysBoundedAtTheExtremes) {
  const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.04, 0.04, 0.02), 3, 3, 2);
  std::vector<int> base;
  for (int i = 0; i < box.num_nodes(); ++i)
    if (box.positions_m(2, i) < 1e-12) base.push_back(i);
  for (double nu : {0.0, 0.45, 0.49, 0.499})
    for (double E : {1e2, 1e5, 1e9})
      for (double dt : {1e-5, 1e-3, 5e-2})
        for (double g : {9.81, 9.81e4}) {
          FemSpec s;
          s.material = material(MaterialLaw::kCorotational, E, nu);
          s.fixed_nodes = base;
          s.gravity_m_s2 = Eigen::Vector3d(0, 0, -g);
          s.rayleigh_alpha_1_s = 1.0;
          s.rayleigh_beta_s = 0.01;
          FemBody body = make_body(box, s);
          double peak = 0.0, peak_work = 0.0, early = 0.0;
          for (int k = 0; k < 30; ++k) {
            ASSERT_NO_THROW(body.step(dt)) << nu << " " << E << " " << dt << " " << g;
            peak = std::max(peak, total_energy(body));
            if (k == 9) early = peak;
            peak_work = std::max(peak_work, g * (body.model().mass_kg.array() *
                                                 (box.positions_m.row(2) - body.positions_m().row(2)).transpose().array()).sum());
          }
          ASSERT_TRUE(body.positions_m().allFinite());
          // Energy balance of a dissipative scheme: kinetic + elastic energy stay below the work
          // W = Σ m_i g (z_i(0) − z_i) gravity has done, where the static strain ρgH/E is moderate.
          // Beyond 100 % strain the once-linearised warped step (dR/dx neglected) is not strictly
          // dissipative; there the energy is only required to stay bounded: no growth after the
          // first 10 steps beyond 10× (a blow-up grows by orders of magnitude per step).
          const double strain = 1000 * g * 0.02 / E;
          if (strain < 0.5) {
            EXPECT_LE(peak, 1.001 * peak_work + 1e-15) << nu << " " << E << " " << dt << " " << g;
          } else {
            EXPECT_LE(peak, 10 * early) << nu << " " << E << " " << dt << " " << g;
          }
        }
}

TEST(FemStability, ForcedInvertedElementRecoversUnderWarpingAndIsAnErrorForNeoHookean) {
  const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.02, 0.02, 0.02), 2, 2, 2);
  // Push the top-centre node (1,1,2) through the body to the bottom.
  const int node = 1 + 3 * (1 + 3 * 2);
  Eigen::Matrix3Xd x = box.positions_m;
  x(2, node) = -0.005;
  std::vector<int> base;
  for (int i = 0; i < box.num_nodes(); ++i)
    if (box.positions_m(2, i) < 1e-12) base.push_back(i);
  FemSpec s;
  s.material = material(MaterialLaw::kCorotational, 1e4, 0.45);
  s.fixed_nodes = base;
  s.rayleigh_alpha_1_s = 5.0;
  FemBody wrp = make_body(box, s);
  wrp.set_state(x, Eigen::Matrix3Xd::Zero(3, box.num_nodes()));
  const int inverted0 = wrp.step(1e-3).inverted_elements;
  EXPECT_GT(inverted0, 0);
  int inverted = inverted0;
  for (int k = 0; k < 500; ++k) inverted = wrp.step(1e-3).inverted_elements;
  EXPECT_EQ(inverted, 0);
  EXPECT_LT((wrp.positions_m() - box.positions_m).cwiseAbs().maxCoeff(), 1e-4);

  s.material.law = MaterialLaw::kNeoHookean;
  FemBody hyp = make_body(box, s);
  hyp.set_state(x, Eigen::Matrix3Xd::Zero(3, box.num_nodes()));
  try {
    hyp.step(1e-3);
    FAIL() << "inverted Neo-Hookean element accepted";
  } catch (const Error& e) {
    EXPECT_GE(e.context().element, 0);
    EXPECT_NE(std::string(e.what()).find("inverted"), std::string::npos);
  }
}

TEST(FemStability, SymplecticEulerBeyondItsLimitStopsWithAnError) {
  const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.02, 0.01, 0.01), 4, 2, 2);
  FemSpec s;
  s.material = material(MaterialLaw::kCorotational, 1e9, 0.45);
  FemOptions o;
  o.integrator = Integrator::kSymplecticEuler;
  FemBody body = make_body(box, s, o);
  body.set_state(stretched(box.positions_m), Eigen::Matrix3Xd::Zero(3, box.num_nodes()));
  bool stopped = false;
  for (int k = 0; k < 5000 && !stopped; ++k) {
    try {
      body.step(5e-2);
    } catch (const Error& e) {
      stopped = true;
      EXPECT_NE(std::string(e.what()).find("non-finite"), std::string::npos);
    }
  }
  EXPECT_TRUE(stopped);
}

// Fibre loads far beyond what the elements can carry: the tongue's hyoglossus at 2 N with each fibre
// carrying about the activation (mean-mass weighting, the spec's sensitivity option) turns half the
// elements inside out, and five Newton iterations per 10 ms step on the warped tangent (which omits
// dR/dx) ran away to 1e18 m before the iteration backtracked on its residual. The run must stay
// within the tongue's own size (or stop with an Error).
TEST(FemStability, CollapsingTongueStaysBoundedOrStopsWithAnError) {
  const Tongue tongue = make_tongue(1);
  FemSpec s = tongue.spec;
  s.material = tongue_material(MaterialLaw::kCorotational);
  s.fibre_weighting = FibreWeighting::kMeanMass;
  FemOptions o;
  o.newton_iterations = 5;
  o.newton_tolerance = 1e-8;
  o.solver.kind = solve::SolverKind::kCgLagged;
  FemBody body = make_body(tongue.mesh, s, o);
  body.set_activation(body.model().muscle_index("hyoglossus"), 2.0);
  bool stopped = false;
  double moved = 0.0;
  for (int k = 0; k < 30 && !stopped; ++k) {  // it had run away by step 28
    try {
      body.step(0.01);
    } catch (const Error& e) {
      stopped = true;
      std::printf("stopped: %s\n", e.what());
    }
    moved = (body.positions_m() - tongue.mesh.positions_m).colwise().norm().maxCoeff();
    ASSERT_LT(moved, 0.07) << "step " << k;  // the tongue is 7 cm long
  }
  std::printf("collapsing tongue: %s, max displacement %.1f mm\n", stopped ? "stopped" : "30 steps", 1e3 * moved);
}

}  // namespace
}  // namespace tessera::tissue
