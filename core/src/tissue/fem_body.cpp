#include "tessera/tissue/fem_body.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <limits>
#include <optional>
#include <unordered_map>

#include "tessera/common/error.hpp"

namespace tessera::tissue {
namespace {

[[noreturn]] void fail(const std::string& msg, const std::string& field, long element = -1) {
  throw Error(msg, {"", 0, field, element});
}

using Vec = Eigen::VectorXd;

Eigen::Map<Vec> flat(Eigen::Matrix3Xd& m) { return Eigen::Map<Vec>(m.data(), m.size()); }

// One element of the general path: forces (and stiffness) from the material law at each quadrature
// point, f_a = −w P ∇N_a, K_(a,i)(b,k) = w Σ_jl ∇N_a,j T_(ij)(kl) ∇N_b,l.
template <int NN>
void general_element(const FemModel& m, int e, const Eigen::Matrix3Xd& x, bool want_K,
                     Eigen::Matrix<double, 3, NN>& fe, Eigen::Matrix<double, 3 * NN, 3 * NN>& Ke, double& energy,
                     bool& inverted, bool& valid) {
  Eigen::Matrix<double, 3, NN> xe;
  for (int a = 0; a < NN; ++a) xe.col(a) = x.col(m.elements(a, e));
  fe.setZero();
  if (want_K) Ke.setZero();
  energy = 0.0;
  inverted = false;
  valid = true;
  const int nq = m.quadrature_points;
  for (int q = 0; q < nq; ++q) {
    const Eigen::Index qi = static_cast<Eigen::Index>(e) * nq + q;
    const auto dN = m.shape_gradients.block<3, NN>(0, qi * NN);
    const double w = m.quadrature_weight_m3(qi);
    const Eigen::Matrix3d F = xe * dN.transpose();
    if (F.determinant() <= 0.0) inverted = true;
    const StressResult s = stress(m.spec.material, F);
    if (!s.valid) {
      valid = false;
      return;
    }
    energy += w * s.energy_density;
    fe.noalias() -= w * s.P * dN;
    if (!want_K) continue;
    const Tangent9 T = tangent(m.spec.material, F, s.R);
    Eigen::Matrix<double, 9, 3 * NN> TG;
    for (int b = 0; b < NN; ++b)
      for (int k = 0; k < 3; ++k)
        TG.col(3 * b + k) = T.col(k) * dN(0, b) + T.col(k + 3) * dN(1, b) + T.col(k + 6) * dN(2, b);
    for (int a = 0; a < NN; ++a)
      for (int i = 0; i < 3; ++i)
        Ke.row(3 * a + i).noalias() +=
            w * (dN(0, a) * TG.row(i) + dN(1, a) * TG.row(i + 3) + dN(2, a) * TG.row(i + 6));
  }
}

// Evaluates element e of the general path and scatters its forces (and, with Kv, its stiffness
// blocks) into the global arrays. Returns false, leaving them untouched, if the element is invalid.
template <int NN>
bool scatter_general_element(const FemModel& m, int e, const Eigen::Matrix3Xd& x, const solve::BlockPattern& pat,
                             double* Kv, Eigen::Matrix3Xd& force_N, double& energy, bool& inverted) {
  Eigen::Matrix<double, 3, NN> fe;
  Eigen::Matrix<double, 3 * NN, 3 * NN> Ke;
  bool valid;
  general_element<NN>(m, e, x, Kv != nullptr, fe, Ke, energy, inverted, valid);
  if (!valid) return false;
  for (int a = 0; a < NN; ++a) force_N.col(m.elements(a, e)) += fe.col(a);
  if (Kv)
    for (int a = 0; a < NN; ++a)
      for (int b = 0; b < NN; ++b) pat.add_block(Kv, pat.block_base(e, a, b), m.elements(b, e), Ke.template block<3, 3>(3 * a, 3 * b));
  return true;
}

// Factorises A; if it is not positive definite (a hyperelastic tangent can be indefinite far from
// rest), retries with A + τ·mean(diag A)·I for τ = 1e-8, 1e-6, …, 1 (Levenberg–Marquardt-style
// regularisation, Nocedal & Wright, Numerical Optimization, §3.4); the Newton iteration then still
// converges to the same solution. Throws the solver's Error if even τ = 1 fails.
void factorize_regularised(solve::LinearSolver& solver, solve::SparseMatrix& A) {
  try {
    solver.factorize(A);
    return;
  } catch (const Error&) {
  }
  const double scale = A.diagonal().cwiseAbs().mean();
  double applied = 0.0;
  for (double tau = 1e-8;; tau *= 100.0) {
    for (int d = 0; d < A.rows(); ++d) A.coeffRef(d, d) += (tau - applied) * scale;
    applied = tau;
    try {
      solver.factorize(A);
      return;
    } catch (const Error&) {
      if (tau >= 1.0) throw;
    }
  }
}

}  // namespace

// Buffers reused across steps (no allocation in the loop).
struct FemBody::Work {
  solve::LinearSolver solver;
  FemEvaluation ev;
  solve::SparseMatrix K, K0, Kf, S, A;  // full stiffness, start-of-step stiffness, fibres, full system, reduced
  Vec rhs, guess;
  // static_compliance_m_N: the factor of the reduced K(X) and K(X)⁻¹'s columns (3n × 3) per node.
  std::optional<solve::LinearSolver> rest_solver;
  solve::SparseMatrix rest_K;
  std::unordered_map<int, Eigen::Matrix<double, Eigen::Dynamic, 3>> rest_columns;
  explicit Work(const solve::SolverOptions& o) : solver(o) {}
};

FemBody::FemBody(FemModel model, FemOptions options)
    : model_(std::move(model)), options_(options), work_(std::make_unique<Work>(options.solver)) {
  if (options_.newton_iterations < 1 || options_.newton_iterations > 1000)
    fail("newton_iterations must be in [1, 1000]", "newton_iterations");
  if (!(options_.newton_tolerance > 0)) fail("newton_tolerance must be > 0", "newton_tolerance");
  Work& w = *work_;
  w.K = w.K0 = w.Kf = w.S = model_.pattern.zero_matrix();
  w.A = model_.reduced.zero;
  w.solver.analyze(w.A);
  reset();
}

FemBody::~FemBody() = default;

std::string_view FemBody::model_name() const {
  switch (model_.spec.material.law) {
    case MaterialLaw::kLinear: return "linear_fem";
    case MaterialLaw::kCorotational: return "corotational_fem";
    case MaterialLaw::kNeoHookean: return "neo_hookean_fem";
    case MaterialLaw::kYeoh: return "yeoh_fem";
  }
  return "";
}

void FemBody::reset() {
  const int n = model_.num_nodes();
  state_.positions_m = model_.rest_positions_m;
  state_.velocities_m_s = Eigen::Matrix3Xd::Zero(3, n);
  state_.external_force_N = Eigen::Matrix3Xd::Zero(3, n);
  state_.external_nodes.clear();
  state_.external_stiffness_N_m.clear();
  state_.external_damping_N_s_m.clear();
  state_.fixed_target_m = model_.rest_positions_m;
  state_.activation_N = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model_.muscle_names.size()));
  state_.time_s = 0.0;
  state_.reaction_force_N = Eigen::Matrix3Xd::Zero(3, n);
}

