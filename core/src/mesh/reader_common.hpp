// Private to the mesh readers: what a parser produces before validation, with source line numbers.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "tessera/mesh/tet_mesh.hpp"
#include "text_reader.hpp"

namespace tessera::mesh::detail {

struct RawMesh {
  std::vector<Eigen::Vector3d> positions;
  std::vector<int> node_line;  // line that defines each node
  std::vector<std::array<int, 4>> tets;
  std::vector<int> tet_line;   // line that defines each tet
  std::vector<int> region;     // per tet; all zero = untagged
};

RawMesh read_msh(TextReader& in);
RawMesh read_vtk(TextReader& in);

// Builds the TetMesh and runs validate(); a validation error is re-thrown at the line that defines
// the offending node or tet.
TetMesh finish(const RawMesh& raw, const TextReader& in);

}  // namespace tessera::mesh::detail
