#include "tessera/fluid/voxelize.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include "tessera/common/error.hpp"
#include "tessera/mesh/surface.hpp"

namespace tessera::fluid {

Grid grid_around(const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m, double spacing_m, int ghost_layers) {
  if (!(spacing_m > 0.0) || !std::isfinite(spacing_m)) throw Error("spacing must be positive", {"", 0, "spacing_m", -1});
  if (!min_m.allFinite() || !max_m.allFinite() || (max_m - min_m).minCoeff() < 0.0)
    throw Error("box must be finite with max >= min", {"", 0, "domain_max_m", -1});
  if (ghost_layers < 0) throw Error("ghost layers must be >= 0", {"", 0, "ghost_layers", -1});
  Grid g;
  g.spacing_m = spacing_m;
  for (int a = 0; a < 3; ++a) {
    const double n = std::ceil((max_m[a] - min_m[a]) / spacing_m - 1e-9);
    if (n > 4096) throw Error("more than 4096 cells along one axis", {"", 0, "spacing_m", a});
    g.cells[a] = std::max(1, static_cast<int>(n)) + 2 * ghost_layers;
    // Centre the cells on the box.
    g.origin_m[a] = 0.5 * (min_m[a] + max_m[a]) - 0.5 * g.cells[a] * spacing_m;
  }
  return g;
}

CellMask voxelize_implicit(const Grid& grid, const std::function<bool(const Eigen::Vector3d&)>& inside) {
  CellMask mask(grid.num_cells(), 0);
  for (int k = 0; k < grid.nz(); ++k)
    for (int j = 0; j < grid.ny(); ++j)
      for (int i = 0; i < grid.nx(); ++i) mask[grid.dense_index(i, j, k)] = inside(grid.cell_centre_m(i, j, k)) ? 1 : 0;
  return mask;
}

CellMask voxelize_surface(const Grid& grid, const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xi& triangles) {
  const int nv = static_cast<int>(positions_m.cols());
  for (int v = 0; v < nv; ++v)
    if (!positions_m.col(v).allFinite()) throw Error("non-finite wall node position", {"", 0, "positions_m", v});
  for (int t = 0; t < triangles.cols(); ++t)
    for (int c = 0; c < 3; ++c)
      if (triangles(c, t) < 0 || triangles(c, t) >= nv)
        throw Error("triangle node index out of range", {"", 0, "triangles", t});

  const double h = grid.spacing_m;
  const int ny = grid.ny(), nz = grid.nz();
  // Ray rows (j, k) at the cell centres, offset by an irrational fraction of a cell.
  const double dy = 0.7548776662466927e-6 * h, dz = 0.5698402909980532e-6 * h;
  auto row_y = [&](int j) { return grid.origin_m.y() + (j + 0.5) * h + dy; };
  auto row_z = [&](int k) { return grid.origin_m.z() + (k + 0.5) * h + dz; };

  // Bin triangles by the ray rows their yz bounding box covers.
  std::vector<std::vector<int>> bins(static_cast<size_t>(ny) * nz);
  for (int t = 0; t < triangles.cols(); ++t) {
    Eigen::Vector3d lo = positions_m.col(triangles(0, t)), hi = lo;
    for (int c = 1; c < 3; ++c) {
      lo = lo.cwiseMin(positions_m.col(triangles(c, t)));
      hi = hi.cwiseMax(positions_m.col(triangles(c, t)));
    }
    const int j0 = std::max(0, static_cast<int>(std::floor((lo.y() - grid.origin_m.y()) / h - 0.5)));
    const int j1 = std::min(ny - 1, static_cast<int>(std::ceil((hi.y() - grid.origin_m.y()) / h - 0.5)));
    const int k0 = std::max(0, static_cast<int>(std::floor((lo.z() - grid.origin_m.z()) / h - 0.5)));
    const int k1 = std::min(nz - 1, static_cast<int>(std::ceil((hi.z() - grid.origin_m.z()) / h - 0.5)));
    for (int k = k0; k <= k1; ++k)
      for (int j = j0; j <= j1; ++j) bins[static_cast<size_t>(k) * ny + j].push_back(t);
  }

  CellMask mask(grid.num_cells(), 0);
  std::vector<double> crossings;
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      const double y = row_y(j), z = row_z(k);
      crossings.clear();
      for (int t : bins[static_cast<size_t>(k) * ny + j]) {
        const Eigen::Vector3d a = positions_m.col(triangles(0, t)), b = positions_m.col(triangles(1, t)),
                              c = positions_m.col(triangles(2, t));
        // 2-D barycentric coordinates of (y, z) in the triangle's yz projection.
        const double det = (b.y() - a.y()) * (c.z() - a.z()) - (c.y() - a.y()) * (b.z() - a.z());
        if (det == 0.0) continue;  // edge-on to the ray
        const double l1 = ((y - a.y()) * (c.z() - a.z()) - (c.y() - a.y()) * (z - a.z())) / det;
        const double l2 = ((b.y() - a.y()) * (z - a.z()) - (y - a.y()) * (b.z() - a.z())) / det;
        const double l0 = 1.0 - l1 - l2;
        if (l0 < 0.0 || l1 < 0.0 || l2 < 0.0) continue;
        crossings.push_back(l0 * a.x() + l1 * b.x() + l2 * c.x());
      }
      std::sort(crossings.begin(), crossings.end());
      size_t passed = 0;
      for (int i = 0; i < grid.nx(); ++i) {
        const double x = grid.origin_m.x() + (i + 0.5) * h;
        while (passed < crossings.size() && crossings[passed] < x) ++passed;
        mask[grid.dense_index(i, j, k)] = (passed % 2 == 1) ? 1 : 0;
      }
    }
  }
  return mask;
}

