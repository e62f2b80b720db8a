// Tetrahedron quality measures and whole-mesh validation.
//
// Measures (x0..x3 the corner positions of one tet):
//  - signed volume V = det[x1-x0, x2-x0, x3-x0] / 6, positive for a correctly oriented tet;
//  - aspect ratio = R / (3 r), circumradius over three times the inradius: 1 for the regular tet,
//    growing without bound as the tet degenerates. It is the reciprocal of the normalised radius
//    ratio ρ = 3r/R of Cavendish, Field & Frey, "An approach to automatic three-dimensional finite
//    element mesh generation" (IJNME 21, 1985), compared with the other measures in Liu & Joe,
//    "Relationship between tetrahedron shape measures" (BIT 34, 1994);
//  - minimum / maximum dihedral angle between two faces along an edge: acos(1/3) = 70.53° for every
//    edge of the regular tet; slivers have a dihedral near 0° and one near 180°.
#pragma once

#include <Eigen/Core>
#include <string>

#include "tessera/mesh/tet_mesh.hpp"

namespace tessera::mesh {

double signed_volume_m3(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
                        const Eigen::Vector3d& x3);
double signed_volume_m3(const TetMesh& mesh, int tet);
// R / (3 r) of tet `tet`; +inf for a flat tet.
double aspect_ratio(const TetMesh& mesh, int tet);
// Smallest and largest of the six dihedral angles of tet `tet` [degrees].
Eigen::Vector2d dihedral_range_deg(const TetMesh& mesh, int tet);

struct Stats {
  double min = 0, max = 0, mean = 0;
};

struct QualityReport {
  int num_nodes = 0, num_tets = 0;
  double total_volume_m3 = 0;
  Stats volume_m3;
  Stats edge_length_m;     // over the six edges of every tet
  Stats aspect_ratio;      // R / (3 r), 1 = regular
  Stats min_dihedral_deg;  // per tet, the smallest of its six dihedral angles
  Stats max_dihedral_deg;  // per tet, the largest
  Eigen::Vector3d bbox_min_m = Eigen::Vector3d::Zero(), bbox_max_m = Eigen::Vector3d::Zero();
};

QualityReport quality(const TetMesh& mesh);

// Volume below which a tet counts as degenerate, relative to the cube of the mesh's mean edge length
// ℓ̄: |V| < 1e-9 ℓ̄³ (a regular tet has V = ℓ³/(6√2) ≈ 0.118 ℓ³, so this flags tets ~1000× smaller in
// every dimension than the typical one, or flattened to 1e-8 of their height).
inline constexpr double kDegenerateVolumeFraction = 1e-9;

// Throws tessera::Error (file = source_name, element = offending node or tet index) for: no tets,
// non-finite node coordinates, node index out of range, a node repeated within a tet, a region array
// whose size is neither 0 nor num_tets, a degenerate tet (see kDegenerateVolumeFraction), an inverted
// tet (negative signed volume), a face shared by more than two tets (non-manifold), and two tets on the
// same side of their shared face (overlapping). Checks run in that order; the first failure is thrown.
void validate(const TetMesh& mesh, const std::string& source_name);

// Swaps nodes 2 and 3 of every tet with negative signed volume; returns how many were flipped. Only for
// inputs known to be consistently meshed but wound the other way; readers never call it.
int orient_positive(TetMesh& mesh);

}  // namespace tessera::mesh
