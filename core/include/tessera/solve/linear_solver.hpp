// tessera::solve::LinearSolver — one SPD sparse solve A x = b, by Eigen's direct or iterative solvers.
//
// The pattern of A is analysed once (analyze) and reused: factorize() then only redoes the numeric
// work when A's values change (every implicit step). Kinds:
//   ldlt          Eigen::SimplicialLDLT (AMD ordering), checks that every pivot is positive (SPD);
//   cholmod       CHOLMOD's supernodal Cholesky L Lᵀ (SuiteSparse, via Eigen::CholmodSupernodalLLT):
//                 the same factor as ldlt, computed with dense BLAS kernels on supernodes;
//   cg            conjugate gradient, no preconditioner (the tongue paper's solver);
//   cg_jacobi     CG with the diagonal (Jacobi) preconditioner;
//   cg_ichol      CG with incomplete Cholesky (Eigen::IncompleteCholesky, AMD ordering);
//   cg_lagged     CG preconditioned by an exact CHOLMOD factor of an earlier A. Successive implicit
//                 matrices of a stiffness-warped body differ only by the element rotations, so an old
//                 factor stays a near-perfect preconditioner; when refresh_iterations iterations with
//                 it do not reach the tolerance, the solve refactorises the current A and finishes.
// CG uses both triangles of A (Lower|Upper) and warm-starts from the x passed in; it stops at
// ||r|| / ||b|| <= tolerance or after max_iterations.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "tessera/solve/block_pattern.hpp"

namespace tessera::solve {

enum class SolverKind { kLdlt, kCholmod, kCg, kCgJacobi, kCgIncompleteCholesky, kCgLagged };

// "ldlt", "cholmod", "cg", "cg_jacobi", "cg_ichol", "cg_lagged".
const std::vector<std::string>& solver_names();
SolverKind solver_kind(const std::string& name);  // throws Error for an unknown name
std::string solver_name(SolverKind kind);

struct SolverOptions {
  SolverKind kind = SolverKind::kLdlt;
  double tolerance = 1e-6;   // relative residual, iterative kinds
  int max_iterations = 1000; // iterative kinds
  int refresh_iterations = 8; // cg_lagged: iterations allowed with an old factor before refactorising
};

struct SolveReport {
  int iterations = 0;     // 1 for the direct solvers
  double residual = 0.0;  // ||A x - b|| / ||b|| (estimated by CG, exact for the direct solvers)
};

class LinearSolver {
 public:
  explicit LinearSolver(SolverOptions options = {});
  ~LinearSolver();
  LinearSolver(LinearSolver&&) noexcept;
  LinearSolver& operator=(LinearSolver&&) noexcept;

  const SolverOptions& options() const { return options_; }

  // Symbolic analysis of A's pattern; call again only if the pattern changes.
  void analyze(const SparseMatrix& A);
  // Numeric factorisation / preconditioner set-up for the current values of A (same pattern).
  // Throws Error if A is found not positive definite.
  void factorize(const SparseMatrix& A);
  // Solves with the last factorised A. `x` is the initial guess on entry (CG), the solution on exit.
  // Throws Error if the result is not finite.
  SolveReport solve(const Eigen::VectorXd& b, Eigen::VectorXd& x);
  // Numeric factorisations done so far (every factorize() for ldlt/cholmod; refreshes for cg_lagged).
  int factorizations() const;

 private:
  struct Impl;
  SolverOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tessera::solve
