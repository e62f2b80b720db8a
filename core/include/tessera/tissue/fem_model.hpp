// tessera::tissue::FemModel — the immutable part of a tetrahedral FEM tissue body (cf. mjModel).
//
// Built once from a rest TetMesh and a FemSpec: per-element rest shape gradients and quadrature
// weights, the precomputed rest stiffness K_e = V Bᵀ E B of linear 4-node tets (for the linear and
// stiffness-warped laws), lumped nodal masses, gravity loads, Dirichlet nodes, the boundary surface,
// muscle fibres, and the block sparsity pattern shared by every step's matrices.
//
// Element order 1: 4-node tets. Element order 2: 10-node tets (mid-edge nodes appended after the
// corner nodes, edge order (0,1) (1,2) (0,2) (0,3) (1,3) (2,3)), 4-point Gauss rule, lumped masses
// from the scaled diagonal of the consistent mass (Hinton–Rock–Zienkiewicz: ρV/36 per corner,
// 4ρV/27 per edge node); quadratic tets do not lock as ν → 0.5 the way linear tets do.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "tessera/mesh/tet_mesh.hpp"
#include "tessera/solve/block_pattern.hpp"
#include "tessera/tissue/material.hpp"

namespace tessera::tissue {

// A muscle: fibre edges (pairs of corner-node indices that must be mesh edges) that contract
// together with the muscle's activation level (tongue paper eq. 2).
struct MuscleSpec {
  std::string name;
  std::vector<std::pair<int, int>> edges;
};

// Fibre weights w_ij in α_ij = a_m w_ij (spec tongue §2.5; the paper does not give the rule):
//   normalised  w_ij = (m_i + m_j) / Σ_muscle (m_k + m_l): the tensions of a muscle sum to a_m;
//   mean_mass   w_ij = (m_i + m_j) / (2 m̄), m̄ the mean nodal mass of the muscle: each fibre ≈ a_m;
//   chain       the muscle's edges form serial chains (its edge graph's connected paths, one per
//               anatomical fibre); every edge of chain c carries w_c = M_c / Σ_c' M_c', M_c = Σ_(i,j)∈c
//               (m_i + m_j), so the chains' tensions sum to a_m: the muscle pulls with a_m whatever
//               number of edges a fibre is cut into (normalised divides it by the edges per chain).
enum class FibreWeighting { kNormalised, kMeanMass, kChain };

struct FemSpec {
  Material material;
  int element_order = 1;  // 1 (4-node) or 2 (10-node)
  double density_kg_m3 = 1000.0;
  double rayleigh_alpha_1_s = 0.0;  // C = α M + β K
  double rayleigh_beta_s = 0.0;
  Eigen::Vector3d gravity_m_s2 = Eigen::Vector3d::Zero();
  std::vector<int> fixed_nodes;  // Dirichlet corner nodes (mid-edge nodes follow their two corners)
  // Single Dirichlet components (corner node, axis 0..2), e.g. a sliding clamp or a symmetry plane.
  std::vector<std::pair<int, int>> fixed_components;
  std::vector<MuscleSpec> muscles;
  FibreWeighting fibre_weighting = FibreWeighting::kNormalised;
  // Load-time element checks (spec tongue §8.14): reject V ≤ min_volume_m3 and slivers whose
  // quality 6√2 V / l_rms³ (1 for a regular tet) is below min_quality.
  double min_volume_m3 = 1e-15;
  double min_quality = 1e-3;
};

struct FemModel {
  FemSpec spec;
  mesh::TetMesh mesh;                 // rest corner mesh
  Eigen::MatrixXi elements;           // nodes_per_element × num_elements (4 or 10)
  Eigen::Matrix3Xd rest_positions_m;  // all nodes: corners, then mid-edge nodes
  int quadrature_points = 1;          // per element
  Eigen::Matrix3Xd shape_gradients;   // ∇N per (element, point, node): column (e·nq + q)·nn + a [1/m]
  Eigen::VectorXd quadrature_weight_m3;          // per (element, point)
  std::vector<Eigen::Matrix<double, 12, 12>> rest_stiffness;  // order 1, linear/corotational laws
  Eigen::VectorXd mass_kg;            // lumped, per node
  Eigen::Matrix3Xd gravity_force_N;   // m_i g
  std::vector<bool> fixed_dof;        // per DOF 3·node + axis
  solve::BlockPattern pattern;
  solve::ReducedPattern reduced;      // free-node system
  std::vector<int> diagonal_slot;     // per DOF: position of (d, d) in the full value array
  Eigen::Matrix3Xi surface_triangles; // indices into surface_nodes, outward (counter-clockwise)
  std::vector<int> surface_nodes;
  // Fibres: corner-node pairs, owning muscle, mass weight w_ij (sums to 1 per muscle, §2.5), and the
  // value-array bases of their (i,i), (i,j), (j,i), (j,j) blocks.
  Eigen::Matrix2Xi fibre_edges;
  std::vector<int> fibre_muscle;
  Eigen::VectorXd fibre_weight;
  Eigen::Matrix4Xi fibre_slots;
  std::vector<std::string> muscle_names;

  // Throws Error (element index set) for degenerate/inverted elements, bad indices, bad constants.
  static FemModel build(const mesh::TetMesh& mesh, const FemSpec& spec);

  int num_nodes() const { return static_cast<int>(rest_positions_m.cols()); }
  int num_elements() const { return static_cast<int>(elements.cols()); }
  int nodes_per_element() const { return static_cast<int>(elements.rows()); }
  bool uses_rest_stiffness() const { return !rest_stiffness.empty(); }
  int muscle_index(const std::string& name) const;  // throws if unknown
};

}  // namespace tessera::tissue
