// Element-level references: patch test (affine fields reproduced exactly), stiffness = central
// differences of the forces, rigid-motion invariance of the warped law, and the lumped masses.
#include <gtest/gtest.h>

#include <random>

#include "fixtures.hpp"
#include "tessera/common/error.hpp"
#include "tessera/tissue/tongue.hpp"

namespace tessera::tissue {
namespace {

using testing::boundary_nodes;
using testing::make_body;
using testing::material;

struct LawCase {
  MaterialLaw law;
  CorotationalTangent tangent;
  int order;
  const char* name;
};

const LawCase kLaws[] = {
    {MaterialLaw::kLinear, CorotationalTangent::kWarped, 1, "linear"},
    {MaterialLaw::kCorotational, CorotationalTangent::kWarped, 1, "corotational_warped"},
    {MaterialLaw::kCorotational, CorotationalTangent::kConsistent, 1, "corotational_consistent"},
    {MaterialLaw::kNeoHookean, CorotationalTangent::kWarped, 1, "neo_hookean"},
    {MaterialLaw::kYeoh, CorotationalTangent::kWarped, 1, "yeoh"},
    {MaterialLaw::kLinear, CorotationalTangent::kWarped, 2, "linear_t10"},
    {MaterialLaw::kCorotational, CorotationalTangent::kWarped, 2, "corotational_t10"},
    {MaterialLaw::kNeoHookean, CorotationalTangent::kWarped, 2, "neo_hookean_t10"},
};

FemSpec spec_for(const LawCase& c, double nu = 0.3) {
  FemSpec s;
  s.material = material(c.law, 1e4, nu);
  s.material.tangent = c.tangent;
  s.element_order = c.order;
  return s;
}

// Patch test: boundary nodes follow x = A X + t; the static solve must put every interior node on
// the same affine map (uniform F is an exact equilibrium of every law) to 1e-10 of the displacement.
TEST(FemPatch, AffineFieldIsReproducedByEveryLaw) {
  const Eigen::Vector3d lo(0, 0, 0), hi(0.02, 0.02, 0.02);
  const mesh::TetMesh box = mesh::make_box(lo, hi, 3, 3, 3);
  Eigen::Matrix3d A;
  A << 1.08, 0.05, -0.03, 0.02, 0.95, 0.04, -0.01, 0.06, 1.03;
  const Eigen::Vector3d t(0.001, -0.002, 0.0005);
  for (const LawCase& c : kLaws) {
    FemSpec spec = spec_for(c);
    spec.fixed_nodes = boundary_nodes(box, lo, hi);
    FemBody body = make_body(box, spec);
    const Eigen::Matrix3Xd X = body.model().rest_positions_m;
    const Eigen::Matrix3Xd target = (A * X).colwise() + t;
    body.set_fixed_targets(target);
    const StepReport r = body.solve_static(30, 1e-13);
    const double scale = (target - X).cwiseAbs().maxCoeff();
    const double err = (body.positions_m() - target).cwiseAbs().maxCoeff();
    EXPECT_LT(err, 1e-10 * scale) << c.name << " residual " << r.residual;
  }
}

// K = −∂f/∂x against central differences of f at a random deformed state (relative 1e-6). The warped
// tangent neglects dR/dx (tongue paper §2.3), so it is exact only at rigidly rotated states: checked there.
TEST(FemStiffness, MatchesCentralDifferencesOfForces) {
  const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.02, 0.01, 0.01), 2, 1, 1);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  for (const LawCase& c : kLaws) {
    FemBody body = make_body(box, spec_for(c, 0.4));
    const Eigen::Matrix3Xd X = body.model().rest_positions_m;
    Eigen::Matrix3Xd x = X;
    const bool exact_only_rigid = c.law == MaterialLaw::kCorotational && c.tangent == CorotationalTangent::kWarped;
    if (exact_only_rigid) {
      x = rot * X;
    } else {
      for (int i = 0; i < x.size(); ++i) x(i) += 0.0015 * u(rng);
    }
    const FemEvaluation ev = body.evaluate(x, true);
    const Eigen::MatrixXd K = Eigen::MatrixXd(ev.stiffness);
    const int n = static_cast<int>(x.size());
    Eigen::MatrixXd Kfd(n, n);
    const double eps = 1e-7;
    for (int d = 0; d < n; ++d) {
      Eigen::Matrix3Xd xp = x, xm = x;
      xp(d) += eps;
      xm(d) -= eps;
      const Eigen::Matrix3Xd df = body.evaluate(xp, false).elastic_force_N - body.evaluate(xm, false).elastic_force_N;
      Kfd.col(d) = -Eigen::Map<const Eigen::VectorXd>(df.data(), n) / (2 * eps);
    }
    EXPECT_LT((K - Kfd).norm(), 1e-6 * K.norm()) << c.name;
    EXPECT_LT((K - K.transpose()).norm(), 1e-12 * K.norm()) << c.name;
  }
}

// Forces are the gradient of the elastic energy: f·δ = −(Ψ(x+δ) − Ψ(x−δ)) / 2 for a small δ.
TEST(FemStiffness, ForcesAreMinusEnergyGradient) {
  const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.02, 0.01, 0.01), 2, 1, 1);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (const LawCase& c : kLaws) {
    FemBody body = make_body(box, spec_for(c));
    Eigen::Matrix3Xd x = body.model().rest_positions_m, dir = x;
    for (int i = 0; i < x.size(); ++i) {
      x(i) += 0.002 * u(rng);
      dir(i) = u(rng);
    }
    const double h = 1e-7;
    const double dE = (body.evaluate(x + h * dir, false).elastic_energy_J - body.evaluate(x - h * dir, false).elastic_energy_J) / (2 * h);
    const double fd = (body.evaluate(x, false).elastic_force_N.array() * dir.array()).sum();
    EXPECT_NEAR(-dE, fd, 1e-6 * std::abs(fd)) << c.name;
  }
}

