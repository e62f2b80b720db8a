#include "tessera/rigid/jaw_sim.hpp"

#include <btBulletDynamicsCommon.h>
#include <BulletDynamics/MLCPSolvers/btDantzigSolver.h>
#include <BulletDynamics/MLCPSolvers/btLemkeSolver.h>
#include <BulletDynamics/MLCPSolvers/btMLCPSolver.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "tessera/common/error.hpp"

namespace tessera::rigid {
namespace {

btVector3 bt(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }
Eigen::Vector3d eig(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

// Rotation vector → quaternion (exact exponential map).
Eigen::Quaterniond exp_map(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-14) return Eigen::Quaterniond(1.0, 0.5 * w.x(), 0.5 * w.y(), 0.5 * w.z()).normalized();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, w / angle));
}

// Inertia tensor about the centre of mass in world axes, I_w = R diag(I_principal) Rᵀ.
Eigen::Matrix3d world_inertia(const Body& b, const Eigen::Matrix3d& R) {
  return R * b.principal_inertia_kg_m2.asDiagonal() * R.transpose();
}

// Bullet's Lemke back end maps the bounds λ ∈ [lo, hi] onto a pure LCP and, on this model, sometimes
// returns a solution outside them (a unilateral row pulling by up to ~2 N in the close task) while
// reporting success. Such a solution is refused here, so btMLCPSolver falls back to its sequential-impulse
// pass for that step, as it does for the overflows Bullet's own check catches.
class BoundedLemkeSolver : public btLemkeSolver {
 public:
  bool solveMLCP(const btMatrixXu& A, const btVectorXu& b, btVectorXu& x, const btVectorXu& lo, const btVectorXu& hi,
                 const btAlignedObjectArray<int>& limitDependency, int numIterations, bool useSparsity = true) override {
    if (!btLemkeSolver::solveMLCP(A, b, x, lo, hi, limitDependency, numIterations, useSparsity)) return false;
    const btScalar tol = btScalar(1e-7);  // N·s, single-precision round-off of impulses of order 0.1 N·s
    for (int i = 0; i < x.size(); ++i)
      if (x[i] < lo[i] - tol || x[i] > hi[i] + tol) return false;
    return true;
  }
};

}  // namespace

Solver parse_solver(const std::string& name, const std::string& field) {
  if (name == "pgs") return Solver::kSequentialImpulse;
  if (name == "dantzig") return Solver::kDantzig;
  if (name == "lemke") return Solver::kLemke;
  if (name == "rk4") return Solver::kReferenceRK4;
  if (name == "implicit") return Solver::kImplicit;
  ErrorContext c;
  c.field = field;
  throw Error("'" + name + "' is not one of: pgs, dantzig, lemke, rk4, implicit", c);
}

const char* solver_name(Solver s) {
  switch (s) {
    case Solver::kSequentialImpulse: return "pgs";
    case Solver::kDantzig: return "dantzig";
    case Solver::kLemke: return "lemke";
    case Solver::kReferenceRK4: return "rk4";
    case Solver::kImplicit: return "implicit";
  }
  return "dantzig";
}

struct JawSimulator::Backend {
  virtual ~Backend() = default;
  virtual void load(const JawState& s) = 0;          // take over a state
  virtual void substep(JawState& s, double h) = 0;   // advance s by h, fill sim.reactions_
};

// ------------------------------------------------------------------------------------------------------
// Constraint kinematics shared by both integrators: the rows of every plane and hinge constraint at a
// state (Jacobian, position error, Ġu), the block-diagonal inverse mass, and the mass-weighted projection
// of positions onto g(q) = 0 (Gauss–Newton steps) and of velocities onto G u = 0.
struct ConstraintKinematics {
  JawSimulator& sim;
  std::vector<int> dyn;   // model body index of each dynamic body
  std::vector<int> slot;  // model body → dynamic slot, −1 for ground

  explicit ConstraintKinematics(JawSimulator& s) : sim(s) {
    slot.assign(s.model_.bodies.size(), -1);
    for (std::size_t i = 0; i < s.model_.bodies.size(); ++i)
      if (!s.model_.bodies[i].fixed) slot[i] = static_cast<int>(dyn.size()), dyn.push_back(static_cast<int>(i));
  }

  // Constraint rows at state s: Jacobian on u = [v₀ ω₀ v₁ ω₁ …], position error g, bias Ġu.
  struct Rows {
    Eigen::MatrixXd J;
    Eigen::VectorXd g, bias;
    std::vector<int> owner;  // constraint index (planes, then hinges) of each row
  };
  // Bilateral rows always; unilateral plane k only where include[k].
  Rows rows(const JawState& s, const std::vector<char>& include) const {
    const JawModel& m = sim.model_;
    const int n = static_cast<int>(dyn.size());
    std::vector<Eigen::RowVectorXd> J;
    std::vector<double> g, bias;
    Rows out;
    auto add = [&](int owner, const Eigen::RowVectorXd& row, double gv, double b) {
      J.push_back(row), g.push_back(gv), bias.push_back(b), out.owner.push_back(owner);
    };
    for (std::size_t k = 0; k < m.planes.size(); ++k) {
      const PlaneConstraint& p = m.planes[k];
      if (p.unilateral && !include[k]) continue;
      const BodyState& b = s.bodies[p.point.body];
      const Eigen::Vector3d r = b.orientation * p.point.point_body_m;
      const Eigen::Vector3d nrm = sim.T_world_skull_.linear() * p.normal_skull;
      Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(6 * n);
      const int j = slot[p.point.body];
      row.segment<3>(6 * j) = nrm.transpose();
      row.segment<3>(6 * j + 3) = r.cross(nrm).transpose();
      const Eigen::Vector3d w = b.angular_velocity_rad_per_s;
      add(static_cast<int>(k), row, nrm.dot(b.position_m + r - sim.T_world_skull_ * p.plane_point_skull_m),
          nrm.dot(w.cross(w.cross(r))));
    }
    for (std::size_t k = 0; k < m.hinges.size(); ++k) {
      const Hinge& h = m.hinges[k];
      const int owner = static_cast<int>(m.planes.size() + k);
      const BodyState &A = s.bodies[h.body_a], &B = s.bodies[h.body_b];
      const int ja = slot[h.body_a], jb = slot[h.body_b];
      const Eigen::Vector3d rA = A.orientation * (m.bodies[h.body_a].T_skull_body.inverse() * h.pivot_skull_m);
      const Eigen::Vector3d rB = B.orientation * (m.bodies[h.body_b].T_skull_body.inverse() * h.pivot_skull_m);
      const Eigen::Vector3d wA = A.angular_velocity_rad_per_s, wB = B.angular_velocity_rad_per_s;
      const Eigen::Vector3d c = A.position_m + rA - B.position_m - rB;
      const Eigen::Vector3d cb = wA.cross(wA.cross(rA)) - wB.cross(wB.cross(rB));
      for (int d = 0; d < 3; ++d) {
        const Eigen::Vector3d e = Eigen::Vector3d::Unit(d);
        Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(6 * n);
        row.segment<3>(6 * ja) = e.transpose();
        row.segment<3>(6 * ja + 3) = rA.cross(e).transpose();
        row.segment<3>(6 * jb) = -e.transpose();
        row.segment<3>(6 * jb + 3) = -rB.cross(e).transpose();
        add(owner, row, c[d], cb[d]);
      }
      // Axis alignment: a = R_A u_A stays ⟂ to two B-fixed vectors b₁, b₂ ⟂ u_B.
      const Eigen::Vector3d uA = m.bodies[h.body_a].T_skull_body.linear().transpose() * h.axis_skull;
      const Eigen::Vector3d uB = m.bodies[h.body_b].T_skull_body.linear().transpose() * h.axis_skull;
      const Eigen::Vector3d a = A.orientation * uA;
      Eigen::Vector3d p1 = uB.unitOrthogonal(), p2 = uB.cross(p1);
      for (const Eigen::Vector3d& pb : {p1, p2}) {
        const Eigen::Vector3d b = B.orientation * pb;
        const Eigen::Vector3d axb = a.cross(b);
        Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(6 * n);
        row.segment<3>(6 * ja + 3) = axb.transpose();
        row.segment<3>(6 * jb + 3) = -axb.transpose();
        const Eigen::Vector3d daxb = (wA.cross(a)).cross(b) + a.cross(wB.cross(b));
        add(owner, row, a.dot(b), daxb.dot(wA - wB));
      }
    }
    out.J.resize(static_cast<Eigen::Index>(J.size()), 6 * n);
    out.g.resize(static_cast<Eigen::Index>(J.size()));
    out.bias.resize(static_cast<Eigen::Index>(J.size()));
    for (std::size_t i = 0; i < J.size(); ++i) out.J.row(i) = J[i], out.g[i] = g[i], out.bias[i] = bias[i];
    return out;
  }

