#include "tessera/solve/linear_solver.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <cmath>

#include "tessera/common/error.hpp"

namespace tessera::solve {

const std::vector<std::string>& solver_names() {
  static const std::vector<std::string> names = {"ldlt", "cg", "cg_jacobi", "cg_ichol"};
  return names;
}

SolverKind solver_kind(const std::string& name) {
  if (name == "ldlt") return SolverKind::kLdlt;
  if (name == "cg") return SolverKind::kCg;
  if (name == "cg_jacobi") return SolverKind::kCgJacobi;
  if (name == "cg_ichol") return SolverKind::kCgIncompleteCholesky;
  throw Error("unknown linear solver '" + name + "' (ldlt, cg, cg_jacobi, cg_ichol)", {"", 0, "solver", -1});
}

std::string solver_name(SolverKind kind) { return solver_names()[static_cast<int>(kind)]; }

struct LinearSolver::Impl {
  using Ldlt = Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int>>;
  using CgPlain = Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper, Eigen::IdentityPreconditioner>;
  using CgJacobi = Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper, Eigen::DiagonalPreconditioner<double>>;
  using CgIchol = Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper,
                                           Eigen::IncompleteCholesky<double, Eigen::Lower, Eigen::AMDOrdering<int>>>;
  Ldlt ldlt;
  CgPlain cg;
  CgJacobi cg_jacobi;
  CgIchol cg_ichol;
  const SparseMatrix* A = nullptr;
};

LinearSolver::LinearSolver(SolverOptions options) : options_(options), impl_(std::make_unique<Impl>()) {
  if (!(options_.tolerance > 0) || options_.max_iterations < 1)
    throw Error("solver tolerance must be > 0 and max_iterations >= 1", {"", 0, "tolerance", -1});
}
LinearSolver::~LinearSolver() = default;
LinearSolver::LinearSolver(LinearSolver&&) noexcept = default;
LinearSolver& LinearSolver::operator=(LinearSolver&&) noexcept = default;

void LinearSolver::analyze(const SparseMatrix& A) {
  auto& m = *impl_;
  switch (options_.kind) {
    case SolverKind::kLdlt: m.ldlt.analyzePattern(A); break;
    case SolverKind::kCg: m.cg.analyzePattern(A); break;
    case SolverKind::kCgJacobi: m.cg_jacobi.analyzePattern(A); break;
    case SolverKind::kCgIncompleteCholesky: m.cg_ichol.analyzePattern(A); break;
  }
}

void LinearSolver::factorize(const SparseMatrix& A) {
  auto& m = *impl_;
  m.A = &A;
  auto fail = [](const std::string& why) { throw Error("system matrix is not positive definite: " + why, {"", 0, "solver", -1}); };
  switch (options_.kind) {
    case SolverKind::kLdlt:
      m.ldlt.factorize(A);
      if (m.ldlt.info() != Eigen::Success) fail("zero pivot in LDLT");
      if (!(m.ldlt.vectorD().minCoeff() > 0.0)) fail("non-positive LDLT pivot");
      break;
    case SolverKind::kCg:
      m.cg.factorize(A);
      break;
    case SolverKind::kCgJacobi:
      if (!(A.diagonal().minCoeff() > 0.0)) fail("non-positive diagonal entry");
      m.cg_jacobi.factorize(A);
      break;
    case SolverKind::kCgIncompleteCholesky:
      m.cg_ichol.factorize(A);
      if (m.cg_ichol.preconditioner().info() != Eigen::Success) fail("incomplete Cholesky broke down");
      break;
  }
  if (options_.kind != SolverKind::kLdlt) {
    m.cg.setTolerance(options_.tolerance);
    m.cg.setMaxIterations(options_.max_iterations);
    m.cg_jacobi.setTolerance(options_.tolerance);
    m.cg_jacobi.setMaxIterations(options_.max_iterations);
    m.cg_ichol.setTolerance(options_.tolerance);
    m.cg_ichol.setMaxIterations(options_.max_iterations);
  }
}

SolveReport LinearSolver::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) {
  auto& m = *impl_;
  SolveReport r;
  const double bnorm = b.norm();
  if (bnorm == 0.0) {
    x.setZero(b.size());
    return r;
  }
  if (x.size() != b.size()) x.setZero(b.size());
  switch (options_.kind) {
    case SolverKind::kLdlt:
      x = m.ldlt.solve(b);
      r.iterations = 1;
      r.residual = (*m.A * x - b).norm() / bnorm;
      break;
    case SolverKind::kCg:
      x = m.cg.solveWithGuess(b, x);
      r.iterations = static_cast<int>(m.cg.iterations());
      r.residual = m.cg.error();
      break;
    case SolverKind::kCgJacobi:
      x = m.cg_jacobi.solveWithGuess(b, x);
      r.iterations = static_cast<int>(m.cg_jacobi.iterations());
      r.residual = m.cg_jacobi.error();
      break;
    case SolverKind::kCgIncompleteCholesky:
      x = m.cg_ichol.solveWithGuess(b, x);
      r.iterations = static_cast<int>(m.cg_ichol.iterations());
      r.residual = m.cg_ichol.error();
      break;
  }
  if (!x.allFinite() || !std::isfinite(r.residual))
    throw Error("linear solve produced a non-finite result (" + solver_name(options_.kind) + ")", {"", 0, "solver", -1});
  return r;
}

}  // namespace tessera::solve
