// Dynamic references: rest stays at rest, damped implicit Euler settles on the static solution,
// CG variants agree with the direct solver, moving attachments translate the body rigidly.
#include <gtest/gtest.h>

#include "fixtures.hpp"
#include "tessera/common/error.hpp"

namespace tessera::tissue {
namespace {

using testing::make_body;
using testing::material;

FemSpec block_spec(MaterialLaw law) {
  FemSpec s;
  s.material = material(law, 5e3, 0.45);
  s.density_kg_m3 = 1000;
  s.rayleigh_alpha_1_s = 5.0;
  s.rayleigh_beta_s = 0.01;
  s.gravity_m_s2 = Eigen::Vector3d(0, 0, -9.81);
  return s;
}

mesh::TetMesh demo_box() { return mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.04, 0.04, 0.02), 4, 4, 2); }

std::vector<int> bottom(const mesh::TetMesh& m) {
  std::vector<int> out;
  for (int i = 0; i < m.num_nodes(); ++i)
    if (m.positions_m(2, i) < 1e-9) out.push_back(i);
  return out;
}

TEST(FemDynamics, ZeroInputStaysExactlyAtRest) {
  const mesh::TetMesh box = demo_box();
  FemSpec s = block_spec(MaterialLaw::kCorotational);
  s.gravity_m_s2.setZero();
  s.fixed_nodes = bottom(box);
  FemBody body = make_body(box, s);
  for (int k = 0; k < 100; ++k) body.step(0.01);
  EXPECT_EQ((body.positions_m() - box.positions_m).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(body.kinetic_energy_J(), 0.0);
}

TEST(FemDynamics, DampedImplicitEulerSettlesOnTheStaticSolution) {
  const mesh::TetMesh box = demo_box();
  for (MaterialLaw law : {MaterialLaw::kLinear, MaterialLaw::kCorotational, MaterialLaw::kNeoHookean}) {
    FemSpec s = block_spec(law);
    s.fixed_nodes = bottom(box);
    FemOptions o;
    o.newton_iterations = law == MaterialLaw::kNeoHookean ? 5 : 1;
    FemBody dyn = make_body(box, s, o), stat = make_body(box, s);
    stat.solve_static();
    for (int k = 0; k < 300; ++k) dyn.step(0.01);
    const double sag = (stat.positions_m() - box.positions_m).cwiseAbs().maxCoeff();
    EXPECT_GT(sag, 1e-4);
    EXPECT_LT((dyn.positions_m() - stat.positions_m()).cwiseAbs().maxCoeff(), 1e-3 * sag) << material_law_name(law);
  }
}

TEST(FemDynamics, SupportReactionsCarryTheWeightAtRest) {
  const mesh::TetMesh box = demo_box();
  FemSpec s = block_spec(MaterialLaw::kCorotational);
  s.fixed_nodes = bottom(box);
  FemBody body = make_body(box, s);
  for (int k = 0; k < 400; ++k) body.step(0.01);
  const Eigen::Vector3d support = body.state().reaction_force_N.rowwise().sum();
  const Eigen::Vector3d weight = body.model().gravity_force_N.rowwise().sum();
  EXPECT_LT((support + weight).norm(), 1e-6 * weight.norm());
}

TEST(FemDynamics, IterativeSolversMatchTheDirectSolver) {
  const mesh::TetMesh box = demo_box();
  FemSpec s = block_spec(MaterialLaw::kCorotational);
  s.fixed_nodes = bottom(box);
  FemBody ref = make_body(box, s);
  for (int k = 0; k < 50; ++k) ref.step(0.005);
  for (solve::SolverKind kind : {solve::SolverKind::kCg, solve::SolverKind::kCgJacobi, solve::SolverKind::kCgIncompleteCholesky}) {
    FemOptions o;
    o.solver.kind = kind;
    o.solver.tolerance = 1e-10;
    FemBody body = make_body(box, s, o);
    for (int k = 0; k < 50; ++k) body.step(0.005);
    // Spec tongue §8.11: < 0.01 mm from the direct solve.
    EXPECT_LT((body.positions_m() - ref.positions_m()).cwiseAbs().maxCoeff(), 1e-5) << solve::solver_name(kind);
  }
}

TEST(FemDynamics, MovingAttachmentsCarryTheBodyRigidly) {
  const mesh::TetMesh box = demo_box();
  FemSpec s = block_spec(MaterialLaw::kCorotational);
  s.gravity_m_s2.setZero();
  s.fixed_nodes = bottom(box);
  FemBody body = make_body(box, s);
  const Eigen::Vector3d shift(0.01, -0.005, 0.002);
  for (int k = 1; k <= 400; ++k) {
    body.set_fixed_targets(box.positions_m.colwise() + std::min(1.0, k / 100.0) * shift);
    body.step(0.005);
  }
  const Eigen::Matrix3Xd expected = box.positions_m.colwise() + shift;
  EXPECT_LT((body.positions_m() - expected).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(body.elastic_energy_J(), 1e-12);
}

TEST(FemDynamics, BadInputsAreErrors) {
  const mesh::TetMesh box = demo_box();
  FemBody body = make_body(box, block_spec(MaterialLaw::kCorotational));
  EXPECT_THROW(body.step(0.0), Error);
  EXPECT_THROW(body.step(std::nan("")), Error);
  Eigen::Matrix3Xd f = Eigen::Matrix3Xd::Zero(3, box.num_nodes());
  f(1, 7) = std::nan("");
  try {
    body.set_external_forces(f);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().element, 7);
  }
  EXPECT_THROW(body.set_external_forces(Eigen::Matrix3Xd::Zero(3, 2)), Error);
}

}  // namespace
}  // namespace tessera::tissue
