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

Tongue make_tongue(int refine, TongueShape shape) {
  const int nx = 10 * refine, ny = 8 * refine, nz = 9 * refine;
  const bool fan = shape == TongueShape::kFan;
  Tongue t;
  t.mesh = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), nx, ny, nz, mesh::HexSplit::kFive);
  auto id = [&](int i, int j, int k) { return i + (nx + 1) * (j + (ny + 1) * k); };
  // Orientation-preserving maps of the unit cube (v right→left in both).
  // Box: u root→tip, w floor→dorsum. Fan: u along the dorsum from the root (θ = 200°, behind and below
  // the tubercle) to the tip (θ = 20°), w from the tubercle arc (r = 6 mm) to the dorsum (r = R(u)).
  for (int n = 0; n < t.mesh.num_nodes(); ++n) {
    const double u = t.mesh.positions_m(0, n), v = t.mesh.positions_m(1, n), w = t.mesh.positions_m(2, n);
    if (fan) {
      const double theta = (200.0 - 180.0 * u) * M_PI / 180.0;
      const double r = 0.006 + w * (0.045 - 0.005 * u - 0.02 * u * u - 0.006);
      const double half_width = 0.025 * (1.0 - 0.4 * u * u) * (0.3 + 0.7 * w);
      t.mesh.positions_m.col(n) << 0.05 + r * std::cos(theta), (2 * v - 1) * half_width, r * std::sin(theta);
      continue;
    }
    const double half_width = 0.025 * (1.0 - 0.5 * u * u);
    const double height = 0.04 * (1.0 - 0.6 * u * u) * (1.0 - 0.3 * (2 * v - 1) * (2 * v - 1));
    t.mesh.positions_m.col(n) << 0.07 * u, (2 * v - 1) * half_width, w * height;
  }
  t.spec.density_kg_m3 = 1040.0;
  t.spec.rayleigh_alpha_1_s = 6.22;
  t.spec.rayleigh_beta_s = 0.11;
  // Box: the floor of the back 60 % and the lower half of the root face. Fan: the tubercle arc and
  // the root's lower end (the hyoid).
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        if (fan ? (k == 0 || (i == 0 && k >= 7 * refine)) : ((k == 0 && i <= 6 * refine) || (i == 0 && 2 * k <= nz)))
          t.spec.fixed_nodes.push_back(id(i, j, k));

  // Muscles: fibres along grid (hexahedron) edges in index boxes [i0,i1]×[j0,j1]×[k0,k1], direction d.
  auto add_fibres = [&](MuscleSpec* m, int dir, int i0, int i1, int j0, int j1, int k0, int k1) {
    const int di = dir == 0, dj = dir == 1, dk = dir == 2;
    for (int k = k0 * refine; k <= k1 * refine - dk; ++k)
      for (int j = j0 * refine; j <= j1 * refine - dj; ++j)
        for (int i = i0 * refine; i <= i1 * refine - di; ++i) m->edges.push_back({id(i, j, k), id(i + di, j + dj, k + dk)});
  };
  auto muscle = [&](const std::string& name, int dir, int i0, int i1, int j0, int j1, int k0, int k1) {
    MuscleSpec m;
    m.name = name;
    add_fibres(&m, dir, i0, i1, j0, j1, k0, k1);
    t.spec.muscles.push_back(m);
  };
  if (fan) {
    muscle("genioglossus_posterior", 2, 1, 5, 3, 5, 0, 9);
    muscle("genioglossus_anterior", 2, 6, 9, 3, 5, 0, 9);
    MuscleSpec hyoglossus;
    hyoglossus.name = "hyoglossus";
    add_fibres(&hyoglossus, 0, 0, 4, 0, 1, 7, 8);
    add_fibres(&hyoglossus, 0, 0, 4, 7, 8, 7, 8);
    t.spec.muscles.push_back(hyoglossus);
    muscle("transversalis", 1, 2, 9, 0, 8, 4, 8);
    muscle("inferior_longitudinalis", 0, 0, 10, 2, 6, 2, 3);
  } else {
    muscle("genioglossus_posterior", 2, 1, 5, 3, 5, 0, 9);
    muscle("genioglossus_anterior", 2, 5, 8, 3, 5, 0, 9);
    muscle("hyoglossus", 2, 1, 4, 0, 1, 0, 7);
    muscle("transversalis", 1, 2, 9, 0, 8, 4, 8);
    muscle("inferior_longitudinalis", 0, 1, 10, 2, 6, 1, 2);
  }
  t.tasks = {{"A", "genioglossus_posterior", 2.0},
             {"B", "genioglossus_anterior", 0.5},
             {"C", "hyoglossus", 2.0},
             {"D", "transversalis", 2.0},
             {"E", "inferior_longitudinalis", 0.5}};
  for (int s = 1; s <= 10; ++s) t.evaluation_nodes.push_back(id(s * refine, 4 * refine, nz));
  return t;
}

}  // namespace tessera::tissue
