// tessera::solve::BlockPattern — the 3×3-block sparsity of a node-based FEM matrix, built once.
//
// From element connectivity (nodes_per_element × num_elements) it builds the symmetric pattern of a
// 3n × 3n matrix (both triangles stored, column-major) in which node i couples to node j iff they
// share an element, and precomputes where each element's 3×3 blocks live in the value array, so
// per-step assembly is a gather-free scatter with no searching. A restriction to the free
// (non-Dirichlet) nodes gives the reduced system's pattern plus the map from its values to the full
// values, so the reduced matrix is a gather, and its symbolic factorisation is reused every step.
// Elements are greedily coloured (no two elements of one colour share a node) so an OpenMP loop
// over one colour can scatter without atomics.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <vector>

namespace tessera::solve {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

class BlockPattern {
 public:
  BlockPattern() = default;
  // `elements` holds node indices in [0, num_nodes); every column is one element.
  BlockPattern(int num_nodes, const Eigen::MatrixXi& elements);

  int num_nodes() const { return num_nodes_; }
  int nodes_per_element() const { return nodes_per_element_; }

  // A 3n × 3n matrix with this pattern and all values zero: copy it to get a value array.
  const SparseMatrix& zero_matrix() const { return zero_; }

  // Position in valuePtr() of entry (3i + p, 3j + q) for element e's local nodes a (row) and b (col):
  //   block_base(e, a, b) + q * column_stride(j) + p.
  int block_base(int e, int a, int b) const {
    return base_[(static_cast<std::size_t>(e) * nodes_per_element_ + a) * nodes_per_element_ + b];
  }
  int column_stride(int node) const { return stride_[node]; }
  // Same for any node pair (i, j) that shares an element; -1 if they do not.
  int pair_base(int i, int j) const;

  // Element colouring: colours()[c] lists the elements of colour c.
  const std::vector<std::vector<int>>& colours() const { return colours_; }

  // Adds a 3×3 block into `values` (a value array of zero_matrix()'s pattern) at `base`
  // (from block_base or pair_base) whose column node is `col_node`.
  void add_block(double* values, int base, int col_node, const Eigen::Matrix3d& block) const {
    const int s = stride_[col_node];
    for (int q = 0; q < 3; ++q)
      for (int p = 0; p < 3; ++p) values[base + q * s + p] += block(p, q);
  }

 private:
  int num_nodes_ = 0;
  int nodes_per_element_ = 0;
  SparseMatrix zero_;
  std::vector<std::vector<int>> neighbours_;  // sorted node neighbours (including self)
  std::vector<int> base_;
  std::vector<int> stride_;
  std::vector<std::vector<int>> colours_;
};

// The restriction of a BlockPattern to its free (non-Dirichlet) DOFs: the reduced matrix and, for
// each of its stored values, the index of the same entry in the full value array.
struct ReducedPattern {
  SparseMatrix zero;                // reduced f × f matrix, values zero
  std::vector<int> from_full;       // reduced value k = full value from_full[k]
  std::vector<int> free_dof_index;  // full DOF (3·node + axis) -> free index, or -1 if fixed
  std::vector<int> free_dofs;       // free index -> full DOF

  ReducedPattern() = default;
  // `fixed_dof` has one entry per DOF (3 · num_nodes).
  ReducedPattern(const BlockPattern& full, const std::vector<bool>& fixed_dof);
  // Writes the reduced values gathered from a full value array into `reduced`.
  void gather(const SparseMatrix& full, SparseMatrix& reduced) const;
};

}  // namespace tessera::solve
