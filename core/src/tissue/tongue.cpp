#include "tessera/tissue/tongue.hpp"

#include <cmath>

#include "tessera/mesh/generate.hpp"

namespace tessera::tissue {

Material tongue_material(MaterialLaw law) {
  Material m;
  m.law = law;
  m.young_modulus_Pa = 6912.0;
  m.poisson_ratio = 0.49;
  m.c1_Pa = 1152.0;
  m.c2_Pa = 540.0;
  return m;
}

Tongue make_tongue(int refine) {
  const int nx = 10 * refine, ny = 8 * refine, nz = 9 * refine;
  Tongue t;
  t.mesh = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), nx, ny, nz, mesh::HexSplit::kFive);
  auto id = [&](int i, int j, int k) { return i + (nx + 1) * (j + (ny + 1) * k); };
  // Orientation-preserving map of the unit cube (u root→tip, v right→left, w floor→dorsum).
  for (int n = 0; n < t.mesh.num_nodes(); ++n) {
    const double u = t.mesh.positions_m(0, n), v = t.mesh.positions_m(1, n), w = t.mesh.positions_m(2, n);
    const double half_width = 0.025 * (1.0 - 0.5 * u * u);
    const double height = 0.04 * (1.0 - 0.6 * u * u) * (1.0 - 0.3 * (2 * v - 1) * (2 * v - 1));
    t.mesh.positions_m.col(n) << 0.07 * u, (2 * v - 1) * half_width, w * height;
  }
  t.spec.density_kg_m3 = 1040.0;
  t.spec.rayleigh_alpha_1_s = 6.22;
  t.spec.rayleigh_beta_s = 0.11;
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        if ((k == 0 && i <= 6 * refine) || (i == 0 && 2 * k <= nz)) t.spec.fixed_nodes.push_back(id(i, j, k));

  // Muscles: fibres along grid (hexahedron) edges in index boxes [i0,i1)×[j0,j1]×[k0,k1], direction d.
  auto muscle = [&](const std::string& name, int dir, int i0, int i1, int j0, int j1, int k0, int k1) {
    MuscleSpec m;
    m.name = name;
    const int di = dir == 0, dj = dir == 1, dk = dir == 2;
    for (int k = k0 * refine; k <= k1 * refine - dk; ++k)
      for (int j = j0 * refine; j <= j1 * refine - dj; ++j)
        for (int i = i0 * refine; i <= i1 * refine - di; ++i) m.edges.push_back({id(i, j, k), id(i + di, j + dj, k + dk)});
    t.spec.muscles.push_back(m);
  };
  muscle("genioglossus_posterior", 2, 1, 5, 3, 5, 0, 9);
  muscle("genioglossus_anterior", 2, 5, 8, 3, 5, 0, 9);
  muscle("hyoglossus", 2, 1, 4, 0, 1, 0, 7);
  muscle("transversalis", 1, 2, 9, 0, 8, 4, 8);
  muscle("inferior_longitudinalis", 0, 1, 10, 2, 6, 1, 2);
  t.tasks = {{"A", "genioglossus_posterior", 2.0},
             {"B", "genioglossus_anterior", 0.5},
             {"C", "hyoglossus", 2.0},
             {"D", "transversalis", 2.0},
             {"E", "inferior_longitudinalis", 0.5}};
  for (int s = 1; s <= 10; ++s) t.evaluation_nodes.push_back(id(s * refine, 4 * refine, nz));
  return t;
}

}  // namespace tessera::tissue
