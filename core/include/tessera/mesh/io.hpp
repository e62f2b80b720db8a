// Reading and writing tetrahedral meshes.
//
// Readers (ASCII only): Gmsh .msh format 2.2 and 4.1 (nodes, tetrahedra = element type 4, physical
// tag → TetMesh::region; lower-dimensional and other elements are ignored; node tags need not be 1..N)
// and legacy VTK .vtk UNSTRUCTURED_GRID, file versions 2.0–5.1 (POINTS, CELLS, CELL_TYPES; cells of
// type 10 = VTK_TETRA kept, other cell types skipped; optional CELL_DATA `SCALARS region int`).
// Every malformed input throws tessera::Error naming the file, the 1-based line and what was expected;
// a successfully read mesh has passed validate() (quality.hpp), so it is never partial or inverted.
//
// Writers reproduce positions exactly: coordinates are printed as the shortest decimal that reads
// back to the same double (std::to_chars), so write → read is lossless.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "tessera/mesh/tet_mesh.hpp"

namespace tessera::mesh {

// A per-node quantity to write with a mesh (displacement, velocity, force, ...): k × num_nodes.
struct PointField {
  std::string name;
  Eigen::MatrixXd values;
};

// Dispatches on the extension: .msh (Gmsh) or .vtk (legacy VTK).
TetMesh read_tet_mesh(const std::filesystem::path& path);

// VTK XML UnstructuredGrid (.vtu), ASCII; region (if any) as cell data, fields as point data.
void write_vtu(const std::filesystem::path& path, const TetMesh& mesh, const std::vector<PointField>& fields = {});
// Legacy VTK 3.0 ASCII (.vtk); region as `SCALARS region int`, fields as SCALARS (k = 1), VECTORS
// (k = 3) or FIELD arrays (other k).
void write_vtk(const std::filesystem::path& path, const TetMesh& mesh, const std::vector<PointField>& fields = {});
// Gmsh 2.2 ASCII (.msh): node tags 1..N, tets as element type 4 with physical = elementary tag =
// region (0, i.e. untagged, when region is empty).
void write_msh(const std::filesystem::path& path, const TetMesh& mesh);
// Dispatches on the extension: .vtu, .vtk or .msh (fields with .msh are an Error).
void write_tet_mesh(const std::filesystem::path& path, const TetMesh& mesh, const std::vector<PointField>& fields = {});

}  // namespace tessera::mesh
