// Tetrahedral and triangle meshes: struct-of-arrays, one Eigen array per attribute.
//
// Node positions are a 3×N column-major matrix (column j = node j, metres, in the mesh's frame), so a
// loop over elements gathers 4 columns; connectivity is 4×T (tets) or 3×T (triangles) of node indices.
// Tetrahedra are positively oriented: det[x1-x0, x2-x0, x3-x0] > 0. Triangles of a closed surface are
// counter-clockwise seen from outside (outward normals).
#pragma once

#include <Eigen/Core>

namespace tessera::mesh {

struct TetMesh {
  Eigen::Matrix3Xd positions_m;  // 3 × num_nodes
  Eigen::Matrix4Xi tets;         // 4 × num_tets, indices into positions_m
  Eigen::VectorXi region;        // per-tet physical tag (e.g. Gmsh physical group); empty if untagged

  int num_nodes() const { return static_cast<int>(positions_m.cols()); }
  int num_tets() const { return static_cast<int>(tets.cols()); }
};

struct TriMesh {
  Eigen::Matrix3Xd positions_m;  // 3 × num_vertices
  Eigen::Matrix3Xi triangles;    // 3 × num_triangles

  int num_vertices() const { return static_cast<int>(positions_m.cols()); }
  int num_triangles() const { return static_cast<int>(triangles.cols()); }
};

}  // namespace tessera::mesh