namespace {

// Boundary patches of a surface: triangles joined across edges whose two faces' normals differ by
// less than 60°, so an open wall's inner surface, its rim and its outer surface fall apart at the
// rim's sharp edges (90° for the uterus' flat external os). Returns each triangle's patch index.
std::vector<int> smooth_patches(const mesh::TriMesh& s) {
  std::map<std::pair<int, int>, std::vector<int>> faces_of_edge;
  for (int t = 0; t < s.num_triangles(); ++t)
    for (int c = 0; c < 3; ++c) {
      const int a = s.triangles(c, t), b = s.triangles((c + 1) % 3, t);
      faces_of_edge[{std::min(a, b), std::max(a, b)}].push_back(t);
    }
  auto normal = [&](int t) {
    const Eigen::Vector3d a = s.positions_m.col(s.triangles(0, t));
    return Eigen::Vector3d((s.positions_m.col(s.triangles(1, t)) - a).cross(s.positions_m.col(s.triangles(2, t)) - a).normalized());
  };
  std::vector<int> patch(static_cast<size_t>(s.num_triangles()), -1);
  int patches = 0;
  for (int seed = 0; seed < s.num_triangles(); ++seed) {
    if (patch[seed] >= 0) continue;
    std::vector<int> stack{seed};
    patch[seed] = patches;
    while (!stack.empty()) {
      const int t = stack.back();
      stack.pop_back();
      for (int c = 0; c < 3; ++c) {
        const int a = s.triangles(c, t), b = s.triangles((c + 1) % 3, t);
        for (int u : faces_of_edge[{std::min(a, b), std::max(a, b)}])
          if (patch[u] < 0 && normal(t).dot(normal(u)) > 0.5) patch[u] = patches, stack.push_back(u);
      }
    }
    ++patches;
  }
  return patch;
}

// Closes every boundary loop of `triangles` (wound like the surface they come from) by a fan from the
// loop's first vertex, wound so that the closed surface keeps one orientation. Planar convex loops
// (the external os: a circle) give a flat cap.
void cap_loops(std::vector<Eigen::Vector3i>& triangles) {
  std::set<std::pair<int, int>> half_edges;
  for (const auto& t : triangles)
    for (int c = 0; c < 3; ++c) half_edges.insert({t[c], t[(c + 1) % 3]});
  std::map<int, int> next;  // boundary half-edge a → b (its twin b → a is missing)
  for (const auto& [a, b] : half_edges)
    if (!half_edges.count({b, a})) next[a] = b;
  while (!next.empty()) {
    std::vector<int> loop{next.begin()->first};
    for (int v = next.begin()->second; v != loop.front(); v = next.at(v)) loop.push_back(v);
    for (int v : loop) next.erase(v);
    for (size_t i = 1; i + 1 < loop.size(); ++i) triangles.emplace_back(loop[0], loop[i + 1], loop[i]);
  }
}

}  // namespace

