#include "tessera/tissue/fem_model.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <unordered_map>

#include "tessera/common/error.hpp"
#include "tessera/mesh/quality.hpp"
#include "tessera/mesh/surface.hpp"

namespace tessera::tissue {
namespace {

constexpr std::array<std::array<int, 2>, 6> kEdges = {{{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}}};

[[noreturn]] void fail(const std::string& msg, const std::string& field, long element = -1) {
  throw Error(msg, {"", 0, field, element});
}

// Barycentric gradients ∇L_a (columns) of a straight tet with rest edge matrix Dm: rows of Dm⁻¹ are
// ∇L_1..∇L_3, ∇L_0 = −Σ.
Eigen::Matrix<double, 3, 4> barycentric_gradients(const Eigen::Matrix3d& Dm_inv) {
  Eigen::Matrix<double, 3, 4> g;
  g.block<3, 3>(0, 1) = Dm_inv.transpose();
  g.col(0) = -g.block<3, 3>(0, 1).rowwise().sum();
  return g;
}

}  // namespace

int FemModel::muscle_index(const std::string& name) const {
  for (std::size_t m = 0; m < muscle_names.size(); ++m)
    if (muscle_names[m] == name) return static_cast<int>(m);
  fail("unknown muscle '" + name + "'", "muscles");
}

FemModel FemModel::build(const mesh::TetMesh& mesh_in, const FemSpec& spec_in) {
  FemModel m;
  m.spec = spec_in;
  m.mesh = mesh_in;
  const FemSpec& spec = m.spec;
  spec.material.validate();
  if (spec.element_order != 1 && spec.element_order != 2) fail("element_order must be 1 or 2", "element_order");
  if (!(spec.density_kg_m3 > 0) || !std::isfinite(spec.density_kg_m3)) fail("density must be positive", "density_kg_m3");
  if (!(spec.rayleigh_alpha_1_s >= 0) || !(spec.rayleigh_beta_s >= 0) ||
      !std::isfinite(spec.rayleigh_alpha_1_s + spec.rayleigh_beta_s))
    fail("Rayleigh coefficients must be finite and >= 0", "rayleigh_alpha_1_s");
  if (!spec.gravity_m_s2.allFinite()) fail("gravity must be finite", "gravity_m_s2");

  const int nc = mesh_in.num_nodes(), nt = mesh_in.num_tets();
  // Structure, finiteness, orientation, degeneracy and manifoldness; FEM-specific thresholds
  // (min_volume_m3, min_quality) are checked per element below.
  mesh::validate(mesh_in, "mesh");

  // Nodes: corners, then (order 2) one node per unique edge at its midpoint.
  const int nn = spec.element_order == 1 ? 4 : 10;
  m.elements.resize(nn, nt);
  m.elements.topRows(4) = mesh_in.tets;
  std::vector<Eigen::Vector3d> extra;
  if (spec.element_order == 2) {
    std::map<std::pair<int, int>, int> edge_node;
    for (int e = 0; e < nt; ++e)
      for (int k = 0; k < 6; ++k) {
        int i = mesh_in.tets(kEdges[k][0], e), j = mesh_in.tets(kEdges[k][1], e);
        auto key = std::minmax(i, j);
        auto it = edge_node.find(key);
        if (it == edge_node.end()) {
          it = edge_node.emplace(key, nc + static_cast<int>(extra.size())).first;
          extra.push_back(0.5 * (mesh_in.positions_m.col(i) + mesh_in.positions_m.col(j)));
        }
        m.elements(4 + k, e) = it->second;
      }
  }
  const int n = nc + static_cast<int>(extra.size());
  m.rest_positions_m.resize(3, n);
  m.rest_positions_m.leftCols(nc) = mesh_in.positions_m;
  for (std::size_t k = 0; k < extra.size(); ++k) m.rest_positions_m.col(nc + static_cast<int>(k)) = extra[k];

  // Geometry, quadrature, masses.
  const Material& mat = spec.material;
  const bool rest_K = spec.element_order == 1 &&
                      (mat.law == MaterialLaw::kLinear ||
                       (mat.law == MaterialLaw::kCorotational && mat.tangent == CorotationalTangent::kWarped));
  m.quadrature_points = spec.element_order == 1 ? 1 : 4;
  const int nq = m.quadrature_points;
  m.shape_gradients.resize(3, static_cast<Eigen::Index>(nt) * nq * nn);
  m.quadrature_weight_m3.resize(static_cast<Eigen::Index>(nt) * nq);
  m.mass_kg = Eigen::VectorXd::Zero(n);
  if (rest_K) m.rest_stiffness.resize(nt);
  const double mu = mat.mu_Pa(), lambda = mat.lambda_Pa();
  // 4-point Gauss rule on the tet (degree 2): barycentric (a, b, b, b) and permutations.
  const double qa = 0.5854101966249685, qb = 0.1381966011250105;
  for (int e = 0; e < nt; ++e) {
    Eigen::Matrix3d Dm;
    for (int k = 0; k < 3; ++k)
      Dm.col(k) = mesh_in.positions_m.col(mesh_in.tets(k + 1, e)) - mesh_in.positions_m.col(mesh_in.tets(0, e));
    const double V = Dm.determinant() / 6.0;
    double l2 = 0.0;
    for (const auto& ed : kEdges)
      l2 += (mesh_in.positions_m.col(mesh_in.tets(ed[0], e)) - mesh_in.positions_m.col(mesh_in.tets(ed[1], e))).squaredNorm();
    const double lrms = std::sqrt(l2 / 6.0);
    if (V <= spec.min_volume_m3) fail("tetrahedron volume " + std::to_string(V) + " m^3 is below min_volume_m3", "mesh", e);
    const double quality = 6.0 * std::sqrt(2.0) * V / (lrms * lrms * lrms);
    if (quality < spec.min_quality)
      fail("sliver tetrahedron (quality " + std::to_string(quality) + " < " + std::to_string(spec.min_quality) + ")", "mesh", e);
    const Eigen::Matrix<double, 3, 4> gL = barycentric_gradients(Dm.inverse());
    const double rho_V = spec.density_kg_m3 * V;
    if (spec.element_order == 1) {
      m.shape_gradients.block<3, 4>(0, static_cast<Eigen::Index>(e) * 4) = gL;
      m.quadrature_weight_m3(e) = V;
      for (int a = 0; a < 4; ++a) m.mass_kg(m.elements(a, e)) += rho_V / 4.0;
      if (rest_K) {
        // K_e = V Bᵀ E B written per node pair: K_ab = V (λ ∇N_a ∇N_bᵀ + μ ∇N_b ∇N_aᵀ + μ (∇N_a·∇N_b) I).
        auto& K = m.rest_stiffness[e];
        for (int a = 0; a < 4; ++a)
          for (int b = 0; b < 4; ++b)
            K.block<3, 3>(3 * a, 3 * b) =
                V * (lambda * gL.col(a) * gL.col(b).transpose() + mu * gL.col(b) * gL.col(a).transpose() +
                     mu * gL.col(a).dot(gL.col(b)) * Eigen::Matrix3d::Identity());
      }
    } else {
      for (int q = 0; q < 4; ++q) {
        Eigen::Vector4d L = Eigen::Vector4d::Constant(qb);
        L(q) = qa;
        Eigen::Matrix<double, 3, 10> g;
        for (int a = 0; a < 4; ++a) g.col(a) = (4.0 * L(a) - 1.0) * gL.col(a);  // N_a = L_a(2L_a − 1)
        for (int k = 0; k < 6; ++k) {                                            // N_ab = 4 L_a L_b
          const int a = kEdges[k][0], b = kEdges[k][1];
          g.col(4 + k) = 4.0 * (L(b) * gL.col(a) + L(a) * gL.col(b));
        }
        m.shape_gradients.block<3, 10>(0, (static_cast<Eigen::Index>(e) * 4 + q) * 10) = g;
        m.quadrature_weight_m3(e * 4 + q) = V / 4.0;
      }
      for (int a = 0; a < 4; ++a) m.mass_kg(m.elements(a, e)) += rho_V / 36.0;
      for (int k = 0; k < 6; ++k) m.mass_kg(m.elements(4 + k, e)) += 4.0 * rho_V / 27.0;
    }
  }
  for (int i = 0; i < n; ++i)
    if (!(m.mass_kg(i) > 0.0)) fail("node belongs to no tetrahedron (zero mass)", "mesh", i);
  m.gravity_force_N = spec.gravity_m_s2 * m.mass_kg.transpose();

  // Dirichlet nodes; a mid-edge node is fixed iff both its corners are.
  m.fixed_dof.assign(3 * static_cast<std::size_t>(n), false);
  for (int i : spec.fixed_nodes) {
    if (i < 0 || i >= nc) fail("fixed node index out of range", "fixed_nodes", i);
    for (int a = 0; a < 3; ++a) m.fixed_dof[3 * i + a] = true;
  }
  for (const auto& [i, a] : spec.fixed_components) {
    if (i < 0 || i >= nc || a < 0 || a > 2) fail("fixed component out of range", "fixed_components", i);
    m.fixed_dof[3 * i + a] = true;
  }
  if (spec.element_order == 2)
    for (int e = 0; e < nt; ++e)
      for (int k = 0; k < 6; ++k)
        for (int a = 0; a < 3; ++a)
          if (m.fixed_dof[3 * m.elements(kEdges[k][0], e) + a] && m.fixed_dof[3 * m.elements(kEdges[k][1], e) + a])
            m.fixed_dof[3 * m.elements(4 + k, e) + a] = true;

  m.pattern = solve::BlockPattern(n, m.elements);
  m.reduced = solve::ReducedPattern(m.pattern, m.fixed_dof);
  m.diagonal_slot.resize(3 * static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    for (int p = 0; p < 3; ++p) m.diagonal_slot[3 * i + p] = m.pattern.pair_base(i, i) + p * m.pattern.column_stride(i) + p;

  // Boundary surface of the corner mesh (outward triangles over compacted surface nodes).
  const mesh::Surface surface = mesh::extract_surface(mesh_in);
  m.surface_triangles = surface.mesh.triangles;
  m.surface_nodes = surface.nodes;

  // Fibres (§2.5): w_ij from the nodal masses, see FibreWeighting.
  int nf = 0;
  for (const auto& mu_spec : spec.muscles) nf += static_cast<int>(mu_spec.edges.size());
  m.fibre_edges.resize(2, nf);
  m.fibre_slots.resize(4, nf);
  m.fibre_weight.resize(nf);
  int f = 0;
  for (std::size_t mi = 0; mi < spec.muscles.size(); ++mi) {
    const auto& ms = spec.muscles[mi];
    m.muscle_names.push_back(ms.name);
    double total = 0.0;
    const int first = f;
    for (const auto& [i, j] : ms.edges) {
      if (i < 0 || i >= nc || j < 0 || j >= nc || i == j) fail("fibre edge has bad node indices in muscle '" + ms.name + "'", "muscles", f);
      const int slots[4] = {m.pattern.pair_base(i, i), m.pattern.pair_base(i, j), m.pattern.pair_base(j, i), m.pattern.pair_base(j, j)};
      if (slots[1] < 0) fail("fibre edge is not an edge of the mesh in muscle '" + ms.name + "'", "muscles", f);
      m.fibre_edges.col(f) << i, j;
      for (int k = 0; k < 4; ++k) m.fibre_slots(k, f) = slots[k];
      m.fibre_muscle.push_back(static_cast<int>(mi));
      m.fibre_weight(f) = m.mass_kg(i) + m.mass_kg(j);
      total += m.fibre_weight(f);
      ++f;
    }
    if (f == first) continue;
    if (spec.fibre_weighting == FibreWeighting::kNormalised) {
      m.fibre_weight.segment(first, f - first) /= total;
    } else if (spec.fibre_weighting == FibreWeighting::kChain) {
      // Chains are the connected components of the muscle's edge graph (union–find over its nodes);
      // a node with three or more fibre edges would make a branching network, not a chain.
      std::unordered_map<int, int> parent, degree;
      std::function<int(int)> root = [&](int a) { return parent[a] == a ? a : parent[a] = root(parent[a]); };
      for (const auto& [i, j] : ms.edges) {
        for (int a : {i, j}) {
          parent.emplace(a, a);
          if (++degree[a] > 2) fail("fibre chains of muscle '" + ms.name + "' branch at node " + std::to_string(a), "muscles", first);
        }
        parent[root(i)] = root(j);
      }
      std::unordered_map<int, double> chain_mass;
      for (int e = first; e < f; ++e) chain_mass[root(m.fibre_edges(0, e))] += m.fibre_weight(e);
      for (int e = first; e < f; ++e) m.fibre_weight(e) = chain_mass[root(m.fibre_edges(0, e))] / total;
    } else {
      std::vector<int> nodes;
      for (const auto& e : ms.edges) nodes.insert(nodes.end(), {e.first, e.second});
      std::sort(nodes.begin(), nodes.end());
      nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
      double mean = 0.0;
      for (int i : nodes) mean += m.mass_kg(i) / static_cast<double>(nodes.size());
      m.fibre_weight.segment(first, f - first) /= 2.0 * mean;
    }
  }
  return m;
}

}  // namespace tessera::tissue