  // Inverse mass matrix, block-diagonal: (1/m) I₃ and I_w⁻¹ = R I_body⁻¹ Rᵀ.
  Eigen::MatrixXd inverse_mass(const JawState& s) const {
    const int n = static_cast<int>(dyn.size());
    Eigen::MatrixXd Minv = Eigen::MatrixXd::Zero(6 * n, 6 * n);
    for (int j = 0; j < n; ++j) {
      const Body& b = sim.model_.bodies[dyn[j]];
      const Eigen::Matrix3d R = s.bodies[dyn[j]].orientation.toRotationMatrix();
      Minv.block<3, 3>(6 * j, 6 * j) = Eigen::Matrix3d::Identity() / b.mass_kg;
      Minv.block<3, 3>(6 * j + 3, 6 * j + 3) = R * b.principal_inertia_kg_m2.cwiseInverse().asDiagonal() * R.transpose();
    }
    return Minv;
  }

  // (J M⁻¹ Jᵀ)⁻¹ rhs with a tiny ridge so redundant rows (e.g. parallel TMJ and bite planes) stay solvable.
  static Eigen::VectorXd solve_schur(const Eigen::MatrixXd& A, const Eigen::VectorXd& rhs) {
    if (A.rows() == 0) return Eigen::VectorXd(0);
    const double ridge = 1e-12 * std::max(1.0, A.diagonal().cwiseAbs().maxCoeff());
    return (A + ridge * Eigen::MatrixXd::Identity(A.rows(), A.cols())).ldlt().solve(rhs);
  }

  bool is_unilateral(int owner) const {
    return owner < static_cast<int>(sim.model_.planes.size()) && sim.model_.planes[owner].unilateral;
  }

  // Signed distance of every plane row at s (0 for hinges).
  std::vector<double> plane_gaps(const JawState& s) const {
    std::vector<double> g;
    for (const PlaneConstraint& p : sim.model_.planes) {
      const BodyState& b = s.bodies[p.point.body];
      g.push_back((sim.T_world_skull_.linear() * p.normal_skull)
                      .dot(b.position_m + b.orientation * p.point.point_body_m - sim.T_world_skull_ * p.plane_point_skull_m));
    }
    return g;
  }
  std::vector<char> where(const JawState& s, double below) const {
    const std::vector<double> g = plane_gaps(s);
    std::vector<char> out(g.size());
    for (std::size_t k = 0; k < g.size(); ++k) out[k] = g[k] < below;
    return out;
  }

  // Adds the wrench of weight · Gᵀλ (λ: row forces) on each constraint's first dynamic body, about its
  // point, to sim.reactions_ (cleared by clear_reactions()).
  void clear_reactions() const {
    for (Wrench& w : sim.reactions_) w = Wrench{};
  }
  void accumulate_reactions(const Rows& r, const Eigen::VectorXd& lambda, const JawState& s, double weight = 1.0) const {
    const JawModel& m = sim.model_;
    for (int i = 0; i < static_cast<int>(r.owner.size()); ++i) {
      const int k = r.owner[i];
      const bool plane = k < static_cast<int>(m.planes.size());
      const int body = plane ? m.planes[k].point.body : m.hinges[k - m.planes.size()].body_a;
      const int j = slot[body];
      const Eigen::Vector3d F = r.J.row(i).segment<3>(6 * j).transpose() * (weight * lambda[i]);
      const Eigen::Vector3d T = r.J.row(i).segment<3>(6 * j + 3).transpose() * (weight * lambda[i]);
      const BodyState& b = s.bodies[body];
      const Eigen::Vector3d local =
          plane ? m.planes[k].point.point_body_m : m.bodies[body].T_skull_body.inverse() * m.hinges[k - m.planes.size()].pivot_skull_m;
      const Eigen::Vector3d point = b.position_m + b.orientation * local;
      sim.reactions_[k].force_N += F;
      sim.reactions_[k].torque_Nm += T + (b.position_m - point).cross(F);
    }
  }

  // `iterations` Gauss–Newton steps; one suffices when the drift per step is small (Bullet sub-steps).
  // The unilateral rows projected are those penetrating at the start (held for every iteration, so that a
  // row the first step lifts to g ≈ 0⁺ is not dropped and overshot by the next); returns them.
  std::vector<char> project_positions(JawState& s, int iterations) const {
    const std::vector<char> active = where(s, 0.0);
    for (int it = 0; it < iterations; ++it) {
      const Rows r = rows(s, active);
      const Eigen::MatrixXd MJt = inverse_mass(s) * r.J.transpose();
      const Eigen::VectorXd d = -MJt * solve_schur(r.J * MJt, r.g);
      for (std::size_t j = 0; j < dyn.size(); ++j) {
        BodyState& b = s.bodies[dyn[j]];
        b.position_m += d.segment<3>(6 * j);
        b.orientation = (exp_map(d.segment<3>(6 * j + 3)) * b.orientation).normalized();
      }
    }
    return active;
  }

