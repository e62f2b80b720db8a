// BlockPattern assembly against dense assembly, and every LinearSolver kind against a dense LLT.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "tessera/common/error.hpp"
#include "tessera/solve/block_pattern.hpp"
#include "tessera/solve/linear_solver.hpp"

namespace ts = tessera::solve;

namespace {

// A chain of overlapping 4-node elements over 12 nodes.
Eigen::MatrixXi chain_elements() {
  Eigen::MatrixXi el(4, 9);
  for (int e = 0; e < 9; ++e) el.col(e) << e, e + 1, e + 2, e + 3;
  return el;
}

// Random SPD element matrices assembled through the pattern, and densely.
void assemble(const ts::BlockPattern& p, const Eigen::MatrixXi& el, ts::SparseMatrix& A, Eigen::MatrixXd& D) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  A = p.zero_matrix();
  D = Eigen::MatrixXd::Zero(3 * p.num_nodes(), 3 * p.num_nodes());
  for (int e = 0; e < el.cols(); ++e) {
    Eigen::MatrixXd B(12, 12);
    for (int i = 0; i < 144; ++i) B(i) = u(rng);
    const Eigen::MatrixXd Ke = B * B.transpose();
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) {
        p.add_block(A.valuePtr(), p.block_base(e, a, b), el(b, e), Ke.block<3, 3>(3 * a, 3 * b));
        D.block<3, 3>(3 * el(a, e), 3 * el(b, e)) += Ke.block<3, 3>(3 * a, 3 * b);
      }
  }
}

// The chain's random SPD system, sparse and dense, with a fixed right-hand side.
struct ChainSystem {
  ts::SparseMatrix A;
  Eigen::MatrixXd D;
  Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(36, -1.0, 2.0);
};

ChainSystem chain_system() {
  const Eigen::MatrixXi el = chain_elements();
  ChainSystem c;
  assemble(ts::BlockPattern(12, el), el, c.A, c.D);
  return c;
}

}  // namespace

TEST(BlockPattern, AssemblyMatchesDenseAndColoursAreNodeDisjoint) {
  const Eigen::MatrixXi el = chain_elements();
  const ts::BlockPattern p(12, el);
  ts::SparseMatrix A;
  Eigen::MatrixXd D;
  assemble(p, el, A, D);
  EXPECT_LT((Eigen::MatrixXd(A) - D).norm(), 1e-12 * D.norm());
  // Node 0 and node 5 share no element.
  EXPECT_EQ(p.pair_base(0, 5), -1);
  EXPECT_GE(p.pair_base(2, 5), 0);
  int total = 0;
  for (const auto& colour : p.colours()) {
    std::vector<int> seen(12, 0);
    for (int e : colour)
      for (int a = 0; a < 4; ++a) EXPECT_EQ(seen[el(a, e)]++, 0);
    total += static_cast<int>(colour.size());
  }
  EXPECT_EQ(total, 9);
  EXPECT_EQ(p.colours().size(), 4u);  // a chain of 4-cliques needs exactly 4 colours
}

TEST(BlockPattern, ReducedGatherIsTheFreeFreeSubmatrix) {
  const Eigen::MatrixXi el = chain_elements();
  const ts::BlockPattern p(12, el);
  ts::SparseMatrix A;
  Eigen::MatrixXd D;
  assemble(p, el, A, D);
  std::vector<bool> fixed(36, false);
  for (int d : {0, 1, 2, 21, 22, 23, 33, 35}) fixed[d] = true;  // nodes 0 and 7, x and z of node 11
  const ts::ReducedPattern r(p, fixed);
  ts::SparseMatrix Ar = r.zero;
  r.gather(A, Ar);
  ASSERT_EQ(r.free_dofs.size(), 28u);
  const Eigen::MatrixXd Dr = Eigen::MatrixXd(Ar);
  for (int a = 0; a < 28; ++a)
    for (int b = 0; b < 28; ++b) EXPECT_EQ(Dr(a, b), D(r.free_dofs[a], r.free_dofs[b]));
}