void FemBody::set_external_forces(const Eigen::Matrix3Xd& force_N) {
  if (force_N.cols() != model_.num_nodes())
    fail("external force has " + std::to_string(force_N.cols()) + " columns, expected " + std::to_string(model_.num_nodes()), "external_force_N");
  for (int i = 0; i < force_N.cols(); ++i)
    if (!force_N.col(i).allFinite()) fail("external force is not finite", "external_force_N", i);
  state_.external_force_N = force_N;
}

void FemBody::set_external_stiffness(const std::vector<int>& nodes, const std::vector<Eigen::Matrix3d>& stiffness_N_m,
                                     const std::vector<Eigen::Matrix3d>& damping_N_s_m) {
  if (stiffness_N_m.size() != nodes.size() || damping_N_s_m.size() != nodes.size())
    fail("external stiffness and damping need one block per listed node", "external_stiffness_N_m");
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    if (nodes[k] < 0 || nodes[k] >= model_.num_nodes()) fail("external stiffness node out of range", "external_nodes", nodes[k]);
    if (!stiffness_N_m[k].allFinite() || !damping_N_s_m[k].allFinite())
      fail("external stiffness or damping is not finite", "external_stiffness_N_m", nodes[k]);
  }
  state_.external_nodes = nodes;
  state_.external_stiffness_N_m = stiffness_N_m;
  state_.external_damping_N_s_m = damping_N_s_m;
}