  // Velocity projection u ← u + M⁻¹ Gᵀ μ with G u⁺ = 0 on the bilateral rows and on the unilateral rows
  // that touch (g ≤ 1 nm or in_contact, per plane) and approach; a unilateral row whose impulse μ would pull (μ < 0) is released (the most
  // negative first) and the rest re-solved, so contacts only push. Returns the rows and impulses μ (N·s).
  void project_velocities(JawState& s, const std::vector<char>& in_contact, Rows& kept, Eigen::VectorXd& impulse) const {
    const JawModel& m = sim.model_;
    Rows r = rows(s, std::vector<char>(m.planes.size(), 1));
    Eigen::VectorXd u(6 * dyn.size());
    for (std::size_t j = 0; j < dyn.size(); ++j) {
      u.segment<3>(6 * j) = s.bodies[dyn[j]].velocity_m_per_s;
      u.segment<3>(6 * j + 3) = s.bodies[dyn[j]].angular_velocity_rad_per_s;
    }
    std::vector<int> keep;  // a unilateral row only if it touches (or was just projected) and approaches
    for (int i = 0; i < static_cast<int>(r.owner.size()); ++i)
      if (!is_unilateral(r.owner[i]) || ((r.g[i] <= 1e-9 || in_contact[r.owner[i]]) && r.J.row(i).dot(u) < 0.0))
        keep.push_back(i);
    const Eigen::MatrixXd Minv = inverse_mass(s);
    for (;;) {
      kept.J.resize(static_cast<Eigen::Index>(keep.size()), u.size());
      kept.owner.clear();
      for (std::size_t i = 0; i < keep.size(); ++i) kept.J.row(i) = r.J.row(keep[i]), kept.owner.push_back(r.owner[keep[i]]);
      const Eigen::MatrixXd MJt = Minv * kept.J.transpose();
      impulse = -solve_schur(kept.J * MJt, kept.J * u);
      int pulling = -1;
      for (int i = 0; i < static_cast<int>(keep.size()); ++i)
        if (is_unilateral(kept.owner[i]) && impulse[i] < 0.0 && (pulling < 0 || impulse[i] < impulse[pulling])) pulling = i;
      if (pulling >= 0) {
        keep.erase(keep.begin() + pulling);
        continue;
      }
      u += MJt * impulse;
      break;
    }
    for (std::size_t j = 0; j < dyn.size(); ++j) {
      s.bodies[dyn[j]].velocity_m_per_s = u.segment<3>(6 * j);
      s.bodies[dyn[j]].angular_velocity_rad_per_s = u.segment<3>(6 * j + 3);
    }
  }
};

// ------------------------------------------------------------------------------------------------------
// Bullet: one-row point-on-plane constraint between a dynamic body and the fixed skull (spec §3.1-3.2):
// J = [n̂ᵀ, ((c − p) × n̂)ᵀ], target J v⁺ = −β/h · g for a bilateral row (Baumgarte at velocity level).
// The unilateral bite row has λ ∈ [0, ∞) and target −g/h while apart (the impulse may only stop the
// approach at the plane, a speculative contact) and −β/h · g when penetrating. Bullet ships no such
// constraint (btGeneric6DofSpring2 would add Euler-angle rows for the free rotations), hence this class.
class PlaneRow : public btTypedConstraint {
 public:
  PlaneRow(btRigidBody& body, const btVector3& point_body, const btVector3& plane_point, const btVector3& normal,
           bool unilateral, btScalar erp)
      : btTypedConstraint(POINT2POINT_CONSTRAINT_TYPE, body),
        point_body_(point_body), plane_point_(plane_point), normal_(normal), unilateral_(unilateral), erp_(erp) {}

  void getInfo1(btConstraintInfo1* info) override {
    info->m_numConstraintRows = 1;
    info->nub = unilateral_ ? 0 : 1;
  }
  void getInfo2(btConstraintInfo2* info) override {
    const btTransform& T = m_rbA.getCenterOfMassTransform();
    const btVector3 r = T.getBasis() * point_body_;
    const btScalar g = normal_.dot(T.getOrigin() + r - plane_point_);
    for (int k = 0; k < 3; ++k) {
      info->m_J1linearAxis[k] = normal_[k];
      info->m_J1angularAxis[k] = r.cross(normal_)[k];
    }
    if (unilateral_) {
      info->m_constraintError[0] = g > 0 ? -g * info->fps : -erp_ * info->fps * g;
      info->m_lowerLimit[0] = 0;
      info->m_upperLimit[0] = SIMD_INFINITY;
    } else {
      info->m_constraintError[0] = -erp_ * info->fps * g;
      info->m_lowerLimit[0] = -SIMD_INFINITY;
      info->m_upperLimit[0] = SIMD_INFINITY;
    }
  }
  void setParam(int, btScalar, int) override {}
  btScalar getParam(int, int) const override { return 0; }

 private:
  btVector3 point_body_, plane_point_, normal_;
  bool unilateral_;
  btScalar erp_;
};

struct BulletBackend : JawSimulator::Backend, ConstraintKinematics {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  std::unique_ptr<btMLCPSolverInterface> mlcp;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<btDiscreteDynamicsWorld> world;
  btSphereShape shape{btScalar(0.001)};  // never collides (filter mask 0); Bullet needs a shape
  std::vector<std::unique_ptr<btRigidBody>> bodies;  // null for ground bodies
  std::vector<std::unique_ptr<PlaneRow>> planes;
  std::vector<std::unique_ptr<btHingeConstraint>> hinges;
  std::vector<btJointFeedback> feedback;
  std::vector<Eigen::Vector3d> force, torque;

  explicit BulletBackend(JawSimulator& s) : ConstraintKinematics(s) {
    const SimOptions& o = sim.options_;
    if (o.solver == Solver::kSequentialImpulse) {
      solver = std::make_unique<btSequentialImpulseConstraintSolver>();
    } else {
      if (o.solver == Solver::kLemke)
        mlcp = std::make_unique<BoundedLemkeSolver>();
      else
        mlcp = std::make_unique<btDantzigSolver>();
      solver = std::make_unique<btMLCPSolver>(mlcp.get());
    }
    world = std::make_unique<btDiscreteDynamicsWorld>(&dispatcher, &broadphase, solver.get(), &config);
    world->setGravity(bt(sim.model_.gravity_m_per_s2));
    btContactSolverInfo& info = world->getSolverInfo();
    info.m_numIterations = o.iterations;
    info.m_erp = btScalar(o.erp);
    info.m_erp2 = btScalar(o.erp);
    info.m_globalCfm = btScalar(o.cfm);
    const JawModel& m = sim.model_;
    for (const Body& b : m.bodies) {
      if (b.fixed) {
        bodies.emplace_back();
        continue;
      }
      // Body damping is applied as a force in substep(), not through Bullet's v ← v (1 − d)^h: the
      // single-precision d = 1 − e^{−r} rounds to 1 for rates r ≳ 17/s and would zero the velocity.
      btRigidBody::btRigidBodyConstructionInfo ci(btScalar(b.mass_kg), nullptr, &shape, bt(b.principal_inertia_kg_m2));
      ci.m_linearSleepingThreshold = 0;
      ci.m_angularSleepingThreshold = 0;
      auto rb = std::make_unique<btRigidBody>(ci);
      rb->setActivationState(DISABLE_DEACTIVATION);
      world->addRigidBody(rb.get(), 0, 0);
      bodies.push_back(std::move(rb));
    }
    const Eigen::Isometry3d& Tws = sim.T_world_skull_;
    for (const PlaneConstraint& p : m.planes) {
      planes.push_back(std::make_unique<PlaneRow>(*bodies[p.point.body], bt(p.point.point_body_m),
                                                  bt(Tws * p.plane_point_skull_m), bt(Tws.linear() * p.normal_skull),
                                                  p.unilateral, btScalar(o.erp)));
      planes.back()->enableFeedback(true);
      world->addConstraint(planes.back().get(), true);
    }
    feedback.resize(m.hinges.size());
    for (std::size_t i = 0; i < m.hinges.size(); ++i) {
      const Hinge& h = m.hinges[i];
      const Body &A = m.bodies[h.body_a], &B = m.bodies[h.body_b];
      const Eigen::Isometry3d iA = A.T_skull_body.inverse(), iB = B.T_skull_body.inverse();
      hinges.push_back(std::make_unique<btHingeConstraint>(
          *bodies[h.body_a], *bodies[h.body_b], bt(iA * h.pivot_skull_m), bt(iB * h.pivot_skull_m),
          bt(iA.linear() * h.axis_skull), bt(iB.linear() * h.axis_skull)));
      hinges.back()->setParam(BT_CONSTRAINT_ERP, btScalar(o.erp));
      hinges.back()->setJointFeedback(&feedback[i]);
      world->addConstraint(hinges.back().get(), true);
    }
  }

