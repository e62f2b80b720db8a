// Shared helpers of the tissue tests: small box bodies with a chosen law.
#pragma once

#include <Eigen/Geometry>
#include <memory>

#include "tessera/mesh/generate.hpp"
#include "tessera/tissue/fem_body.hpp"

namespace tessera::tissue::testing {

inline Material material(MaterialLaw law, double E = 1e4, double nu = 0.3) {
  Material m;
  m.law = law;
  m.young_modulus_Pa = E;
  m.poisson_ratio = nu;
  if (law == MaterialLaw::kYeoh) {
    m.c1_Pa = E / 6.0;
    m.c2_Pa = E / 12.0;
  }
  return m;
}

// The nodes of `mesh` on the boundary of the box [lo, hi].
inline std::vector<int> boundary_nodes(const mesh::TetMesh& mesh, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  std::vector<int> out;
  for (int i = 0; i < mesh.num_nodes(); ++i) {
    const Eigen::Vector3d x = mesh.positions_m.col(i);
    bool on = false;
    for (int k = 0; k < 3; ++k) on = on || std::abs(x[k] - lo[k]) < 1e-12 || std::abs(x[k] - hi[k]) < 1e-12;
    if (on) out.push_back(i);
  }
  return out;
}

inline FemBody make_body(const mesh::TetMesh& mesh, FemSpec spec, FemOptions options = {}) {
  return FemBody(FemModel::build(mesh, spec), options);
}

}  // namespace tessera::tissue::testing