void FemBody::set_state(const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xd& velocities_m_s) {
  if (positions_m.cols() != model_.num_nodes() || velocities_m_s.cols() != model_.num_nodes())
    fail("state must have one column per node", "positions_m");
  for (int i = 0; i < positions_m.cols(); ++i)
    if (!positions_m.col(i).allFinite() || !velocities_m_s.col(i).allFinite()) fail("state is not finite", "positions_m", i);
  state_.positions_m = positions_m;
  state_.velocities_m_s = velocities_m_s;
}

void FemBody::set_fixed_targets(const Eigen::Matrix3Xd& target_m) {
  if (target_m.cols() != model_.num_nodes()) fail("fixed targets must have one column per node", "fixed_target_m");
  for (int i = 0; i < target_m.cols(); ++i)
    for (int a = 0; a < 3; ++a)
      if (model_.fixed_dof[3 * i + a]) {
        if (!std::isfinite(target_m(a, i))) fail("fixed target is not finite", "fixed_target_m", i);
        state_.fixed_target_m(a, i) = target_m(a, i);
      }
}

void FemBody::set_activation(int muscle, double activation_N) {
  if (muscle < 0 || muscle >= state_.activation_N.size()) fail("muscle index out of range", "activation_N", muscle);
  if (!(activation_N >= 0.0) || !std::isfinite(activation_N))
    fail("muscle activation must be finite and >= 0 (a pushing fibre would make the system indefinite)", "activation_N", muscle);
  state_.activation_N(muscle) = activation_N;
}

double FemBody::kinetic_energy_J() const {
  return 0.5 * (state_.velocities_m_s.colwise().squaredNorm().transpose().array() * model_.mass_kg.array()).sum();
}

double FemBody::elastic_energy_J() const { return evaluate(state_.positions_m, false).elastic_energy_J; }

double FemBody::volume_m3() const {
  double v = 0.0;
  const auto& x = state_.positions_m;
  for (int e = 0; e < model_.mesh.num_tets(); ++e) {
    const auto& t = model_.mesh.tets.col(e);
    Eigen::Matrix3d D;
    for (int k = 0; k < 3; ++k) D.col(k) = x.col(t(k + 1)) - x.col(t(0));
    v += D.determinant() / 6.0;
  }
  return v;
}

FemEvaluation FemBody::evaluate(const Eigen::Matrix3Xd& x, bool with_stiffness) const {
  FemEvaluation out;
  evaluate_into(x, with_stiffness, out);
  return out;
}