  ~BulletBackend() override {
    for (auto& c : planes) world->removeConstraint(c.get());
    for (auto& c : hinges) world->removeConstraint(c.get());
    for (auto& b : bodies)
      if (b) world->removeRigidBody(b.get());
  }

  void load(const JawState& s) override {
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      if (!bodies[i]) continue;
      const BodyState& b = s.bodies[i];
      btTransform T;
      T.setOrigin(bt(b.position_m));
      T.setRotation(btQuaternion(btScalar(b.orientation.x()), btScalar(b.orientation.y()), btScalar(b.orientation.z()),
                                 btScalar(b.orientation.w())));
      bodies[i]->setCenterOfMassTransform(T);
      bodies[i]->setLinearVelocity(bt(b.velocity_m_per_s));
      bodies[i]->setAngularVelocity(bt(b.angular_velocity_rad_per_s));
      bodies[i]->clearForces();
    }
  }

  void substep(JawState& s, double h) override {
    sim.force_elements(s, force, torque);
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      if (!bodies[i]) continue;
      const Body& b = sim.model_.bodies[i];
      const BodyState& st = s.bodies[i];
      const Eigen::Matrix3d R = st.orientation.toRotationMatrix();
      // Viscous body damping −c_t v and −c_r ω (spec §6), c_t = m r_t, c_r = r_r I_w.
      force[i] -= b.mass_kg * b.linear_damping_per_s * st.velocity_m_per_s;
      torque[i] -= b.angular_damping_per_s * (world_inertia(b, R) * st.angular_velocity_rad_per_s);
      bodies[i]->applyCentralForce(bt(force[i]));
      bodies[i]->applyTorque(bt(torque[i]));
    }
    world->stepSimulation(btScalar(h), 0, btScalar(h));
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      if (!bodies[i]) continue;
      const btTransform& T = bodies[i]->getCenterOfMassTransform();
      const btQuaternion q = T.getRotation();
      BodyState& b = s.bodies[i];
      b.position_m = eig(T.getOrigin());
      b.orientation = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
      b.velocity_m_per_s = eig(bodies[i]->getLinearVelocity());
      b.angular_velocity_rad_per_s = eig(bodies[i]->getAngularVelocity());
    }
    if (sim.options_.projection) {
      project_positions(s, 1);
      load(s);
    }
    const JawModel& m = sim.model_;
    for (std::size_t k = 0; k < m.planes.size(); ++k) {
      const Eigen::Vector3d n = sim.T_world_skull_.linear() * m.planes[k].normal_skull;
      sim.reactions_[k].force_N = n * (planes[k]->getAppliedImpulse() / h);
      sim.reactions_[k].torque_Nm.setZero();
    }
    for (std::size_t k = 0; k < m.hinges.size(); ++k) {
      Wrench& w = sim.reactions_[m.planes.size() + k];
      const BodyState& a = s.bodies[m.hinges[k].body_a];
      const Eigen::Vector3d pivot = sim.point_world({m.hinges[k].body_a,
                                                     m.bodies[m.hinges[k].body_a].T_skull_body.inverse() * m.hinges[k].pivot_skull_m});
      w.force_N = eig(feedback[k].m_appliedForceBodyA);
      w.torque_Nm = eig(feedback[k].m_appliedTorqueBodyA) + (a.position_m - pivot).cross(w.force_N);
    }
  }
};

// ------------------------------------------------------------------------------------------------------
// Reference integrator: classical RK4 on (p, q, v, ω) of every dynamic body with the constraint forces
// solved at acceleration level, G u̇ = −Ġu, then projection of positions (Gauss–Newton on g(q) = 0,
// mass-weighted) and velocities (G u = 0) after every step (spec §6, "Reference"). Hand-written because
// Bullet has no higher-order integrator; it is only used to score the Bullet settings.
struct Rk4Backend : JawSimulator::Backend, ConstraintKinematics {
  std::vector<char> touching;  // per plane: unilateral row in contact (in the active set)
  std::vector<Eigen::Vector3d> force, torque;

  explicit Rk4Backend(JawSimulator& s) : ConstraintKinematics(s) {}

  // u̇ at state s; fills λ (row forces) and the row owners.
  Eigen::VectorXd acceleration(const JawState& s, Eigen::VectorXd* lambda, Rows* rows_out) {
    const JawModel& m = sim.model_;
    const int n = static_cast<int>(dyn.size());
    sim.force_elements(s, force, torque);
    Eigen::VectorXd f(6 * n);
    for (int j = 0; j < n; ++j) {
      const Body& b = m.bodies[dyn[j]];
      const BodyState& st = s.bodies[dyn[j]];
      const Eigen::Matrix3d R = st.orientation.toRotationMatrix();
      const Eigen::Matrix3d Iw = world_inertia(b, R);
      const Eigen::Vector3d w = st.angular_velocity_rad_per_s;
      f.segment<3>(6 * j) = force[dyn[j]] + b.mass_kg * m.gravity_m_per_s2 - b.mass_kg * b.linear_damping_per_s * st.velocity_m_per_s;
      f.segment<3>(6 * j + 3) = torque[dyn[j]] - w.cross(Iw * w) - b.angular_damping_per_s * (Iw * w);
    }
    const Eigen::MatrixXd Minv = inverse_mass(s);
    const Eigen::VectorXd a0 = Minv * f;
    std::vector<char> with = touching;
    for (;;) {
      Rows r = rows(s, with);
      const Eigen::MatrixXd MJt = Minv * r.J.transpose();
      const Eigen::VectorXd lam = solve_schur(r.J * MJt, -r.bias - r.J * a0);
      // A unilateral row that would pull lets go (the most negative first), then the rest is re-solved.
      int pulling = -1;
      for (int i = 0; i < static_cast<int>(r.owner.size()); ++i)
        if (is_unilateral(r.owner[i]) && lam[i] < 0.0 && (pulling < 0 || lam[i] < lam[pulling])) pulling = i;
      if (pulling >= 0) {
        with[r.owner[pulling]] = 0;
        continue;
      }
      if (lambda) *lambda = lam;
      if (rows_out) *rows_out = std::move(r);
      return a0 + MJt * lam;
    }
  }

