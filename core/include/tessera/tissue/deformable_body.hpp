// tessera::tissue::DeformableBody — what every soft-tissue model offers to the rest of the toolkit.
//
// Collision, contact, fluid coupling, rendering and the ROS nodes talk to tissue only through this
// interface. A concrete model keeps its immutable parameters (rest mesh, material, boundary
// conditions) in a model type and what a step changes (positions, velocities) in a state type; this
// interface exposes the state read-only and the inputs a step consumes.
#pragma once

#include <Eigen/Core>
#include <string_view>
#include <vector>

#include "tessera/mesh/tet_mesh.hpp"

namespace tessera::tissue {

// Per-step diagnostics (solver effort and health), reported by step().
struct StepReport {
  int iterations = 0;      // linear-solver (or Newton) iterations used
  double residual = 0.0;   // final relative residual
  int inverted_elements = 0;
};

class DeformableBody {
 public:
  virtual ~DeformableBody() = default;

  virtual std::string_view model_name() const = 0;

  // Advances the state by dt_s with the current external forces and boundary conditions.
  // Throws tessera::Error (never returns NaN state) if the step fails.
  virtual StepReport step(double dt_s) = 0;
  // Restores the rest state (positions = rest, velocities = 0, external forces cleared).
  virtual void reset() = 0;

  // Current node positions [m] and velocities [m/s], world frame, 3 × num_nodes.
  virtual const Eigen::Matrix3Xd& positions_m() const = 0;
  virtual const Eigen::Matrix3Xd& velocities_m_s() const = 0;
  virtual const mesh::TetMesh& rest_mesh() const = 0;

  // External nodal forces [N], 3 × num_nodes, held until replaced (contact, fluid pressure, grasp).
  virtual void set_external_forces(const Eigen::Matrix3Xd& force_N) = 0;
  // Linearisation of those forces at the current state, for the listed nodes (contact): over the
  // next step node i sees f_i − K_i (x_i − x_i⁰) − D_i (ẋ_i − ẋ_i⁰), with 3×3 blocks
  // K_i = −∂f_i/∂x_i [N/m] and D_i = −∂f_i/∂ẋ_i [N·s/m] (symmetric, ≥ 0). An implicit integrator puts
  // them in its system matrix (tongue paper eq. 3: external forces linearised like the elastic ones),
  // so a stiff contact stays stable; an explicit one must refuse blocks beyond its stability bound.
  // Held until replaced (an empty list clears them); reset() clears them. Sizes that differ, a node
  // out of range or a non-finite block are an Error naming the node.
  virtual void set_external_stiffness(const std::vector<int>& nodes, const std::vector<Eigen::Matrix3d>& stiffness_N_m,
                                      const std::vector<Eigen::Matrix3d>& damping_N_s_m) = 0;
  // The static compliance of the body at rest: the 3×3 blocks C_ij = ∂u_i/∂f_j [m/N] of the
  // equilibrium displacement of node i under a force on node j, K(X)⁻¹ restricted to `nodes` (3k × 3k,
  // block (a, b) at rows 3a…3a+2, columns 3b…3b+2; zero on Dirichlet DOFs), K(X) the elastic stiffness
  // at the rest configuration. The contact's local model between tissue updates uses it
  // (collide/penalty_contact.hpp). Not const (a body may factorise K(X) and cache columns on first
  // use): call it from the thread that steps the body. Error for a node out of range or a singular
  // K(X) (a body without Dirichlet support).
  virtual Eigen::MatrixXd static_compliance_m_N(const std::vector<int>& nodes) = 0;

  // Boundary surface: triangles index into surface_nodes(), whose entries are node indices.
  virtual const Eigen::Matrix3Xi& surface_triangles() const = 0;
  virtual const std::vector<int>& surface_nodes() const = 0;

  // Energies for conservation checks [J].
  virtual double kinetic_energy_J() const = 0;
  virtual double elastic_energy_J() const = 0;
};

}  // namespace tessera::tissue
