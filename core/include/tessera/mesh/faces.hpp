// Tet faces: local numbering and a sorted list of all faces, for boundary extraction and validation.
#pragma once

#include <array>
#include <vector>

#include "tessera/mesh/tet_mesh.hpp"

namespace tessera::mesh {

// Face k of a positively oriented tet, opposite corner k, wound counter-clockwise seen from outside.
inline constexpr std::array<std::array<int, 3>, 4> kTetFaces = {{{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}}};

struct OrientedFace {
  std::array<int, 3> key;  // node indices, ascending
  int tet = 0;
  int local = 0;      // which face of the tet (index into kTetFaces)
  bool even = false;  // whether the outward winding is an even permutation of `key`
};

// All 4 × num_tets faces sorted by key, so faces shared by several tets are adjacent.
std::vector<OrientedFace> sorted_faces(const TetMesh& mesh);

}  // namespace tessera::mesh