  void load(const JawState& s) override { touching = where(s, 1e-9); }

  void substep(JawState& s, double h) override {
    // Classical RK4: stage k_i = (velocities of the stage state, u̇ at it); the quaternion derivative
    // ½ [0, ω] ⊗ q uses each stage's own orientation. Each stage's constraint forces λ_i are kept: the
    // step's velocity change is h Σ b_i M⁻¹(f_i + G_iᵀλ_i) with b = (1/6, 1/3, 1/3, 1/6), so Σ b_i G_iᵀλ_i is
    // the constraint force the step applied.
    Eigen::VectorXd lam[4];
    Rows r[4];
    const Eigen::VectorXd a1 = acceleration(s, &lam[0], &r[0]);
    auto stage_rate = [&](const JawState& st, const JawState& base, const Eigen::VectorXd& udot, double hh) {
      JawState out = base;
      for (std::size_t j = 0; j < dyn.size(); ++j) {
        const BodyState& b0 = st.bodies[dyn[j]];
        BodyState& b = out.bodies[dyn[j]];
        b.position_m += hh * b0.velocity_m_per_s;
        const Eigen::Quaterniond wq(0.0, b0.angular_velocity_rad_per_s.x(), b0.angular_velocity_rad_per_s.y(),
                                    b0.angular_velocity_rad_per_s.z());
        b.orientation.coeffs() += 0.5 * hh * (wq * st.bodies[dyn[j]].orientation).coeffs();
        b.velocity_m_per_s += hh * udot.segment<3>(6 * j);
        b.angular_velocity_rad_per_s += hh * udot.segment<3>(6 * j + 3);
      }
      return out;
    };
    const JawState s2 = stage_rate(s, s, a1, 0.5 * h);
    const Eigen::VectorXd a2 = acceleration(s2, &lam[1], &r[1]);
    const JawState s3 = stage_rate(s2, s, a2, 0.5 * h);
    const Eigen::VectorXd a3 = acceleration(s3, &lam[2], &r[2]);
    const JawState s4 = stage_rate(s3, s, a3, h);
    const Eigen::VectorXd a4 = acceleration(s4, &lam[3], &r[3]);
    JawState next = s;
    next = stage_rate(s, next, a1, h / 6);
    next = stage_rate(s2, next, a2, h / 3);
    next = stage_rate(s3, next, a3, h / 3);
    next = stage_rate(s4, next, a4, h / 6);
    for (int b : dyn) next.bodies[b].orientation.normalize();

    // Projection: positions onto g = 0 (unilateral rows where they penetrate; no momentum change), then
    // velocities onto G u = 0 (unilateral rows only against approach: an inelastic impact, impulse μ).
    const std::vector<char> hit = project_positions(next, 3);
    Rows rv;
    Eigen::VectorXd impulse;
    project_velocities(next, hit, rv, impulse);
    // Reported reaction = the constraint impulse of the whole step over h: the RK4-weighted stage forces
    // plus the projection impulse μ/h. A contact that the stages leave out (apart at the step start) but
    // that stops the approach at the end of the step is reported with the force it applied.
    clear_reactions();
    const JawState* stage_state[4] = {&s, &s2, &s3, &s4};
    const double weight[4] = {1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6};
    for (int i = 0; i < 4; ++i) accumulate_reactions(r[i], lam[i], *stage_state[i], weight[i]);
    accumulate_reactions(rv, impulse, next, 1.0 / h);
    next.time_s = s.time_s;
    s = next;
    touching = where(s, 1e-9);
    for (std::size_t k = 0; k < touching.size(); ++k) touching[k] = touching[k] || hit[k];
  }
};

// ------------------------------------------------------------------------------------------------------
// Linearised backward Euler with velocity-level constraints (spec §6 "Production", Anitescu–Potra /
// Stewart–Trinkle time stepping):
//   (M − h D − h² K) u⁺ − Gᵀλ = M u + h f(q, u),
//   G_bil u⁺ = −β/h g_bil,   0 ≤ λ_u ⊥ G_u u⁺ + (g_u > 0 ? g_u/h : β/h g_u) ≥ 0,   q⁺ = q ⊕ h u⁺,
// with K = ∂f/∂q and D = ∂f/∂u of the muscles, strands and body damping (λ are impulses). The mixed LCP in
// λ, (G A⁻¹ Gᵀ) λ − (target − G A⁻¹ rhs) = w, is solved by Bullet's Dantzig MLCP solver; if it reports
// failure, by an active-set solve of the same system. The element stiffness ignores the rotation of the
// lever arms (the "geometric" torque terms), a common simplification that keeps K symmetric.
struct ImplicitBackend : JawSimulator::Backend, ConstraintKinematics {
  btDantzigSolver lcp;
  std::vector<Eigen::Vector3d> force, torque;

  explicit ImplicitBackend(JawSimulator& s) : ConstraintKinematics(s) {}

  void load(const JawState&) override {}

  // Adds the linearisation of one axial element (tension F along ê = (a − b)/l) to K and D.
  void add_element(const JawState& s, const Attachment& A, const Attachment& B, double F, double dF_dl,
                   double dF_drate, Eigen::MatrixXd& K, Eigen::MatrixXd& D) const {
    const JawModel& m = sim.model_;
    auto world = [&](const Attachment& x) {
      return m.bodies[x.body].fixed ? Eigen::Vector3d(sim.T_world_ground_[x.body] * x.point_body_m)
                                    : Eigen::Vector3d(s.bodies[x.body].position_m + s.bodies[x.body].orientation * x.point_body_m);
    };
    const Eigen::Vector3d a = world(A), b = world(B);
    const double l = (a - b).norm();
    if (!(l > 1e-9)) return;
    const Eigen::Vector3d e = (a - b) / l;
    const Eigen::Matrix3d ee = e * e.transpose();
    const Eigen::Matrix3d Kp = dF_dl * ee + (F / l) * (Eigen::Matrix3d::Identity() - ee);  // δf_b = Kp (δa − δb)
    const Eigen::Matrix3d Kd = dF_drate * ee;
    // Point Jacobians on the body twist: δa = [I, −[r_a]×] δx_A.
    auto jac = [&](const Attachment& x, const Eigen::Vector3d& at) {
      Eigen::Matrix<double, 3, 6> J;
      const Eigen::Vector3d r = at - s.bodies[x.body].position_m;
      J << Eigen::Matrix3d::Identity(), -(Eigen::Matrix3d() << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0).finished();
      return J;
    };
    const int ja = m.bodies[A.body].fixed ? -1 : slot[A.body], jb = m.bodies[B.body].fixed ? -1 : slot[B.body];
    const Eigen::Matrix<double, 3, 6> Ja = ja >= 0 ? jac(A, a) : Eigen::Matrix<double, 3, 6>::Zero();
    const Eigen::Matrix<double, 3, 6> Jb = jb >= 0 ? jac(B, b) : Eigen::Matrix<double, 3, 6>::Zero();
    // f_b = +F ê, f_a = −F ê:  ∂(J_bᵀ f_b)/∂x = J_bᵀ Kp (J_a δx_A − J_b δx_B), and the opposite for a.
    for (const auto& [M3, out] : {std::pair<const Eigen::Matrix3d&, Eigen::MatrixXd&>{Kp, K},
                                  std::pair<const Eigen::Matrix3d&, Eigen::MatrixXd&>{Kd, D}}) {
      if (jb >= 0) {
        out.block<6, 6>(6 * jb, 6 * jb) -= Jb.transpose() * M3 * Jb;
        if (ja >= 0) out.block<6, 6>(6 * jb, 6 * ja) += Jb.transpose() * M3 * Ja;
      }
      if (ja >= 0) {
        out.block<6, 6>(6 * ja, 6 * ja) -= Ja.transpose() * M3 * Ja;
        if (jb >= 0) out.block<6, 6>(6 * ja, 6 * jb) += Ja.transpose() * M3 * Jb;
      }
    }
  }

