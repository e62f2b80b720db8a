#include "tessera/solve/linear_solver.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <cmath>

#include "tessera/common/error.hpp"

namespace tessera::solve {

// In SolverKind order.
const std::vector<std::string>& solver_names() {
  static const std::vector<std::string> names = {"ldlt", "cholmod", "cg", "cg_jacobi", "cg_ichol", "cg_lagged"};
  return names;
}

SolverKind solver_kind(const std::string& name) {
  const auto& names = solver_names();
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<SolverKind>(i);
  std::string all;
  for (const auto& n : names) all += (all.empty() ? "" : ", ") + n;
  throw Error("unknown linear solver '" + name + "' (" + all + ")", {"", 0, "solver", -1});
}

std::string solver_name(SolverKind kind) { return solver_names()[static_cast<int>(kind)]; }

namespace {

using Cholmod = Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower>;

// CHOLMOD reports a failed factorisation through info(), which the callers turn into an Error; its
// own printing (a "not positive definite" line on stderr per regularisation retry) is switched off.
void quiet(Cholmod& c) { c.cholmod().print = 0; }

// An Eigen preconditioner (the analyzePattern/factorize/compute/solve/info concept of
// Eigen/IterativeLinearSolvers) that applies the exact Cholesky factor of an earlier matrix. Eigen
// has no preconditioner that may skip a refactorisation, hence this wrapper; the factor is CHOLMOD's.
class LaggedCholesky {
 public:
  LaggedCholesky() { quiet(factor_); }
  template <typename M>
  LaggedCholesky& analyzePattern(const M& A) {
    factor_.analyzePattern(A);
    refresh_ = true;
    return *this;
  }
  template <typename M>
  LaggedCholesky& factorize(const M& A) {
    if (refresh_) {
      factor_.factorize(A);
      refresh_ = false;
      ++factorizations_;
    }
    return *this;
  }
  template <typename M>
  LaggedCholesky& compute(const M& A) {
    return analyzePattern(A).factorize(A);
  }
  template <typename Rhs>
  Eigen::VectorXd solve(const Rhs& b) const {
    return factor_.solve(b);
  }
  Eigen::ComputationInfo info() const { return factor_.info(); }
  void request_refresh() { refresh_ = true; }
  int factorizations() const { return factorizations_; }

 private:
  Cholmod factor_;
  bool refresh_ = true;
  int factorizations_ = 0;
};

}  // namespace

struct LinearSolver::Impl {
  using Ldlt = Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int>>;
  using CgPlain = Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper, Eigen::IdentityPreconditioner>;
  using CgJacobi = Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper, Eigen::DiagonalPreconditioner<double>>;
  using CgIchol = Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper,
                                           Eigen::IncompleteCholesky<double, Eigen::Lower, Eigen::AMDOrdering<int>>>;
  using CgLagged = Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper, LaggedCholesky>;
  Ldlt ldlt;
  Cholmod cholmod;
  CgPlain cg;
  CgJacobi cg_jacobi;
  CgIchol cg_ichol;
  CgLagged cg_lagged;
  const SparseMatrix* A = nullptr;
  int factorizations = 0;  // direct kinds
};

LinearSolver::LinearSolver(SolverOptions options) : options_(options), impl_(std::make_unique<Impl>()) {
  quiet(impl_->cholmod);
  if (!(options_.tolerance > 0) || options_.max_iterations < 1)
    throw Error("solver tolerance must be > 0 and max_iterations >= 1", {"", 0, "tolerance", -1});
  if (options_.refresh_iterations < 1)
    throw Error("solver refresh_iterations must be >= 1", {"", 0, "refresh_iterations", -1});
}
LinearSolver::~LinearSolver() = default;
LinearSolver::LinearSolver(LinearSolver&&) noexcept = default;
LinearSolver& LinearSolver::operator=(LinearSolver&&) noexcept = default;

void LinearSolver::analyze(const SparseMatrix& A) {
  auto& m = *impl_;
  switch (options_.kind) {
    case SolverKind::kLdlt: m.ldlt.analyzePattern(A); break;
    case SolverKind::kCholmod: m.cholmod.analyzePattern(A); break;
    case SolverKind::kCg: m.cg.analyzePattern(A); break;
    case SolverKind::kCgJacobi: m.cg_jacobi.analyzePattern(A); break;
    case SolverKind::kCgIncompleteCholesky: m.cg_ichol.analyzePattern(A); break;
    case SolverKind::kCgLagged: m.cg_lagged.analyzePattern(A); break;
  }
}

int LinearSolver::factorizations() const {
  return options_.kind == SolverKind::kCgLagged ? impl_->cg_lagged.preconditioner().factorizations()
                                                : impl_->factorizations;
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
      ++m.factorizations;
      break;
    case SolverKind::kCholmod:
      m.cholmod.factorize(A);
      if (m.cholmod.info() != Eigen::Success) fail("CHOLMOD Cholesky failed");
      ++m.factorizations;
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
    case SolverKind::kCgLagged:
      m.cg_lagged.factorize(A);
      if (m.cg_lagged.preconditioner().info() != Eigen::Success) {
        m.cg_lagged.preconditioner().request_refresh();
        fail("CHOLMOD Cholesky of the preconditioner failed");
      }
      break;
  }
  if (options_.kind != SolverKind::kLdlt && options_.kind != SolverKind::kCholmod) {
    m.cg.setTolerance(options_.tolerance);
    m.cg.setMaxIterations(options_.max_iterations);
    m.cg_jacobi.setTolerance(options_.tolerance);
    m.cg_jacobi.setMaxIterations(options_.max_iterations);
    m.cg_ichol.setTolerance(options_.tolerance);
    m.cg_ichol.setMaxIterations(options_.max_iterations);
    m.cg_lagged.setTolerance(options_.tolerance);  // its iteration limits are set per phase in solve()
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
    case SolverKind::kCholmod:
      x = m.cholmod.solve(b);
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
    case SolverKind::kCgLagged: {
      // At most refresh_iterations with the old factor; if they do not reach the tolerance, refactorise
      // with the current A and finish from there (then only a few iterations are left).
      const Eigen::VectorXd x_start = x;
      m.cg_lagged.setMaxIterations(options_.refresh_iterations);
      x = m.cg_lagged.solveWithGuess(b, x);
      r.iterations = static_cast<int>(m.cg_lagged.iterations());
      if (m.cg_lagged.info() != Eigen::Success) {
        m.cg_lagged.preconditioner().request_refresh();
        m.cg_lagged.factorize(*m.A);
        if (m.cg_lagged.preconditioner().info() != Eigen::Success) {
          m.cg_lagged.preconditioner().request_refresh();
          throw Error("system matrix is not positive definite: CHOLMOD Cholesky of the preconditioner failed", {"", 0, "solver", -1});
        }
        m.cg_lagged.setMaxIterations(options_.max_iterations);
        if (!x.allFinite()) x = x_start;
        x = m.cg_lagged.solveWithGuess(b, x);
        r.iterations += static_cast<int>(m.cg_lagged.iterations());
      }
      r.residual = m.cg_lagged.error();
      break;
    }
  }
  if (!x.allFinite() || !std::isfinite(r.residual))
    throw Error("linear solve produced a non-finite result (" + solver_name(options_.kind) + ")", {"", 0, "solver", -1});
  return r;
}

}  // namespace tessera::solve
