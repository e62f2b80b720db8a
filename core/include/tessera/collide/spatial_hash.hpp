// Deformable collision detection by optimised spatial hashing (Teschner, Heidelberger, Müller,
// Pomeranets, Gross, "Optimized Spatial Hashing for Collision Detection of Deformable Objects",
// VMV 2003), as used by the hysteroscopy simulator of "A Flexible Framework for Highly-Modular
// Surgical Simulation Systems" (ISBMS 2006, §4).
//
// Every step: (1) serial hashing pass — each tetrahedron is entered into the 1D table bucket of
// every grid cell its bounding box overlaps, with the cell (i, j, k) = ⌊x / l⌋ hashed as
//     H(i, j, k) = [(i p1) xor (j p2) xor (k p3)] mod n,  p1 = 73856093, p2 = 19349663, p3 = 83492791
// (Teschner et al. 2003, §4.2); (2) parallel intersection pass (OpenMP, vertices split into equal
// contiguous ranges, per-thread contact buffers concatenated in vertex order) — each vertex fetches
// the tets of its cell's bucket and tests itself against each with barycentric coordinates
//     (λ1, λ2, λ3)ᵀ = D⁻¹ (p − x0),  D = [x1 − x0, x2 − x0, x3 − x0],  λ0 = 1 − λ1 − λ2 − λ3,
// inside iff every λ_k ≥ −tolerance (Teschner et al. 2003, §4.3). Hash collisions only add tests,
// never misses. A vertex is not tested against the tets of its own object that use it (so a
// conforming mesh shows no contacts with itself); the contact set is the same for any table size and
// thread count, in the same order.
//
// Penetration estimate per contact (the framework paper's fallback of §4.3; Heidelberger et al. 2004's
// consistent depth is not used): if the host tet owns boundary faces, the depth is the smallest
// distance from the vertex to those faces' planes and the direction that face's outward normal;
// otherwise the closest point on the boundary triangles that touch the host tet's nodes gives both,
// and if no node of the host tet is on the boundary, the closest point on the whole boundary.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace tessera::collide {

// The fixed topology of one collision object: its tets (4 × T node indices, possibly 0 columns for a
// rigid tool's point set) and, derived from them, its boundary triangles and which tet owns each.
struct CollisionTopology {
  int num_nodes = 0;
  Eigen::Matrix4Xi tets;
  Eigen::Matrix3Xi boundary_triangles;   // faces used by exactly one tet
  std::vector<int> boundary_owner_tet;   // tet of each boundary triangle
  std::vector<int> boundary_opposite;    // node of the owner tet opposite each boundary triangle
  std::vector<int> tet_boundary_begin;   // CSR: boundary triangles of tet t are
  std::vector<int> tet_boundary;         //   tet_boundary[tet_boundary_begin[t] .. [t + 1])
  std::vector<int> node_boundary_begin;  // CSR: boundary triangles using node i are
  std::vector<int> node_boundary;        //   node_boundary[node_boundary_begin[i] .. [i + 1])
  bool self_collision = true;            // test this object's vertices against its own tets
};

// Builds the topology; an index outside [0, num_nodes) or a tet repeating a node is a tessera::Error
// naming the tet (a tet with distinct nodes but zero volume is legal and never reports a contact).
CollisionTopology make_collision_topology(const Eigen::Matrix4Xi& tets, int num_nodes, bool self_collision = true);

// Immutable detector parameters.
struct SpatialHashModel {
  double cell_size_m = 0.0;               // l; 0: the mean tet edge length of the first step's objects
  int table_size = 0;                     // n; 0: the smallest prime ≥ 2 (vertices + tets)
  double barycentric_tolerance = 1e-12;   // inside iff every λ_k ≥ −tolerance
  double degenerate_volume_ratio = 1e-9;  // tets with |det D| < ratio · (longest edge)³ are skipped
  int num_threads = 0;                    // intersection pass; 0: OpenMP's default
};

// One vertex of one object found inside a tet of another (or the same) object.
struct VertexTetContact {
  int vertex_object = 0;
  int vertex = 0;
  int tet_object = 0;
  int tet = 0;
  Eigen::Vector4d barycentric = Eigen::Vector4d::Zero();  // λ0..λ3 of the vertex in the tet
  double depth_m = 0.0;                                    // penetration estimate, ≥ 0
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();     // unit, world: moving the vertex by
                                                           // depth_m along it leaves the object
};

// Barycentric coordinates of p in the tet (x0, x1, x2, x3), or false (λ untouched) if the tet is
// degenerate: |det D| < degenerate_volume_ratio · (longest edge)³ or non-finite.
bool barycentric_coordinates(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
                             const Eigen::Vector3d& x3, const Eigen::Vector3d& p, double degenerate_volume_ratio,
                             Eigen::Vector4d* lambda);

// The detector: model plus the hash table it reuses between steps (the state).
class SpatialHash {
 public:
  explicit SpatialHash(SpatialHashModel model = {});

  // All vertex-in-tet contacts among `objects` at `positions_m` (one 3 × num_nodes matrix per
  // object, same order). A non-finite position or a column count that does not match the topology
  // is a tessera::Error naming the object (field) and node (element).
  void detect(const std::vector<const CollisionTopology*>& objects,
              const std::vector<const Eigen::Matrix3Xd*>& positions_m, std::vector<VertexTetContact>* contacts);

  // O(vertices × tets) reference with the same predicate and penetration estimate (for tests).
  static void detect_brute_force(const SpatialHashModel& model, const std::vector<const CollisionTopology*>& objects,
                                 const std::vector<const Eigen::Matrix3Xd*>& positions_m,
                                 std::vector<VertexTetContact>* contacts);

  const SpatialHashModel& model() const { return model_; }
  double cell_size_m() const { return cell_size_m_; }   // after the first detect()
  int table_size() const { return table_size_; }

 private:
  SpatialHashModel model_;
  double cell_size_m_ = 0.0;
  int table_size_ = 0;
  // Table as CSR: bucket b holds entries bucket_begin_[b] .. bucket_begin_[b + 1] of bucket_entries_
  // (global tet ids: object_tet_offset_[o] + t).
  std::vector<std::int64_t> pairs_;   // (bucket << 32 | global tet) of pass 1, in tet order
  std::vector<int> last_tet_;         // per bucket: the tet entered last (skips repeat entries)
  std::vector<int> bucket_begin_;
  std::vector<int> bucket_entries_;
  std::vector<int> object_tet_offset_;
  std::vector<Eigen::Matrix<double, 3, 2>> tet_box_;   // inflated bounding box per tet: (min, max)
  std::vector<char> tet_valid_;
  std::vector<std::vector<VertexTetContact>> thread_contacts_;
};

// Smallest prime ≥ n (n ≥ 2).
int next_prime(int n);

}  // namespace tessera::collide
