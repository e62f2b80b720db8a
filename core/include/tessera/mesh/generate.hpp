// Procedural mesh generators for tests, benchmarks and the shipped data in data/meshes/.
#pragma once

#include <Eigen/Core>

#include "tessera/mesh/tet_mesh.hpp"

namespace tessera::mesh {

// How each hexahedral cell of a box is split into tetrahedra.
enum class HexSplit {
  kFive,  // 5 tets per cell, alternating parity so faces match (conforming)
  kSix,   // 6 tets per cell around the main diagonal (Kuhn split, conforming)
};

// Axis-aligned box [origin, origin + size_m] with nx × ny × nz cells, every tet positively oriented.
// Nodes are numbered i + (nx+1)·(j + (ny+1)·k) for grid indices (i, j, k).
TetMesh make_box(const Eigen::Vector3d& origin_m, const Eigen::Vector3d& size_m, int nx, int ny, int nz,
                 HexSplit split = HexSplit::kSix);

}  // namespace tessera::mesh
