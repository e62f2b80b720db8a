// tessera::tissue::FemBody — a tetrahedral FEM tissue body: FemModel (immutable) + FemState (what a
// step changes), stepped by backward or symplectic Euler, with Rayleigh damping and muscle fibres.
//
// Equation of motion (tongue paper eq. 1): M ẍ + C ẋ − f_el(x) = f_ext + f_m + M g, C = αM + βK₀.
// Backward Euler, velocity form, Newton on y = ẋ^{i+1} starting at x^i:
//   (M + hC + h²(K − F_m)) Δy = −g(y),  g(y) = M(y − ẋ^i) + hCy − h(f_el + f_m + Mg + f_ext)(x^i + hy),
// whose first iteration is exactly the linearised step of the tongue paper's eq. (3). K₀ (in C) is
// the stiffness at x^i; K and F_m are re-evaluated each iteration. F_m (the fibre Jacobian, eq. 2
// differentiated) can be left out of the matrix to reproduce the paper's explicit-fibre stability limit.
// Dirichlet nodes follow their targets: ẏ_c = (target_c − x_c)/h enters as A_fc ẏ_c on the right side.
// A linearised external force f_ext(x^i + hy, y) = f_ext − hK_ext y − D_ext(y − ẋ^i) (contact,
// set_external_stiffness) adds h²K_ext + hD_ext to the matrix and is evaluated at y in g.
// Symplectic Euler: ẋ⁺ = ẋ + h M⁻¹(f(x) − Cẋ), x⁺ = x + hẋ⁺ (stable for h < 2/ω_max only).
#pragma once

#include <memory>
#include <string>

#include "tessera/solve/linear_solver.hpp"
#include "tessera/tissue/deformable_body.hpp"
#include "tessera/tissue/fem_model.hpp"

namespace tessera::tissue {

enum class Integrator { kImplicitEuler, kSymplecticEuler };

struct FemOptions {
  Integrator integrator = Integrator::kImplicitEuler;
  int newton_iterations = 1;       // 1 = the paper's linearised step
  double newton_tolerance = 1e-8;  // stop when ||g_free|| <= tol · ||g_free at the first iterate||
  bool implicit_fibres = true;     // F_m in the system matrix
  solve::SolverOptions solver;
};

struct FemState {
  Eigen::Matrix3Xd positions_m;
  Eigen::Matrix3Xd velocities_m_s;
  Eigen::Matrix3Xd external_force_N;
  // Its linearisation (set_external_stiffness): listed nodes and their K_i, D_i blocks.
  std::vector<int> external_nodes;
  std::vector<Eigen::Matrix3d> external_stiffness_N_m, external_damping_N_s_m;
  Eigen::Matrix3Xd fixed_target_m;  // where Dirichlet nodes go at the next step (rest by default)
  Eigen::VectorXd activation_N;     // per muscle, ≥ 0
  double time_s = 0.0;
  // Force the Dirichlet supports applied to each fixed DOF over the last implicit step [N] (zero on
  // free DOFs); the body's reaction on a rigid attachment (jaw, hyoid) is its negative.
  Eigen::Matrix3Xd reaction_force_N;
};

// Forces and stiffness of the elastic part (and fibres) at a configuration, for tests and solvers.
struct FemEvaluation {
  Eigen::Matrix3Xd elastic_force_N;  // f_el
  Eigen::Matrix3Xd fibre_force_N;    // f_m
  solve::SparseMatrix stiffness;     // K = −∂f_el/∂x, full 3n × 3n (empty unless requested)
  solve::SparseMatrix fibre_stiffness;  // −F_m = −∂f_m/∂x
  double elastic_energy_J = 0.0;
  int inverted_elements = 0;  // det F ≤ 0 at some quadrature point
  int invalid_element = -1;   // first element where a hyperelastic law is undefined (J ≤ 0), or -1
};

class FemBody : public DeformableBody {
 public:
  FemBody(FemModel model, FemOptions options);
  ~FemBody() override;

  std::string_view model_name() const override;
  StepReport step(double dt_s) override;
  void reset() override;
  const Eigen::Matrix3Xd& positions_m() const override { return state_.positions_m; }
  const Eigen::Matrix3Xd& velocities_m_s() const override { return state_.velocities_m_s; }
  const mesh::TetMesh& rest_mesh() const override { return model_.mesh; }
  void set_external_forces(const Eigen::Matrix3Xd& force_N) override;
  // Implicit Euler adds h²K_i + hD_i to the system matrix; symplectic Euler refuses a node with
  // h²λ_max(K_i)/m_i + 2hλ_max(D_i)/m_i ≥ 4 (the single damped oscillator's bound, so necessary only).
  void set_external_stiffness(const std::vector<int>& nodes, const std::vector<Eigen::Matrix3d>& stiffness_N_m,
                              const std::vector<Eigen::Matrix3d>& damping_N_s_m) override;
  // K(X) (the elastic part, no fibres) is factorised by CHOLMOD on first use; a node's three columns
  // of K(X)⁻¹ are solved once and cached (up to 64 nodes, then the cache starts over).
  Eigen::MatrixXd static_compliance_m_N(const std::vector<int>& nodes) override;
  const Eigen::Matrix3Xi& surface_triangles() const override { return model_.surface_triangles; }
  const std::vector<int>& surface_nodes() const override { return model_.surface_nodes; }
  double kinetic_energy_J() const override;
  double elastic_energy_J() const override;

  const FemModel& model() const { return model_; }
  const FemState& state() const { return state_; }
  const FemOptions& options() const { return options_; }

  // Overwrites positions and velocities (all nodes, 3 × num_nodes); throws on non-finite values.
  void set_state(const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xd& velocities_m_s);
  // Targets of the Dirichlet DOFs (entries of free DOFs are ignored): moving attachments.
  void set_fixed_targets(const Eigen::Matrix3Xd& target_m);
  // Muscle activation level a_m [N] (≥ 0: negative fibre tension would break the SPD guarantee).
  void set_activation(int muscle, double activation_N);

  // Static equilibrium f_el + f_m + Mg + f_ext = 0 by Newton with backtracking, Dirichlet nodes at
  // their targets; stops at ||residual_free|| <= tolerance · ||load||. Velocities are zeroed.
  StepReport solve_static(int max_iterations = 50, double tolerance = 1e-10);

  FemEvaluation evaluate(const Eigen::Matrix3Xd& positions_m, bool with_stiffness) const;
  double volume_m3() const;  // current volume of the corner tets

 private:
  struct Work;
  void evaluate_into(const Eigen::Matrix3Xd& positions_m, bool with_stiffness, FemEvaluation& out) const;
  void check_finite_state() const;
  FemModel model_;
  FemOptions options_;
  FemState state_;
  std::unique_ptr<Work> work_;
};

}  // namespace tessera::tissue