  void substep(JawState& s, double h) override {
    const JawModel& m = sim.model_;
    const int n = static_cast<int>(dyn.size());
    sim.force_elements(s, force, torque);
    Eigen::VectorXd f(6 * n), u(6 * n);
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(6 * n, 6 * n), K = M, D = M;
    for (int j = 0; j < n; ++j) {
      const Body& b = m.bodies[dyn[j]];
      const BodyState& st = s.bodies[dyn[j]];
      const Eigen::Matrix3d R = st.orientation.toRotationMatrix();
      const Eigen::Matrix3d Iw = world_inertia(b, R);
      const Eigen::Vector3d w = st.angular_velocity_rad_per_s;
      M.block<3, 3>(6 * j, 6 * j) = b.mass_kg * Eigen::Matrix3d::Identity();
      M.block<3, 3>(6 * j + 3, 6 * j + 3) = Iw;
      D.block<3, 3>(6 * j, 6 * j) -= b.mass_kg * b.linear_damping_per_s * Eigen::Matrix3d::Identity();
      D.block<3, 3>(6 * j + 3, 6 * j + 3) -= b.angular_damping_per_s * Iw;
      f.segment<3>(6 * j) = force[dyn[j]] + b.mass_kg * m.gravity_m_per_s2;
      f.segment<3>(6 * j + 3) = torque[dyn[j]] - w.cross(Iw * w);
      u.segment<3>(6 * j) = st.velocity_m_per_s;
      u.segment<3>(6 * j + 3) = w;
    }
    // f(q, u) includes the body damping D_body u; the linearisation f(q⁺, u⁺) ≈ f + h K u⁺ + D (u⁺ − u)
    // then gives the right-hand side M u + h (f − D u) with D the total (body + element) damping.
    f += D * u;
    for (std::size_t i = 0; i < m.muscles.size(); ++i) {
      const MuscleElement& e = m.muscles[i];
      if (sim.forces_N_[i] <= 0.0) continue;  // slack (tension-only): no stiffness
      const muscle::Tension t = muscle::tension(e.params, s.activations[i], sim.lengths_m_[i],
                                                rate(s, e.origin, e.insertion), sim.passive_scale_[i]);
      add_element(s, e.origin, e.insertion, sim.forces_N_[i], t.dforce_dlength_N_per_m, t.dforce_drate_Ns_per_m, K, D);
    }
    for (std::size_t i = 0; i < m.strands.size(); ++i) {
      const Strand& st = m.strands[i];
      if (st.tension_only && sim.strand_forces_N_[i] <= 0.0) continue;  // slack ligament: no stiffness
      add_element(s, st.a, st.b, sim.strand_forces_N_[i], st.stiffness_N_per_m, st.damping_Ns_per_m, K, D);
    }
    const Eigen::MatrixXd A = M - h * D - h * h * K;
    const Eigen::VectorXd rhs = M * u + h * (f - D * u);
    const Eigen::PartialPivLU<Eigen::MatrixXd> lu(A);
    const Rows r = rows(s, std::vector<char>(m.planes.size(), 1));
    const int rows_n = static_cast<int>(r.owner.size());
    const Eigen::MatrixXd AinvGt = lu.solve(r.J.transpose());
    const Eigen::VectorXd u_free = lu.solve(rhs);
    const Eigen::MatrixXd S = r.J * AinvGt;
    Eigen::VectorXd target(rows_n);
    const double beta = sim.options_.erp;
    for (int i = 0; i < rows_n; ++i)
      target[i] = is_unilateral(r.owner[i]) && r.g[i] > 0.0 ? -r.g[i] / h : -beta * r.g[i] / h;
    const Eigen::VectorXd b = target - r.J * u_free;
    Eigen::VectorXd lambda = solve_mlcp(S, b, r);
    const Eigen::VectorXd u_next = u_free + AinvGt * lambda;
    for (int j = 0; j < n; ++j) {
      BodyState& st = s.bodies[dyn[j]];
      st.velocity_m_per_s = u_next.segment<3>(6 * j);
      st.angular_velocity_rad_per_s = u_next.segment<3>(6 * j + 3);
      st.position_m += h * st.velocity_m_per_s;
      st.orientation = (exp_map(h * st.angular_velocity_rad_per_s) * st.orientation).normalized();
    }
    clear_reactions();
    accumulate_reactions(r, lambda / h, s);
    if (sim.options_.projection) project_positions(s, 1);
  }

  double rate(const JawState& s, const Attachment& A, const Attachment& B) const {
    const JawModel& m = sim.model_;
    auto pos = [&](const Attachment& x) {
      return m.bodies[x.body].fixed ? Eigen::Vector3d(sim.T_world_ground_[x.body] * x.point_body_m)
                                    : Eigen::Vector3d(s.bodies[x.body].position_m + s.bodies[x.body].orientation * x.point_body_m);
    };
    auto vel = [&](const Attachment& x) {
      if (m.bodies[x.body].fixed) return Eigen::Vector3d::Zero().eval();
      const BodyState& b = s.bodies[x.body];
      return Eigen::Vector3d(b.velocity_m_per_s + b.angular_velocity_rad_per_s.cross(b.orientation * x.point_body_m));
    };
    const Eigen::Vector3d d = pos(A) - pos(B);
    const double l = d.norm();
    return l > 1e-9 ? (d / l).dot(vel(A) - vel(B)) : 0.0;
  }

