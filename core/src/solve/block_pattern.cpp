#include "tessera/solve/block_pattern.hpp"

#include <algorithm>

#include "tessera/common/error.hpp"

namespace tessera::solve {

BlockPattern::BlockPattern(int num_nodes, const Eigen::MatrixXi& elements)
    : num_nodes_(num_nodes), nodes_per_element_(static_cast<int>(elements.rows())) {
  const int ne = static_cast<int>(elements.cols());
  const int k = nodes_per_element_;
  neighbours_.assign(num_nodes, {});
  for (int e = 0; e < ne; ++e)
    for (int a = 0; a < k; ++a) {
      const int i = elements(a, e);
      if (i < 0 || i >= num_nodes) throw Error("element references a node that does not exist", {"", 0, "elements", e});
      for (int b = 0; b < k; ++b) neighbours_[i].push_back(elements(b, e));
    }
  for (auto& n : neighbours_) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }

  // Column-major storage: the three columns of node j each hold the rows of all neighbours of j.
  const int n3 = 3 * num_nodes;
  zero_.resize(n3, n3);
  std::vector<int> outer(n3 + 1, 0);
  stride_.assign(num_nodes, 0);
  for (int j = 0; j < num_nodes; ++j) {
    stride_[j] = 3 * static_cast<int>(neighbours_[j].size());
    for (int q = 0; q < 3; ++q) outer[3 * j + q + 1] = outer[3 * j + q] + stride_[j];
  }
  const int nnz = outer[n3];
  zero_.resizeNonZeros(nnz);
  std::copy(outer.begin(), outer.end(), zero_.outerIndexPtr());
  for (int j = 0; j < num_nodes; ++j)
    for (int q = 0; q < 3; ++q) {
      int pos = outer[3 * j + q];
      for (int i : neighbours_[j])
        for (int p = 0; p < 3; ++p) {
          zero_.innerIndexPtr()[pos] = 3 * i + p;
          zero_.valuePtr()[pos++] = 0.0;
        }
    }

  base_.resize(static_cast<std::size_t>(ne) * k * k);
  for (int e = 0; e < ne; ++e)
    for (int a = 0; a < k; ++a)
      for (int b = 0; b < k; ++b)
        base_[(static_cast<std::size_t>(e) * k + a) * k + b] = pair_base(elements(a, e), elements(b, e));

  // Greedy colouring: an element takes the lowest colour not used by any element touching its nodes.
  std::vector<std::vector<int>> node_colours(num_nodes);
  for (int e = 0; e < ne; ++e) {
    int c = 0;
    for (;; ++c) {
      bool used = false;
      for (int a = 0; a < k && !used; ++a) {
        const auto& nc = node_colours[elements(a, e)];
        used = std::find(nc.begin(), nc.end(), c) != nc.end();
      }
      if (!used) break;
    }
    if (c >= static_cast<int>(colours_.size())) colours_.resize(c + 1);
    colours_[c].push_back(e);
    for (int a = 0; a < k; ++a) node_colours[elements(a, e)].push_back(c);
  }
}

int BlockPattern::pair_base(int i, int j) const {
  const auto& n = neighbours_[j];
  const auto it = std::lower_bound(n.begin(), n.end(), i);
  if (it == n.end() || *it != i) return -1;
  return zero_.outerIndexPtr()[3 * j] + 3 * static_cast<int>(it - n.begin());
}

ReducedPattern::ReducedPattern(const BlockPattern& full, const std::vector<bool>& fixed_dof) {
  const int n3 = 3 * full.num_nodes();
  if (static_cast<int>(fixed_dof.size()) != n3) throw Error("fixed-DOF mask has the wrong size", {"", 0, "fixed_dof", -1});
  free_dof_index.assign(n3, -1);
  for (int d = 0; d < n3; ++d)
    if (!fixed_dof[d]) {
      free_dof_index[d] = static_cast<int>(free_dofs.size());
      free_dofs.push_back(d);
    }
  const SparseMatrix& F = full.zero_matrix();
  const int nf = static_cast<int>(free_dofs.size());
  zero.resize(nf, nf);
  std::vector<int> outer(nf + 1, 0);
  std::vector<int> inner;
  for (int jf = 0; jf < nf; ++jf) {
    const int col = free_dofs[jf];
    for (int pos = F.outerIndexPtr()[col]; pos < F.outerIndexPtr()[col + 1]; ++pos) {
      const int fi = free_dof_index[F.innerIndexPtr()[pos]];
      if (fi < 0) continue;
      inner.push_back(fi);
      from_full.push_back(pos);
    }
    outer[jf + 1] = static_cast<int>(inner.size());
  }
  zero.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), zero.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), zero.innerIndexPtr());
  std::fill(zero.valuePtr(), zero.valuePtr() + inner.size(), 0.0);
}

void ReducedPattern::gather(const SparseMatrix& full, SparseMatrix& reduced) const {
  const double* src = full.valuePtr();
  double* dst = reduced.valuePtr();
  const int nnz = static_cast<int>(from_full.size());
  for (int k = 0; k < nnz; ++k) dst[k] = src[from_full[k]];
}

}  // namespace tessera::solve