TEST(FemRigidMotion, WarpedLawHasNoForceUnderRotationLinearLawDoes) {
  const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.04, 0.04, 0.02), 4, 4, 2);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  FemSpec s;
  s.material = material(MaterialLaw::kCorotational, 5e3, 0.45);
  FemBody wrp = make_body(box, s);
  s.material.law = MaterialLaw::kLinear;
  FemBody lsd = make_body(box, s);
  const Eigen::Matrix3Xd x = (R * box.positions_m).colwise() + Eigen::Vector3d(0.1, -0.2, 0.3);
  const double f_wrp = wrp.evaluate(x, false).elastic_force_N.cwiseAbs().maxCoeff();
  const double f_lsd = lsd.evaluate(x, false).elastic_force_N.cwiseAbs().maxCoeff();
  // Typical nodal force scale: E · h² = 5e3 · 1e-4 = 0.5 N.
  EXPECT_LT(f_wrp, 1e-12);
  EXPECT_GT(f_lsd, 1e-2);
}

// Why WRP is softer than the Yeoh reference at the tongue's fibre insertions (README, Table 1): the
// corotational volume term λ/2 tr²(S − I) is blind to second-order volume loss. The stretch
// S = diag(1 + c/2, 1 + c/2, 1 − c), c = 0.3, has tr(S − I) = 0 but J = (1 + c/2)²(1 − c) = 0.926: the
// warped law prices it at its deviatoric energy μ‖S − I‖² = 1.5 μ c² alone and feels no pressure,
// while Yeoh (tongue paper constants) adds κ/2 (J − 1)², κ/μ ≈ 49, and prices it 2.3× higher.
TEST(FemMaterial, CorotationalVolumeTermMissesSecondOrderVolumeLoss) {
  const double c = 0.3;
  const Eigen::Matrix3d F = Eigen::Vector3d(1 + c / 2, 1 + c / 2, 1 - c).asDiagonal();
  const double J = F.determinant();
  ASSERT_NEAR(J, 1 - 0.75 * c * c - 0.25 * c * c * c, 1e-15);
  const Material wrp = tongue_material(MaterialLaw::kCorotational), yeoh = tongue_material(MaterialLaw::kYeoh);
  const StressResult w = stress(wrp, F), y = stress(yeoh, F);
  const double mu = wrp.mu_Pa();
  EXPECT_NEAR(w.energy_density, 1.5 * mu * c * c, 1e-12 * mu);
  EXPECT_NEAR(w.P.trace(), 0.0, 1e-12 * mu);  // no pressure at 7.4 % volume loss
  // Yeoh's energy, analytic: C₁(Ī₁ − 3) + C₂(Ī₁ − 3)² + κ/2 (J − 1)², Ī₁ = J^(−2/3) tr(FᵀF).
  const double i1_bar = std::pow(J, -2.0 / 3.0) * (F.transpose() * F).trace();
  const double kappa = yeoh.lambda_Pa() + 2.0 * yeoh.mu_Pa() / 3.0;
  const double volumetric = 0.5 * kappa * (J - 1) * (J - 1);
  EXPECT_NEAR(y.energy_density, 1152 * (i1_bar - 3) + 540 * (i1_bar - 3) * (i1_bar - 3) + volumetric, 1e-9 * mu);
  EXPECT_GT(volumetric, 0.95 * w.energy_density);  // the volume term alone matches WRP's whole energy
  EXPECT_GT(y.energy_density, 2.2 * w.energy_density);
  EXPECT_LT(y.P.trace(), -0.05 * kappa * (1 - J));  // compressive: it pushes the element back towards J = 1
}

TEST(FemModel, LumpedMassSumsToDensityTimesVolumeForBothOrders) {
  const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.04, 0.02, 0.01), 3, 2, 2, mesh::HexSplit::kFive);
  for (int order : {1, 2}) {
    FemSpec s;
    s.material = material(MaterialLaw::kLinear);
    s.element_order = order;
    s.density_kg_m3 = 1040;
    FemBody body = make_body(box, s);
    EXPECT_NEAR(body.model().mass_kg.sum(), 1040 * 0.04 * 0.02 * 0.01, 1e-15);
    EXPECT_GT(body.model().mass_kg.minCoeff(), 0.0);
    if (order == 1) {
      EXPECT_NEAR(body.volume_m3(), 0.04 * 0.02 * 0.01, 1e-18);
    }
  }
}

TEST(FemModel, DegenerateAndInvertedElementsAreRejectedWithTheirIndex) {
  mesh::TetMesh m = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.01, 0.01, 0.01), 1, 1, 1);
  FemSpec s;
  s.material = material(MaterialLaw::kCorotational);
  mesh::TetMesh inverted = m;
  std::swap(inverted.tets(2, 3), inverted.tets(3, 3));
  try {
    FemModel::build(inverted, s);
    FAIL() << "inverted tet accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().element, 3);
  }
  // A sliver: one node moved almost onto the opposite face.
  mesh::TetMesh sliver;
  sliver.positions_m.resize(3, 4);
  sliver.positions_m << 0, 0.01, 0, 0.005, 0, 0, 0.01, 0.005, 0, 0, 0, 1e-8;
  sliver.tets.resize(4, 1);
  sliver.tets << 0, 1, 2, 3;
  EXPECT_THROW(FemModel::build(sliver, s), Error);
  s.material.poisson_ratio = 0.5;
  EXPECT_THROW(FemModel::build(m, s), Error);
}

}  // namespace
}  // namespace tessera::tissue