void FemBody::evaluate_into(const Eigen::Matrix3Xd& x, bool with_stiffness, FemEvaluation& out) const {
  const FemModel& m = model_;
  const int n = m.num_nodes();
  out.elastic_force_N.setZero(3, n);
  out.fibre_force_N.setZero(3, n);
  if (with_stiffness) {
    for (solve::SparseMatrix* K : {&out.stiffness, &out.fibre_stiffness}) {
      if (K->nonZeros() == m.pattern.zero_matrix().nonZeros())
        std::fill(K->valuePtr(), K->valuePtr() + K->nonZeros(), 0.0);
      else
        *K = m.pattern.zero_matrix();
    }
  }
  double* Kv = with_stiffness ? out.stiffness.valuePtr() : nullptr;
  double energy = 0.0;
  int inverted = 0;
  int invalid = std::numeric_limits<int>::max();
  const solve::BlockPattern& pat = m.pattern;
  const int nn = m.nodes_per_element();

  for (const auto& colour : pat.colours()) {
    const int count = static_cast<int>(colour.size());
#pragma omp parallel for reduction(+ : energy, inverted) reduction(min : invalid) schedule(static) if (count > 512)
    for (int c = 0; c < count; ++c) {
      const int e = colour[c];
      if (m.uses_rest_stiffness()) {
        // Stiffness warping (Müller & Gross 2004; tongue paper §2.3): f_e = −R̂ K_e (R̂ᵀ x_e − X_e),
        // element matrix R̂ K_e R̂ᵀ; R = I for the linear law.
        Eigen::Matrix<double, 3, 4> xe, Xe;
        for (int a = 0; a < 4; ++a) {
          xe.col(a) = x.col(m.elements(a, e));
          Xe.col(a) = m.rest_positions_m.col(m.elements(a, e));
        }
        const auto dN = m.shape_gradients.block<3, 4>(0, static_cast<Eigen::Index>(e) * 4);
        const Eigen::Matrix3d F = xe * dN.transpose();
        if (F.determinant() <= 0.0) ++inverted;
        const Eigen::Matrix3d R =
            m.spec.material.law == MaterialLaw::kCorotational ? polar_rotation(F) : Eigen::Matrix3d::Identity();
        Eigen::Matrix<double, 3, 4> u = R.transpose() * xe - Xe;
        const auto& K = m.rest_stiffness[e];
        const Eigen::Map<const Eigen::Matrix<double, 12, 1>> uv(u.data());
        const Eigen::Matrix<double, 12, 1> ku = K * uv;
        energy += 0.5 * uv.dot(ku);
        for (int a = 0; a < 4; ++a) out.elastic_force_N.col(m.elements(a, e)).noalias() -= R * ku.segment<3>(3 * a);
        if (Kv)
          for (int a = 0; a < 4; ++a)
            for (int b = a; b < 4; ++b) {
              const Eigen::Matrix3d B = R * K.block<3, 3>(3 * a, 3 * b) * R.transpose();
              pat.add_block(Kv, pat.block_base(e, a, b), m.elements(b, e), B);
              if (b != a) pat.add_block(Kv, pat.block_base(e, b, a), m.elements(a, e), B.transpose());
            }
        continue;
      }
      double ee;
      bool inv;
      const bool valid = nn == 4 ? scatter_general_element<4>(m, e, x, pat, Kv, out.elastic_force_N, ee, inv)
                                 : scatter_general_element<10>(m, e, x, pat, Kv, out.elastic_force_N, ee, inv);
      if (!valid) {
        invalid = std::min(invalid, e);
        continue;
      }
      energy += ee;
      if (inv) ++inverted;
    }
  }
  out.elastic_energy_J = energy;
  out.inverted_elements = inverted;
  out.invalid_element = invalid == std::numeric_limits<int>::max() ? -1 : invalid;

  // Fibres (tongue paper eq. 2): f_i = +α u, f_j = −α u, u = (x_j − x_i)/l; Jacobian block
  // P = α/l (I − u uᵀ) enters −F_m as +P on (i,i), (j,j) and −P on (i,j), (j,i).
  double* Fv = with_stiffness ? out.fibre_stiffness.valuePtr() : nullptr;
  for (int f = 0; f < m.fibre_edges.cols(); ++f) {
    const double alpha = state_.activation_N(m.fibre_muscle[f]) * m.fibre_weight(f);
    if (alpha == 0.0) continue;
    const int i = m.fibre_edges(0, f), j = m.fibre_edges(1, f);
    const Eigen::Vector3d d = x.col(j) - x.col(i);
    const double l = d.norm();
    if (l < 1e-9) continue;  // spec §8.14: degenerate fibre carries no force
    const Eigen::Vector3d u = d / l;
    out.fibre_force_N.col(i) += alpha * u;
    out.fibre_force_N.col(j) -= alpha * u;
    if (!Fv) continue;
    const Eigen::Matrix3d P = alpha / l * (Eigen::Matrix3d::Identity() - u * u.transpose());
    pat.add_block(Fv, m.fibre_slots(0, f), i, P);
    pat.add_block(Fv, m.fibre_slots(1, f), j, -P);
    pat.add_block(Fv, m.fibre_slots(2, f), i, -P);
    pat.add_block(Fv, m.fibre_slots(3, f), j, P);
  }
}

