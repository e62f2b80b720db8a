// Procedural mesh generators for tests, benchmarks and the shipped data in data/meshes/.
//
// Every generator returns a conforming mesh with positively oriented tets that passes validate(); a
// parameter set that would break that (a wall too thick for the cavity's curvature, odd cell counts)
// is a tessera::Error.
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

// Cantilever beam: the box [0, length] × [-width/2, width/2] × [-height/2, height/2] (axis +x, clamped
// end at x = 0, cross-section centred on the axis), same node numbering as make_box.
TetMesh make_beam(double length_m, double width_m, double height_m, int nx, int ny, int nz,
                  HexSplit split = HexSplit::kSix);

// The shell generators below share one construction: the surface grid of an nx × ny × nz box (its
// quads cut along the shorter diagonal) is mapped to the unit sphere by the equal-angle cube-to-sphere
// map d = normalize(tan(π/4 q)), q ∈ [−1, 1]³ on the box surface; copies at wall coordinate
// t = ℓ / layers (0 = inner surface, 1 = outer) bound prism layers, each prism cut into 3 tets by the
// smallest-index rule (Dompierre et al., IMR 1999), which keeps neighbouring prisms conforming. Inner
// and outer surfaces have the same triangulation. Tets: 6 · layers · 2 (nx·ny + ny·nz + nx·nz) for the
// closed shell, 6 · layers · (nx·ny + 2 ny·nz + 2 nx·nz) for the uterus (no −z face).

// Closed thick wall between the concentric, axis-aligned ellipsoids with semi-axes inner_radii_m and
// outer_radii_m (outer > inner on every axis): node = center + diag(inner + t (outer − inner)) d.
struct EllipsoidShellSpec {
  Eigen::Vector3d inner_radii_m{0.02, 0.02, 0.02};
  Eigen::Vector3d outer_radii_m{0.03, 0.03, 0.03};
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  int cells = 8;   // box-surface cells along each axis
  int layers = 2;  // tets through the wall
};
TetMesh make_ellipsoid_shell(const EllipsoidShellSpec& spec);

// Uterine wall (scene "organ", 3,198 tets in the hysteroscopy framework paper's full-system test)
// around a pear-shaped cavity (surface of revolution about +z) that opens through the cervical canal.
// The inner profile, for α ∈ [0, π] with u = (1 − cos α)/2, is z(α) = L u and
//   r = canal_radius_m                        for z ≤ z_c − a (the canal, an open tube),
//   r = r_b(α) = (L/2) sin α · w(u)           for z ≥ z_c + a,  w(u) = w_c + (w_f − w_c) S((u − u_c)/(u_f − u_c)),
// S the cubic smoothstep, u_c = canal_length_m / L, z_c = L u_c, u_f = 0.75: a straight cervical
// canal from the external os (z = 0, open) to the internal os (z_c), widening through the isthmus to
// the rounded fundus (z = L). w_c makes r_b = canal_radius_m at the internal os, where the body
// leaves the tube at slope s = w_c cot α_c (0.13 by default); between, a fillet
// r = canal_radius_m + s (z − z_c + a)²/(4a) (plus the body's rise above its tangent for z > z_c)
// keeps the profile C¹ with radius of curvature 2a/s, and a = wall_thickness_m s (1.2 mm) makes that
// twice the wall. w_f makes the largest radius fundus_radius_m. The
// outer surface is the inner one offset by wall_thickness_m along the profile normal (so the wall is
// exactly that thick everywhere); a flat annulus at z = 0 (the external os) joins the two. The shell
// is the layered shell below without the box's −z face; its side-face rows and top-face rings are
// placed along the profile by arc length weighted by 1 / (r + wall_thickness_m), azimuth
// φ = atan2(d_y, d_x) of the sphere direction d. A hysteroscope of radius < canal_radius_m on the
// axis touches no tissue until it reaches the fundus.
// Defaults give 3,312 tets (1,200 surface triangles, min dihedral 10.6°): cavity 65 mm long, 38 mm
// wide at the fundus, canal 8 mm wide and 12 mm long, 9 mm wall; outer size 55 × 55 × 74 mm.
struct UterusSpec {
  double cavity_length_m = 0.065;
  double fundus_radius_m = 0.019;
  double canal_radius_m = 0.004;
  double canal_length_m = 0.012;
  double wall_thickness_m = 0.009;
  int cells_across = 6;  // box-surface cells along x and y
  int cells_along = 10;  // box-surface cells along z
  int layers = 2;
};
TetMesh make_uterus(const UterusSpec& spec);

// A point of a surface with its unit normal.
struct WallPoint {
  Eigen::Vector3d position_m;
  Eigen::Vector3d normal;
};

// The analytic inner profile of UterusSpec (w_f solved once at construction; a bad spec is an Error).
class UterusProfile {
 public:
  explicit UterusProfile(const UterusSpec& spec);
  // Inner cavity surface at height fraction u = z / L ∈ [0, 1] and azimuth φ, with the unit normal
  // pointing into the cavity (away from the tissue): where a polyp is attached.
  WallPoint inner_wall(double height_fraction, double azimuth_rad) const;
  // Profile angle α ∈ [0, π] → (r, z) of the inner surface, and its unit normal pointing into the tissue.
  Eigen::Vector2d inner(double alpha) const;
  Eigen::Vector2d outward_normal(double alpha) const;

 private:
  Eigen::Vector2d at(double alpha, double w_fundus) const;
  double max_radius(double w_fundus) const;
  double length_, u_canal_, canal_radius_, w_canal_ = 0, w_fundus_ = 0, os_slope_ = 0, os_fillet_ = 0;
};

// Sessile polyp: a solid half-ellipsoid with a flat circular base of radius base_radius_m centred at
// base_center_m, rising height_m along `axis` (unit, from the wall into the cavity). Built from a
// cells × cells × cells/2 grid (mirrored Kuhn split, 6 tets per cell) mapped by
// x = s · diag(r, r, h) normalize(tan(π/4 q)), s the grid's L∞ distance from the base centre.
// Defaults: 7 mm wide, 6 mm tall, 192 tets (the paper's pathology mesh has 206). Placed at a
// UterusProfile::inner_wall() point with axis = its normal, the base touches the wall at its centre
// and its rim sits inside the wall by r²/(2ρ) at most (ρ the wall's radius of curvature), so no gap.
struct PolypSpec {
  double base_radius_m = 0.0035;
  double height_m = 0.006;
  Eigen::Vector3d base_center_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  int cells = 4;  // even, >= 2
};
TetMesh make_polyp(const PolypSpec& spec);

}  // namespace tessera::mesh
