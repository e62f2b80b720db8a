// tessera::fluid::Grid — the uniform Cartesian grid of the distension-fluid solver (MAC layout).
//
// Cells are cubes of edge spacing_m; cell (i, j, k) spans origin_m + spacing_m·[i, i+1]×[j, j+1]×[k, k+1]
// in the world frame. Every per-cell and per-face array is stored padded by one ghost layer on each
// side, (nx+2)(ny+2)(nz+2) entries, so that a stencil never leaves the array: the ghost layer is the
// solid wall around the grid box. Staggered (MAC, Harlow & Welch 1965) velocity: the entry of
// component a at cell index n is the a-velocity on the lower a-face of cell n, i.e. the face between
// cells n − stride(a) and n. z is the vertical axis; horizontal slabs are ranges of k.
#pragma once

#include <Eigen/Core>

namespace tessera::fluid {

struct Grid {
  Eigen::Vector3i cells{1, 1, 1};            // nx, ny, nz
  double spacing_m = 1e-3;                   // h
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();  // lower corner of cell (0, 0, 0), world frame

  int nx() const { return cells.x(); }
  int ny() const { return cells.y(); }
  int nz() const { return cells.z(); }
  int num_cells() const { return cells.x() * cells.y() * cells.z(); }
  // Padded storage size and strides (x fastest).
  int padded_size() const { return (cells.x() + 2) * (cells.y() + 2) * (cells.z() + 2); }
  int stride(int axis) const { return axis == 0 ? 1 : axis == 1 ? cells.x() + 2 : (cells.x() + 2) * (cells.y() + 2); }
  // Padded index of cell (i, j, k); i ∈ [-1, nx] etc.
  int index(int i, int j, int k) const { return (i + 1) + stride(1) * (j + 1) + stride(2) * (k + 1); }
  // Index of cell (i, j, k) in an unpadded array (x fastest), i ∈ [0, nx).
  int dense_index(int i, int j, int k) const { return i + cells.x() * (j + cells.y() * k); }
  Eigen::Vector3i cell_of_index(int n) const {
    const int sy = stride(1), sz = stride(2);
    return {n % sy - 1, (n / sy) % (cells.y() + 2) - 1, n / sz - 1};
  }
  Eigen::Vector3d cell_centre_m(int i, int j, int k) const {
    return origin_m + spacing_m * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
  }
  // World point -> continuous grid coordinates (cell (i,j,k) spans [i, i+1] etc.).
  Eigen::Vector3d to_grid(const Eigen::Vector3d& x_m) const { return (x_m - origin_m) / spacing_m; }
  bool contains_cell(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < cells.x() && j < cells.y() && k < cells.z();
  }
};

// Grid covering the axis-aligned box [min_m, max_m] with cubic cells of edge spacing_m, plus
// `ghost_layers` empty cell layers on every side (so a voxelised cavity never touches the box).
Grid grid_around(const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m, double spacing_m, int ghost_layers = 1);

}  // namespace tessera::fluid