void FemBody::check_finite_state() const {
  for (int i = 0; i < state_.positions_m.cols(); ++i)
    if (!state_.positions_m.col(i).allFinite() || !state_.velocities_m_s.col(i).allFinite())
      fail("state became non-finite (time step too large for this integrator?)", "positions_m", i);
}

StepReport FemBody::step(double dt_s) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) fail("time step must be positive and finite", "dt_s");
  const FemModel& m = model_;
  Work& w = *work_;
  const int n = m.num_nodes();
  const double h = dt_s, alpha = m.spec.rayleigh_alpha_1_s, beta = m.spec.rayleigh_beta_s;
  const auto& red = m.reduced;
  const int nf = static_cast<int>(red.free_dofs.size());
  StepReport report;

  if (options_.integrator == Integrator::kSymplecticEuler) {
    // The external force is explicit here: refuse a node whose linearised spring-damper alone breaks
    // the symplectic Euler bound h²k/m + 2hc/m < 4 (Jury criterion of ẋ⁺ = ẋ + h(−kx − cẋ)/m, x⁺ = x + hẋ⁺).
    for (std::size_t k = 0; k < state_.external_nodes.size(); ++k) {
      const int i = state_.external_nodes[k];
      const double kmax = state_.external_stiffness_N_m[k].cwiseAbs().rowwise().sum().maxCoeff();  // ≥ λ_max
      const double cmax = state_.external_damping_N_s_m[k].cwiseAbs().rowwise().sum().maxCoeff();
      const double bound = (h * h * kmax + 2.0 * h * cmax) / m.mass_kg(i);
      if (bound >= 4.0)
        fail("external (contact) stiffness " + std::to_string(kmax) + " N/m at a node of mass " + std::to_string(m.mass_kg(i)) +
                 " kg breaks the symplectic Euler bound h^2 k/m + 2 h c/m < 4 (value " + std::to_string(bound) +
                 "): use implicit_euler, a smaller time step or a softer contact",
             "external_stiffness_N_m", i);
    }
    FemEvaluation ev = evaluate(state_.positions_m, beta > 0.0);
    if (ev.invalid_element >= 0) fail("element inverted (J <= 0): the hyperelastic law is undefined", "positions_m", ev.invalid_element);
    Eigen::Matrix3Xd f = ev.elastic_force_N + ev.fibre_force_N + m.gravity_force_N + state_.external_force_N -
                         alpha * state_.velocities_m_s * m.mass_kg.asDiagonal();
    if (beta > 0.0) flat(f) -= beta * (ev.stiffness * flat(state_.velocities_m_s));
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a)
        state_.velocities_m_s(a, i) = m.fixed_dof[3 * i + a]
                                          ? (state_.fixed_target_m(a, i) - state_.positions_m(a, i)) / h
                                          : state_.velocities_m_s(a, i) + h / m.mass_kg(i) * f(a, i);
    state_.positions_m += h * state_.velocities_m_s;
    state_.time_s += h;
    report.inverted_elements = ev.inverted_elements;
    check_finite_state();
    return report;
  }

  // Backward Euler with Newton on y = ẋ^{i+1}, starting at y = 0 (linearised about x^i).
  const Eigen::Matrix3Xd x0 = state_.positions_m, v0 = state_.velocities_m_s;
  Eigen::Matrix3Xd y = Eigen::Matrix3Xd::Zero(3, n);
  Eigen::Matrix3Xd yc = Eigen::Matrix3Xd::Zero(3, n);  // Dirichlet velocities
  for (int d = 0; d < 3 * n; ++d)
    if (m.fixed_dof[d]) yc(d) = (state_.fixed_target_m(d) - x0(d)) / h;
  w.rhs.resize(nf);
  w.guess.resize(nf);
  double g0 = 0.0, g_accepted = 0.0;
  double step_scale = 1.0;
  Eigen::Matrix3Xd dy_full = Eigen::Matrix3Xd::Zero(3, n);
  for (int k = 0; k < options_.newton_iterations; ++k) {
    const Eigen::Matrix3Xd xk = x0 + h * y;
    FemEvaluation& ev = w.ev;
    evaluate_into(xk, true, ev);
    if (ev.invalid_element >= 0) {
      // Backtrack the last Newton update while an element of a hyperelastic law is inverted.
      if (k == 0 || step_scale < 1e-3)
        fail("element inverted (J <= 0): the hyperelastic law is undefined; reduce the time step", "positions_m", ev.invalid_element);
      step_scale *= 0.5;
      y -= step_scale * dy_full;
      --k;
      continue;
    }
    report.inverted_elements = ev.inverted_elements;
    // Member swap: Eigen 3.4's SparseMatrix has no move constructor, so std::swap would copy it 3 times.
    w.K.swap(ev.stiffness);
    w.Kf.swap(ev.fibre_stiffness);
    // K₀ (damping) is K of the first iterate; keep a copy only if later iterates overwrite K.
    if (k == 0 && options_.newton_iterations > 1) w.K0 = w.K;
    const solve::SparseMatrix& K0m = options_.newton_iterations > 1 ? w.K0 : w.K;
    // g = M(y − v0) + h(αM y + βK₀ y) − h f(x_k)
    // Linearised external force at this iterate: f_ext − hK_ext y − D_ext (y − ẋ^i).
    Eigen::Matrix3Xd f_ext = state_.external_force_N;
    for (std::size_t q = 0; q < state_.external_nodes.size(); ++q) {
      const int i = state_.external_nodes[q];
      f_ext.col(i) -= h * (state_.external_stiffness_N_m[q] * y.col(i)) + state_.external_damping_N_s_m[q] * (y.col(i) - v0.col(i));
    }
    Eigen::Matrix3Xd g = (y - v0) * m.mass_kg.asDiagonal() + h * alpha * y * m.mass_kg.asDiagonal() -
                         h * (ev.elastic_force_N + ev.fibre_force_N + m.gravity_force_N + f_ext);
    if (beta > 0.0 && k > 0) flat(g) += h * beta * (K0m * flat(y));  // y = 0 at k = 0
    double gnorm = 0.0;
    for (int jf = 0; jf < nf; ++jf) gnorm += g(red.free_dofs[jf]) * g(red.free_dofs[jf]);
    gnorm = std::sqrt(gnorm);
    if (k > 0 && gnorm > g_accepted) {
      // Backtracking on the residual norm: the warped tangent omits dR/dx, so a full Newton update
      // need not reduce the residual (on the tongue under large fibre loads, accepting such updates
      // ran away to 1e18 m). Halve the update; if even a thousandth of it does not help, keep the
      // last accepted iterate and end the iteration there.
      if (step_scale < 1e-3) {
        y -= step_scale * dy_full;
        break;
      }
      step_scale *= 0.5;
      y -= step_scale * dy_full;
      --k;
      continue;
    }
    step_scale = 1.0;
    g_accepted = gnorm;
    if (k == 0) g0 = gnorm;
    report.residual = g0 > 0.0 ? gnorm / g0 : 0.0;
    if (k > 0 && gnorm <= options_.newton_tolerance * g0) break;

    // S = (1 + hα)M + hβK₀ + h²(K + K_f): full, then the free-free gather.
    const int nnz = static_cast<int>(w.S.nonZeros());
    double* S = w.S.valuePtr();
    const double* K = w.K.valuePtr();
    const double* K0 = K0m.valuePtr();
    const double* Kf = w.Kf.valuePtr();
    const double cK = h * h, cK0 = h * beta, cF = options_.implicit_fibres ? h * h : 0.0;
    for (int p = 0; p < nnz; ++p) S[p] = cK0 * K0[p] + cK * K[p] + cF * Kf[p];
    for (int i = 0; i < n; ++i)
      for (int q = 0; q < 3; ++q) S[m.diagonal_slot[3 * i + q]] += (1.0 + h * alpha) * m.mass_kg(i);
    for (std::size_t q = 0; q < state_.external_nodes.size(); ++q) {
      const int i = state_.external_nodes[q];
      m.pattern.add_block(S, m.pattern.pair_base(i, i), i,
                          h * h * state_.external_stiffness_N_m[q] + h * state_.external_damping_N_s_m[q]);
    }
    Eigen::Matrix3Xd coupling = Eigen::Matrix3Xd::Zero(3, n);
    if (k == 0 && yc.cwiseAbs().maxCoeff() > 0.0) flat(coupling) = w.S * flat(yc);
    for (int jf = 0; jf < nf; ++jf) {
      const int d = red.free_dofs[jf];
      w.rhs(jf) = -g(d) - coupling(d);
      w.guess(jf) = k == 0 ? v0(d) : 0.0;
    }
    red.gather(w.S, w.A);
    factorize_regularised(w.solver, w.A);
    const solve::SolveReport sr = w.solver.solve(w.rhs, w.guess);
    report.iterations += sr.iterations;
    dy_full.setZero();
    for (int jf = 0; jf < nf; ++jf) dy_full(red.free_dofs[jf]) = w.guess(jf);
    if (k == 0) dy_full += yc;
    y += dy_full;
    // Constraint force on the Dirichlet DOFs: their rows of the linearised system, (S Δy + g)_c / h
    // (spec tongue §2.8); the body's reaction on whatever holds it is the negative.
    Eigen::Matrix3Xd r(3, n);
    flat(r) = (w.S * flat(dy_full) + flat(g)) / h;
    for (int d = 0; d < 3 * n; ++d) state_.reaction_force_N(d) = m.fixed_dof[d] ? r(d) : 0.0;
  }
  state_.positions_m = x0 + h * y;
  state_.velocities_m_s = y;
  state_.time_s += h;
  check_finite_state();
  if (m.spec.material.law == MaterialLaw::kNeoHookean || m.spec.material.law == MaterialLaw::kYeoh) {
    const FemEvaluation ev = evaluate(state_.positions_m, false);
    if (ev.invalid_element >= 0)
      fail("element inverted (J <= 0) at the end of the step: reduce the time step or add Newton iterations", "positions_m", ev.invalid_element);
  }
  return report;
}