  // (S λ − b) = w, λ_bil free, λ_u ≥ 0 ⊥ w_u ≥ 0: Bullet's Dantzig solver (single precision), else an
  // active-set solve in double precision.
  Eigen::VectorXd solve_mlcp(const Eigen::MatrixXd& S, const Eigen::VectorXd& b, const Rows& r) {
    const int k = static_cast<int>(b.size());
    Eigen::VectorXd lambda = Eigen::VectorXd::Zero(k);
    if (k == 0) return lambda;
    btMatrixXu A(k, k);
    btVectorXu bb(k), x(k), lo(k), hi(k);
    btAlignedObjectArray<int> dependency;
    dependency.resize(k, -1);
    for (int i = 0; i < k; ++i) {
      for (int j = 0; j < k; ++j) A.setElem(i, j, btScalar(S(i, j)));
      bb[i] = btScalar(b[i]);
      x[i] = 0;
      lo[i] = is_unilateral(r.owner[i]) ? btScalar(0) : -SIMD_INFINITY;
      hi[i] = SIMD_INFINITY;
    }
    if (lcp.solveMLCP(A, bb, x, lo, hi, dependency, 100)) {
      for (int i = 0; i < k; ++i) lambda[i] = x[i];
      if (lambda.allFinite()) return lambda;
    }
    std::vector<char> on(k, 1);
    for (int pass = 0; pass <= k; ++pass) {
      std::vector<int> idx;
      for (int i = 0; i < k; ++i)
        if (on[i]) idx.push_back(i);
      Eigen::MatrixXd Ss(idx.size(), idx.size());
      Eigen::VectorXd bs(idx.size());
      for (std::size_t i = 0; i < idx.size(); ++i) {
        bs[i] = b[idx[i]];
        for (std::size_t j = 0; j < idx.size(); ++j) Ss(i, j) = S(idx[i], idx[j]);
      }
      const Eigen::VectorXd ls = solve_schur(Ss, bs);
      lambda.setZero();
      int worst = -1;
      for (std::size_t i = 0; i < idx.size(); ++i) {
        lambda[idx[i]] = ls[i];
        if (is_unilateral(r.owner[idx[i]]) && ls[i] < 0.0 && (worst < 0 || ls[i] < lambda[worst])) worst = idx[i];
      }
      if (worst < 0) break;
      on[worst] = 0;
    }
    return lambda;
  }
};

// ------------------------------------------------------------------------------------------------------

JawSimulator::JawSimulator(const JawModel& model, SimOptions options)
    : model_(model), options_(options), excitations_(model.muscle_names(), model.groups) {
  if (!(options_.max_substep_s > 0.0)) throw Error("max_substep_s must be > 0");
  if (options_.iterations < 1) throw Error("iterations must be ≥ 1");
  const Eigen::Vector3d& c = model_.head_pivot_skull_m;
  T_world_skull_ = Eigen::Translation3d(c) * Eigen::AngleAxisd(options_.head_rotation_rad, Eigen::Vector3d::UnitX()) *
                   Eigen::Translation3d(-c);
  passive_scale_ = Eigen::VectorXd::Ones(static_cast<Eigen::Index>(model_.muscles.size()));
  forces_N_ = lengths_m_ = Eigen::VectorXd::Zero(passive_scale_.size());
  strand_forces_N_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model_.strands.size()));
  reactions_.resize(model_.planes.size() + model_.hinges.size());
  external_.resize(model_.bodies.size());
  state_.activations = Eigen::VectorXd::Zero(passive_scale_.size());
  for (const Body& b : model_.bodies) {
    const Eigen::Isometry3d head = b.follows_head ? T_world_skull_ : Eigen::Isometry3d::Identity();
    const Eigen::Isometry3d T = head * b.T_skull_body;
    T_world_ground_.push_back(T);
    BodyState s;
    s.position_m = T.translation();
    s.orientation = Eigen::Quaterniond(T.linear());
    state_.bodies.push_back(s);
  }
  if (options_.solver == Solver::kReferenceRK4)
    backend_ = std::make_unique<Rk4Backend>(*this);
  else if (options_.solver == Solver::kImplicit)
    backend_ = std::make_unique<ImplicitBackend>(*this);
  else
    backend_ = std::make_unique<BulletBackend>(*this);
  backend_->load(state_);
  std::vector<Eigen::Vector3d> f, t;
  force_elements(state_, f, t);
}

JawSimulator::~JawSimulator() = default;

void JawSimulator::set_passive_scale(const std::string& name, double scale) {
  if (!(scale >= 0.0 && std::isfinite(scale))) {
    ErrorContext c;
    c.field = name;
    throw Error("passive scale must be ≥ 0", c);
  }
  for (int m : excitations_.resolve(name)) passive_scale_[m] = scale;
}

void JawSimulator::set_external_wrench(int body, const Eigen::Vector3d& force_N, const Eigen::Vector3d& torque_Nm) {
  ErrorContext c;
  c.field = "external_wrench";
  c.element = body;
  if (body < 0 || body >= static_cast<int>(model_.bodies.size()) || model_.bodies[body].fixed)
    throw Error("not a dynamic body index", c);
  if (!force_N.allFinite() || !torque_Nm.allFinite()) throw Error("wrench must be finite", c);
  external_[body] = {force_N, torque_Nm};
}

void JawSimulator::set_state(const JawState& state) {
  if (state.bodies.size() != state_.bodies.size() || state.activations.size() != state_.activations.size())
    throw Error("state does not match the model (body or muscle count)");
  state_ = state;
  backend_->load(state_);
  reported_stale_ = true;
}

std::vector<std::string> JawSimulator::constraint_names() const {
  std::vector<std::string> out;
  for (const PlaneConstraint& p : model_.planes) out.push_back(p.name);
  for (const Hinge& h : model_.hinges) out.push_back(h.name);
  return out;
}

Eigen::Isometry3d JawSimulator::T_world_body(int body) const {
  const BodyState& b = state_.bodies.at(static_cast<std::size_t>(body));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = b.orientation.toRotationMatrix();
  T.translation() = b.position_m;
  return T;
}

Eigen::Isometry3d JawSimulator::T_world_link(int body) const {
  const Body& b = model_.bodies.at(static_cast<std::size_t>(body));
  if (b.fixed) return T_world_ground_[body] * b.T_skull_link;
  return T_world_body(body) * b.T_skull_body.inverse() * b.T_skull_link;
}

namespace {
Eigen::Vector3d point_of(const JawState& s, const Attachment& a) {
  const BodyState& b = s.bodies[a.body];
  return b.position_m + b.orientation * a.point_body_m;
}
Eigen::Vector3d velocity_of(const JawState& s, const Attachment& a) {
  const BodyState& b = s.bodies[a.body];
  return b.velocity_m_per_s + b.angular_velocity_rad_per_s.cross(b.orientation * a.point_body_m);
}
}  // namespace

Eigen::Vector3d JawSimulator::point_world(const Attachment& a) const { return point_of(state_, a); }
Eigen::Vector3d JawSimulator::velocity_world(const Attachment& a) const { return velocity_of(state_, a); }

Eigen::Vector3d JawSimulator::lower_incisor_skull_m() const {
  return T_world_skull_.inverse() * point_world(model_.lower_incisor);
}
Eigen::Vector3d JawSimulator::hyoid_tip_world_m() const { return point_world(model_.hyoid_tip); }
double JawSimulator::interincisal_gap_m() const {
  return (lower_incisor_skull_m() - model_.upper_incisor_skull_m).norm();
}

double JawSimulator::bite_distance_m() const {
  for (const PlaneConstraint& p : model_.planes)
    if (p.name == "bite") return p.normal_skull.dot(T_world_skull_.inverse() * point_world(p.point) - p.plane_point_skull_m);
  return 0.0;
}