TEST(LinearSolver, EveryKindMatchesDenseCholesky) {
  const auto [A, D, b] = chain_system();
  const Eigen::VectorXd ref = D.llt().solve(b);
  for (const auto& name : ts::solver_names()) {
    ts::SolverOptions o;
    o.kind = ts::solver_kind(name);
    o.tolerance = 1e-12;
    o.max_iterations = 2000;
    ts::LinearSolver s(o);
    s.analyze(A);
    s.factorize(A);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(36);
    const ts::SolveReport r = s.solve(b, x);
    EXPECT_LT((x - ref).norm(), 1e-8 * ref.norm()) << name;
    EXPECT_LE(r.residual, 1e-10) << name;
    if (name == "ldlt" || name == "cholmod") {
      EXPECT_EQ(r.iterations, 1);
    }
  }
}

// cg_lagged keeps the factor of an earlier matrix while it preconditions well (a slightly changed
// matrix: a few iterations, no refactorisation) and refactorises within the solve when
// refresh_iterations iterations with the old factor fall short; every solve is exact to the tolerance.
TEST(LinearSolver, LaggedFactorIsKeptWhileItPaysAndRefreshedWhenItStops) {
  const ChainSystem c = chain_system();
  const ts::SparseMatrix& A = c.A;
  const Eigen::MatrixXd& D = c.D;
  const Eigen::VectorXd& b = c.b;  // captured by the lambda below (a structured binding is not, in C++17)
  ts::SolverOptions o;
  o.kind = ts::SolverKind::kCgLagged;
  o.tolerance = 1e-10;
  o.refresh_iterations = 4;
  ts::LinearSolver s(o);
  s.analyze(A);
  auto solve_with = [&](const ts::SparseMatrix& M, const Eigen::MatrixXd& Md) {
    s.factorize(M);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(36);
    const ts::SolveReport r = s.solve(b, x);
    const Eigen::VectorXd ref = Md.llt().solve(b);
    EXPECT_LT((x - ref).norm(), 1e-8 * ref.norm());
    return r.iterations;
  };
  EXPECT_LE(solve_with(A, D), 1);  // the exact factor of A itself
  EXPECT_EQ(s.factorizations(), 1);
  // 0.1 % change of every value: the old factor is a near-exact preconditioner.
  ts::SparseMatrix A1 = A * 1.001;
  const Eigen::MatrixXd D1 = D * 1.001;
  EXPECT_LE(solve_with(A1, D1), 4);
  EXPECT_EQ(s.factorizations(), 1);
  // Stiffen half of the diagonal 100-fold: the old factor needs many iterations, so it is refreshed.
  ts::SparseMatrix A2 = A;
  Eigen::MatrixXd D2 = D;
  for (int i = 0; i < 36; i += 2) {
    A2.coeffRef(i, i) *= 100.0;
    D2(i, i) *= 100.0;
  }
  const int iterations = solve_with(A2, D2);
  // The 4 with the old factor fell short and the new (exact) factor finished at once (Eigen counts
  // a first-iteration convergence as 0): refactorised within this solve.
  EXPECT_GE(iterations, 4);
  EXPECT_LE(iterations, 4 + 1);
  EXPECT_EQ(s.factorizations(), 2);
  EXPECT_LE(solve_with(A2, D2), 1);  // the new factor is kept
  EXPECT_EQ(s.factorizations(), 2);
}

TEST(LinearSolver, IndefiniteMatrixIsAnError) {
  ts::SparseMatrix A = chain_system().A;
  A.coeffRef(5, 5) = -1e6;
  for (const auto kind : {ts::SolverKind::kLdlt, ts::SolverKind::kCholmod, ts::SolverKind::kCgLagged}) {
    ts::SolverOptions o;
    o.kind = kind;
    ts::LinearSolver s(o);
    s.analyze(A);
    EXPECT_THROW(s.factorize(A), tessera::Error) << ts::solver_name(kind);
  }
  EXPECT_THROW(ts::solver_kind("pardiso"), tessera::Error);
}