Eigen::MatrixXd FemBody::static_compliance_m_N(const std::vector<int>& nodes) {
  const FemModel& m = model_;
  Work& w = *work_;
  for (const int i : nodes)
    if (i < 0 || i >= m.num_nodes()) fail("static compliance node out of range", "static_compliance_m_N", i);
  const auto& red = m.reduced;
  if (!w.rest_solver) {
    w.rest_K = red.zero;
    red.gather(evaluate(m.rest_positions_m, true).stiffness, w.rest_K);
    solve::LinearSolver solver(solve::SolverOptions{solve::SolverKind::kCholmod});
    solver.analyze(w.rest_K);
    solver.factorize(w.rest_K);  // Error if singular (no Dirichlet support)
    w.rest_solver.emplace(std::move(solver));
  }
  if (w.rest_columns.size() + nodes.size() > 64) w.rest_columns.clear();
  Vec b = Vec::Zero(static_cast<Eigen::Index>(red.free_dofs.size())), z;
  for (const int j : nodes) {
    if (w.rest_columns.count(j)) continue;
    Eigen::Matrix<double, Eigen::Dynamic, 3> cols = Eigen::Matrix<double, Eigen::Dynamic, 3>::Zero(3 * m.num_nodes(), 3);
    for (int q = 0; q < 3; ++q) {
      const int jf = red.free_dof_index[3 * j + q];
      if (jf < 0) continue;
      b(jf) = 1.0;
      w.rest_solver->solve(b, z);
      b(jf) = 0.0;
      for (int rf = 0; rf < b.size(); ++rf) cols(red.free_dofs[rf], q) = z(rf);
    }
    w.rest_columns.emplace(j, std::move(cols));
  }
  const int k = static_cast<int>(nodes.size());
  Eigen::MatrixXd C(3 * k, 3 * k);
  for (int b_ = 0; b_ < k; ++b_) {
    const auto& cols = w.rest_columns.at(nodes[b_]);
    for (int a = 0; a < k; ++a) C.block<3, 3>(3 * a, 3 * b_) = cols.middleRows<3>(3 * nodes[a]);
  }
  return C;
}