double JawSimulator::constraint_violation_m() const {
  double v = 0.0;
  for (const PlaneConstraint& p : model_.planes) {
    const double g = p.normal_skull.dot(T_world_skull_.inverse() * point_world(p.point) - p.plane_point_skull_m);
    v = std::max(v, p.unilateral ? std::max(-g, 0.0) : std::fabs(g));
  }
  for (const Hinge& h : model_.hinges) {
    const Eigen::Vector3d a = point_world({h.body_a, model_.bodies[h.body_a].T_skull_body.inverse() * h.pivot_skull_m});
    const Eigen::Vector3d b = point_world({h.body_b, model_.bodies[h.body_b].T_skull_body.inverse() * h.pivot_skull_m});
    v = std::max(v, (a - b).norm());
  }
  return v;
}

double JawSimulator::mechanical_energy_J() const {
  double e = 0.0;
  for (std::size_t i = 0; i < model_.bodies.size(); ++i) {
    const Body& b = model_.bodies[i];
    if (b.fixed) continue;
    const BodyState& s = state_.bodies[i];
    const Eigen::Vector3d w_body = s.orientation.inverse() * s.angular_velocity_rad_per_s;
    e += 0.5 * b.mass_kg * s.velocity_m_per_s.squaredNorm() +
         0.5 * w_body.dot(b.principal_inertia_kg_m2.cwiseProduct(w_body)) - b.mass_kg * model_.gravity_m_per_s2.dot(s.position_m);
  }
  for (const Strand& st : model_.strands) {
    const double l = (point_world(st.a) - point_world(st.b)).norm();
    if (st.tension_only && l <= st.rest_length_m) continue;
    e += 0.5 * st.stiffness_N_per_m * (l - st.rest_length_m) * (l - st.rest_length_m);
  }
  return e;
}

void JawSimulator::refresh_reported() const {
  if (!reported_stale_) return;
  std::vector<Eigen::Vector3d> f, t;
  force_elements(state_, f, t);
  reported_stale_ = false;
}

void JawSimulator::force_elements(const JawState& s, std::vector<Eigen::Vector3d>& force_N,
                                  std::vector<Eigen::Vector3d>& torque_Nm) const {
  force_N.resize(model_.bodies.size());
  torque_Nm.resize(model_.bodies.size());
  for (std::size_t i = 0; i < external_.size(); ++i) force_N[i] = external_[i].force_N, torque_Nm[i] = external_[i].torque_Nm;
  // Force f at attachment a: f on the body, (a − p) × f about its COM; nothing for ground bodies.
  auto apply = [&](const Attachment& a, const Eigen::Vector3d& at, const Eigen::Vector3d& f) {
    if (model_.bodies[a.body].fixed) return;
    force_N[a.body] += f;
    torque_Nm[a.body] += (at - s.bodies[a.body].position_m).cross(f);
  };
  // Body rotations once per evaluation (a matrix–vector product per point instead of a quaternion one).
  std::vector<Eigen::Matrix3d> R(model_.bodies.size());
  for (std::size_t i = 0; i < R.size(); ++i) R[i] = s.bodies[i].orientation.toRotationMatrix();
  auto world_point = [&](const Attachment& a) {
    return model_.bodies[a.body].fixed ? Eigen::Vector3d(T_world_ground_[a.body] * a.point_body_m)
                                       : Eigen::Vector3d(s.bodies[a.body].position_m + R[a.body] * a.point_body_m);
  };
  auto world_velocity = [&](const Attachment& a) {
    const BodyState& b = s.bodies[a.body];
    return model_.bodies[a.body].fixed
               ? Eigen::Vector3d::Zero().eval()
               : Eigen::Vector3d(b.velocity_m_per_s + b.angular_velocity_rad_per_s.cross(R[a.body] * a.point_body_m));
  };
  degenerate_ = 0;
  for (std::size_t i = 0; i < model_.muscles.size(); ++i) {
    const MuscleElement& m = model_.muscles[i];
    const Eigen::Vector3d a = world_point(m.origin), b = world_point(m.insertion);
    const double l = (a - b).norm();
    lengths_m_[i] = l;
    if (!(l > 1e-9)) {  // ê undefined (spec §12): no force, flagged
      forces_N_[i] = 0.0;
      ++degenerate_;
      continue;
    }
    const Eigen::Vector3d e = (a - b) / l;
    const double rate = e.dot(world_velocity(m.origin) - world_velocity(m.insertion));
    // Tension-only: a muscle cannot push.
    const double F = std::max(0.0, muscle::tension(m.params, s.activations[i], l, rate, passive_scale_[i]).force_N);
    forces_N_[i] = F;
    apply(m.origin, a, -F * e);
    apply(m.insertion, b, F * e);
  }
  for (std::size_t i = 0; i < model_.strands.size(); ++i) {
    const Strand& st = model_.strands[i];
    const Eigen::Vector3d a = world_point(st.a), b = world_point(st.b);
    const double l = (a - b).norm();
    if (!(l > 1e-9)) continue;
    if (st.tension_only && l <= st.rest_length_m) {  // a slack ligament or length limit carries nothing
      strand_forces_N_[i] = 0.0;
      continue;
    }
    const Eigen::Vector3d e = (a - b) / l;
    double F = st.stiffness_N_per_m * (l - st.rest_length_m) +
               st.damping_Ns_per_m * e.dot(world_velocity(st.a) - world_velocity(st.b));
    if (st.tension_only) F = std::max(0.0, F);  // taut, but shortening fast enough to go slack
    strand_forces_N_[i] = F;
    apply(st.a, a, -F * e);
    apply(st.b, b, F * e);
  }
}

void JawSimulator::step(double dt_s) {
  if (!(dt_s > 0.0 && std::isfinite(dt_s))) throw Error("step dt_s must be positive and finite");
  const int n = std::max(1, static_cast<int>(std::ceil(dt_s / options_.max_substep_s - 1e-9)));
  const double h = dt_s / n;
  reported_stale_ = true;  // the sub-steps evaluate the force elements at their own states
  const Eigen::VectorXd& e = excitations_.values();
  for (int k = 0; k < n; ++k) {
    if (options_.activation_dynamics) {
      for (Eigen::Index i = 0; i < e.size(); ++i) {
        const double a = state_.activations[i];
        state_.activations[i] = std::clamp(a + h * muscle::activation_rate_per_s(model_.muscles[i].params, e[i], a), 0.0, 1.0);
      }
    } else {
      state_.activations = e;
    }
    backend_->substep(state_, h);
    state_.time_s += h;
    check_finite();
  }
}

void JawSimulator::check_finite() const {
  for (std::size_t i = 0; i < state_.bodies.size(); ++i) {
    const BodyState& b = state_.bodies[i];
    if (!b.position_m.allFinite() || !b.velocity_m_per_s.allFinite() || !b.angular_velocity_rad_per_s.allFinite() ||
        !b.orientation.coeffs().allFinite()) {
      ErrorContext c;
      c.field = model_.bodies[i].name;
      c.element = static_cast<long>(i);
      throw Error("simulation diverged (non-finite state) at t = " + std::to_string(state_.time_s) +
                      " s; reduce the step or max_substep_s",
                  c);
    }
  }
}

}  // namespace tessera::rigid
