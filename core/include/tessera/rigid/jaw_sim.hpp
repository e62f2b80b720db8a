// JawSimulator — forward dynamics of a JawModel under muscle excitations (spec jaw-larynx-rigid-muscle §6).
//
// Model/state split (like mjModel/mjData): the JawModel is immutable; JawState is everything a step
// changes (body poses and velocities, muscle activations, time). Three integrators behind one interface:
//  - Bullet: btDiscreteDynamicsWorld, semi-implicit Euler with velocity-level constraints.
//    The TMJ and bite constraints are one-row Bullet constraints (bilateral / unilateral λ ≥ 0), the
//    cricothyroid a btHingeConstraint; the constraint problem is solved by Bullet's MLCP solver with its
//    Dantzig or Lemke back end, or by its sequential-impulse (projected Gauss–Seidel) solver; optionally
//    (default) followed by a mass-weighted projection of the positions onto the constraints. Muscles and
//    strands are applied as point forces before every sub-step (explicit), so a step of dt_s is split
//    into ⌈dt_s / max_substep_s⌉ sub-steps.
//  - Reference: explicit RK4 on the Newton–Euler equations with acceleration-level constraint forces
//    (M u̇ = f + Gᵀλ, G u̇ = −Ġu) and position/velocity projection after every step; the unilateral bite
//    row is in the active set while it touches and its λ stays ≥ 0, an arrival is an inelastic impact.
//  - Implicit: linearised backward Euler on the velocities with the muscle/strand/damping Jacobians and
//    velocity-level constraints (the spec's production scheme), the mixed LCP solved by Bullet's Dantzig
//    MLCP solver (max_substep_s bounds its step as for Bullet).
// Frames: world = skull frame S with the head upright; with a head rotation θ (spec §7) the skull-fixed
// geometry and the mandible's start pose are turned about the head pivot by θ about +x (backward = chin
// up, θ > 0), the sternum stays; gravity stays −z in the world.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "tessera/muscle/excitation.hpp"
#include "tessera/rigid/jaw_model.hpp"

namespace tessera::rigid {

enum class Solver { kSequentialImpulse, kDantzig, kLemke, kReferenceRK4, kImplicit };
// "pgs", "dantzig", "lemke", "rk4", "implicit"
Solver parse_solver(const std::string& name, const std::string& field);
const char* solver_name(Solver s);

struct SimOptions {
  Solver solver = Solver::kDantzig;
  // Bullet: sub-step bound; RK4: the step is split the same way. 0.5 ms is stable for the shipped tasks
  // (same trajectories as 0.25 ms); a muscle group switched from rest to 100 % at once (openers, hyoid
  // elevators or depressors), or openers that slam the jaw into the closers' length limits, need ≤ 0.25-0.3 ms
  // with Bullet's explicit force elements (bench_jaw_solver §3),
  // at half the speed; the implicit solver is stable to 20 ms.
  double max_substep_s = 0.5e-3;
  int iterations = 50;                 // Bullet solver iterations (PGS sweeps; MLCP fallback)
  double erp = 0.2;                    // Bullet constraint stabilisation β (error reduction per step)
  bool projection = true;              // Bullet: project positions onto the constraints after each sub-step
  // Bullet constraint force mixing ε (m_globalCfm): ε/h on the diagonal of the constraint problem. The
  // three dental contacts together with the TMJ rows are statically indeterminate; ε = 1e-6 (a row
  // compliance ε/h² ≈ 4·10⁻¹² m/N at h = 0.5 ms, i.e. still rigid) makes the MLCP solution unique, so the
  // reaction splits symmetrically between the molars. PGS converges to it only slowly (its split stays
  // sweep-order dependent).
  double cfm = 1e-6;
  double head_rotation_rad = 0.0;      // backward (extension) > 0
  bool activation_dynamics = false;    // Zajac first-order activation; off: activation = excitation
};

struct BodyState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // COM, world
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // principal frame → world
  Eigen::Vector3d velocity_m_per_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity_rad_per_s = Eigen::Vector3d::Zero();  // world
};

struct JawState {
  double time_s = 0.0;
  std::vector<BodyState> bodies;  // one per model body (ground bodies hold their fixed pose)
  Eigen::VectorXd activations;    // per muscle
};

// Reaction of one constraint on its (first) dynamic body, at the constraint point, world frame: the
// constraint impulse of the last sub-step over its length h (Bullet: the solver's applied impulse; RK4:
// the RK4-weighted stage forces plus the projection impulse; implicit: the MLCP impulse).
struct Wrench {
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_Nm = Eigen::Vector3d::Zero();  // about the constraint point
};