StepReport FemBody::solve_static(int max_iterations, double tolerance) {
  const FemModel& m = model_;
  Work& w = *work_;
  const int n = m.num_nodes();
  const auto& red = m.reduced;
  const int nf = static_cast<int>(red.free_dofs.size());
  StepReport report;
  Eigen::Matrix3Xd& x = state_.positions_m;
  Eigen::Matrix3Xd dc = Eigen::Matrix3Xd::Zero(3, n);
  for (int d = 0; d < 3 * n; ++d)
    if (m.fixed_dof[d]) dc(d) = state_.fixed_target_m(d) - x(d);
  auto free_norm = [&](const Eigen::Matrix3Xd& r) {
    double s = 0.0;
    for (int jf = 0; jf < nf; ++jf) s += r(red.free_dofs[jf]) * r(red.free_dofs[jf]);
    return std::sqrt(s);
  };
  w.rhs.resize(nf);
  w.guess.resize(nf);
  FemEvaluation ev = evaluate(x, true);
  if (ev.invalid_element >= 0) fail("element inverted (J <= 0) in the initial configuration", "positions_m", ev.invalid_element);
  // Residual scale: the applied loads, muscle fibres included (an activated muscle is the only load
  // of a contraction; without it the relative residual was r / 1e-300 and never converged).
  const double load =
      std::max(free_norm(m.gravity_force_N + state_.external_force_N) + free_norm(ev.fibre_force_N), 1e-300);
  for (int k = 0; k < max_iterations; ++k) {
    const Eigen::Matrix3Xd r = ev.elastic_force_N + ev.fibre_force_N + m.gravity_force_N + state_.external_force_N;
    const double rnorm = free_norm(r);
    report.residual = rnorm / load;
    report.inverted_elements = ev.inverted_elements;
    if (k > 0 && report.residual <= tolerance) break;
    w.S = ev.stiffness;
    const int nnz = static_cast<int>(w.S.nonZeros());
    for (int p = 0; p < nnz; ++p) w.S.valuePtr()[p] += ev.fibre_stiffness.valuePtr()[p];
    Eigen::Matrix3Xd coupling = Eigen::Matrix3Xd::Zero(3, n);
    if (k == 0 && dc.cwiseAbs().maxCoeff() > 0.0) flat(coupling) = w.S * flat(dc);
    for (int jf = 0; jf < nf; ++jf) w.rhs(jf) = r(red.free_dofs[jf]) - coupling(red.free_dofs[jf]);
    w.guess.setZero();
    red.gather(w.S, w.A);
    factorize_regularised(w.solver, w.A);
    report.iterations += w.solver.solve(w.rhs, w.guess).iterations;
    Eigen::Matrix3Xd dx = Eigen::Matrix3Xd::Zero(3, n);
    for (int jf = 0; jf < nf; ++jf) dx(red.free_dofs[jf]) = w.guess(jf);
    if (k == 0) dx += dc;
    // Backtracking: halve the update until the law is defined and the residual does not grow. The
    // first update (which also carries the Dirichlet displacement) is only checked for validity.
    double s = 1.0;
    const Eigen::Matrix3Xd xk = x;
    for (;;) {
      x = xk + s * dx;
      ev = evaluate(x, true);
      const bool ok = ev.invalid_element < 0 &&
                      (k == 0 || free_norm(ev.elastic_force_N + ev.fibre_force_N + m.gravity_force_N +
                                           state_.external_force_N) < (1.0 + 1e-9) * rnorm + 1e-300);
      if (ok || s < 1e-4) break;
      s *= 0.5;
    }
    if (ev.invalid_element >= 0) fail("static solve: element inverted (J <= 0), load too large for a full step", "positions_m", ev.invalid_element);
  }
  state_.velocities_m_s.setZero();
  check_finite_state();
  return report;
}

}  // namespace tessera::tissue