CavitySurface cavity_surface(const mesh::TetMesh& wall) {
  const mesh::Surface surf = mesh::extract_surface(wall);
  const mesh::TriMesh& all = surf.mesh;
  // Candidate parts of the boundary: its connected components (union–find over the triangles'
  // vertices); the cavity of a closed wall is one of them.
  std::vector<int> parent(all.num_vertices());
  for (size_t v = 0; v < parent.size(); ++v) parent[v] = static_cast<int>(v);
  auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (int t = 0; t < all.num_triangles(); ++t)
    for (int c = 1; c < 3; ++c) parent[find(all.triangles(c, t))] = find(all.triangles(0, t));
  std::vector<int> part(static_cast<size_t>(all.num_triangles()));
  for (int t = 0; t < all.num_triangles(); ++t) part[t] = find(all.triangles(0, t));
  // Each part's triangles with its open loops capped (none for a component). Signed volume
  // V = Σ x0·(x1 × x2)/6 with the tissue-outward winding: a cavity (a hole in the tissue) has V < 0.
  auto capped = [&](int p) {
    std::vector<Eigen::Vector3i> tris;
    for (int t = 0; t < all.num_triangles(); ++t)
      if (part[t] == p) tris.emplace_back(all.triangles.col(t));
    cap_loops(tris);
    return tris;
  };
  auto volume = [&](const std::vector<Eigen::Vector3i>& tris) {
    double v = 0.0;
    for (const auto& t : tris) v += all.positions_m.col(t[0]).dot(all.positions_m.col(t[1]).cross(all.positions_m.col(t[2]))) / 6.0;
    return v;
  };
  auto most_negative = [&]() {
    int best = -1;
    double best_volume = 0.0;
    for (int p : std::set<int>(part.begin(), part.end())) {
      const double v = volume(capped(p));
      if (v < best_volume) best = p, best_volume = v;
    }
    return std::make_pair(best, best_volume);
  };
  auto [best, best_volume] = most_negative();
  // A wall open through a canal (the uterus with its cervical canal) has one boundary component; its
  // cavity is the smooth patch that, closed across the opening, encloses no tissue. The cap is where
  // the scope's sheath seals the canal; it is part of the fluid's wall.
  const double bbox_volume = (all.positions_m.rowwise().maxCoeff() - all.positions_m.rowwise().minCoeff()).prod();
  if (best < 0 || best_volume > -1e-9 * bbox_volume) {
    part = smooth_patches(all);
    std::tie(best, best_volume) = most_negative();
  }
  if (best < 0 || best_volume > -1e-9 * bbox_volume)
    throw Error("the wall mesh encloses no cavity (every boundary part bounds tissue)", {"", 0, "wall", -1});
  CavitySurface out;
  std::vector<int> local(parent.size(), -1);
  std::vector<Eigen::Vector3i> tris;
  for (const Eigen::Vector3i& t : capped(best)) {
    Eigen::Vector3i tri;
    for (int c = 0; c < 3; ++c) {
      const int v = t[c];
      if (local[v] < 0) {
        local[v] = static_cast<int>(out.nodes.size());
        out.nodes.push_back(surf.nodes[v]);
      }
      tri[c] = local[v];
    }
    tris.emplace_back(tri[0], tri[2], tri[1]);  // flipped: normals out of the cavity
  }
  out.mesh.positions_m.resize(3, static_cast<int>(out.nodes.size()));
  for (size_t i = 0; i < out.nodes.size(); ++i) out.mesh.positions_m.col(static_cast<int>(i)) = wall.positions_m.col(out.nodes[i]);
  out.mesh.triangles.resize(3, static_cast<int>(tris.size()));
  for (size_t t = 0; t < tris.size(); ++t) out.mesh.triangles.col(static_cast<int>(t)) = tris[t];
  return out;
}

CellMask voxelize_surface(const Grid& grid, const mesh::TriMesh& surface) {
  return voxelize_surface(grid, surface.positions_m, surface.triangles);
}

}  // namespace tessera::fluid