class JawSimulator {
 public:
  JawSimulator(const JawModel& model, SimOptions options = {});
  ~JawSimulator();
  JawSimulator(const JawSimulator&) = delete;
  JawSimulator& operator=(const JawSimulator&) = delete;

  // Excitation inputs by muscle name ("r_AT"), pair ("AT") or group ("closers").
  muscle::Excitations& excitations() { return excitations_; }
  // Passive-tension scale s_p for a muscle/pair/group (the wide-gape task reduces the closers').
  void set_passive_scale(const std::string& name, double scale);
  // External force (world frame, at the COM) and torque on a dynamic body, e.g. a food bolus or the
  // tongue's reaction; held until changed. Throws tessera::Error for a ground body or non-finite input.
  void set_external_wrench(int body, const Eigen::Vector3d& force_N, const Eigen::Vector3d& torque_Nm);

  // Advances by dt_s (> 0). Throws tessera::Error if the state becomes non-finite.
  void step(double dt_s);

  const JawModel& model() const { return model_; }
  const SimOptions& options() const { return options_; }
  const JawState& state() const { return state_; }
  void set_state(const JawState& state);
  double time_s() const { return state_.time_s; }

  Eigen::Isometry3d T_world_skull() const { return T_world_skull_; }
  Eigen::Isometry3d T_world_body(int body) const;  // COM principal frame (ground bodies: their pose)
  Eigen::Isometry3d T_world_link(int body) const;  // the URDF link frame, for tf (skull → mandible, …)
  Eigen::Vector3d point_world(const Attachment& a) const;
  Eigen::Vector3d velocity_world(const Attachment& a) const;
  Eigen::Vector3d lower_incisor_skull_m() const;  // lower mid-incisor in the skull frame S
  Eigen::Vector3d hyoid_tip_world_m() const;
  double interincisal_gap_m() const;              // |lower − upper mid-incisor|
  double bite_distance_m() const;                 // signed g_b (≥ 0 apart, < 0 penetrating)
  double constraint_violation_m() const;          // max |g| of the bilateral rows and max(−g_b, 0)

  // Muscle tensions and lengths, strand forces at the current state (evaluated on first use after a step).
  const Eigen::VectorXd& muscle_forces_N() const { return refresh_reported(), forces_N_; }
  const Eigen::VectorXd& muscle_lengths_m() const { return refresh_reported(), lengths_m_; }
  const Eigen::VectorXd& strand_forces_N() const { return refresh_reported(), strand_forces_N_; }
  // One per model plane (tmj_right, tmj_left, fossa_right, fossa_left, bite, bite_molar_right, bite_molar_left)
  // then one per hinge.
  const std::vector<Wrench>& constraint_reactions() const { return reactions_; }
  std::vector<std::string> constraint_names() const;
  // Muscles whose origin and insertion met (force set to zero) in the last force evaluation.
  int degenerate_muscles() const { return refresh_reported(), degenerate_; }
  // Kinetic + gravitational + strand energy (muscle work is not stored energy).
  double mechanical_energy_J() const;

  // Generalised forces of muscles, strands and external wrenches on every body at `state` (world force
  // and torque about the COM); leaves the muscle forces/lengths at `state` in the reported values. Used by
  // every integrator.
  void force_elements(const JawState& state, std::vector<Eigen::Vector3d>& force_N,
                      std::vector<Eigen::Vector3d>& torque_Nm) const;

  struct Backend;

 private:
  void check_finite() const;  // throws tessera::Error naming the first non-finite body
  void refresh_reported() const;  // force elements at state_ if a step or set_state made them stale

  const JawModel& model_;
  SimOptions options_;
  muscle::Excitations excitations_;
  Eigen::VectorXd passive_scale_;
  Eigen::Isometry3d T_world_skull_;
  std::vector<Eigen::Isometry3d> T_world_ground_;  // per body, for ground bodies
  JawState state_;
  mutable Eigen::VectorXd forces_N_, lengths_m_, strand_forces_N_;
  mutable bool reported_stale_ = false;
  std::vector<Wrench> external_;  // per body, world frame, torque about the COM
  std::vector<Wrench> reactions_;
  mutable int degenerate_ = 0;
  std::unique_ptr<Backend> backend_;
  friend struct BulletBackend;
  friend struct ConstraintKinematics;
  friend struct ImplicitBackend;
  friend struct Rk4Backend;
};

}  // namespace tessera::rigid
