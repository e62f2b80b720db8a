// Shared set-ups of the fluid tests: 2-D channels and cavities (nz = 1, free-slip z faces), closed boxes.
#pragma once

#include <Eigen/Core>

#include "tessera/common/error.hpp"
#include "tessera/fluid/stable_fluids.hpp"

namespace tessera::fluid::testing {

// Accurate solver settings (reference runs).
inline StableFluidsModel accurate(StableFluidsModel m) {
  m.diffusion = {LinearSolver::kPCG, 2000, 1e-10};
  m.pressure = {LinearSolver::kPCG, 5000, 1e-10};
  return m;
}

// Valves shut, pump off: the grid flow is the only thing moving.
inline StableFluidsModel no_ports(StableFluidsModel m) {
  m.initial_commands = {0.0, 0.0, 0.0};
  return m;
}

// 2-D grid: nx × ny × 1 cells of spacing h, z faces free-slip.
inline StableFluidsModel planar(int nx, int ny, double h) {
  StableFluidsModel m;
  m.grid.cells = {nx, ny, 1};
  m.grid.spacing_m = h;
  m.slip_box_faces = {false, false, true};
  return no_ports(m);
}

// Every cell fluid except a one-cell frame in x and y.
inline CellMask framed(const Grid& g) {
  CellMask mask(g.num_cells(), 0);
  for (int k = 0; k < g.nz(); ++k)
    for (int j = 1; j + 1 < g.ny(); ++j)
      for (int i = 1; i + 1 < g.nx(); ++i) mask[g.dense_index(i, j, k)] = 1;
  return mask;
}

inline CellMask all_fluid(const Grid& g) { return CellMask(g.num_cells(), 1); }

inline CellMask ellipsoid(const Grid& g, const Eigen::Vector3d& centre_m, const Eigen::Vector3d& radii_m) {
  return voxelize_implicit(g, [&](const Eigen::Vector3d& x) { return (x - centre_m).cwiseQuotient(radii_m).squaredNorm() < 1.0; });
}

}  // namespace tessera::fluid::testing
