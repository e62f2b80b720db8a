// Deformable collision detection by optimised spatial hashing (Teschner, Heidelberger, Müller,
// Pomeranets, Gross, "Optimized Spatial Hashing for Collision Detection of Deformable Objects",
// VMV 2003), as used by the hysteroscopy simulator of "A Flexible Framework for Highly-Modular
// Surgical Simulation Systems" (ISBMS 2006, §4).
//
// One update (detect()) follows Teschner et al. 2003, §4: every vertex of every object is entered into
// a 1D table by its grid cell, then every tetrahedron checks the vertices of the cells its bounding
// box overlaps:
//  1. vertex hashing — quantised coordinates q = ⌊(x − x_ref) 2¹⁰ / l⌋ (x_ref the first tet's first
//     node, 32-bit integers), cell (i, j, k) = q >> 10 = ⌊(x − x_ref) / l⌋, hashed as
//         H(i, j, k) = [((i p1) xor (j p2)) + k] mod n,  p1 = 73856093, p2 = 19349663
//     (products and sum in 32-bit unsigned arithmetic, n a prime). §4.2's function xors k p3 in
//     instead; adding k keeps its spread over (i, j) and makes the cells of one row (i, j, ·)
//     consecutive buckets. The vertices are then sorted by bucket with a counting sort into one flat
//     array (records for the barycentric test, 16-bit columns of q for the box filter);
//  2. tet pass, by tet groups (CollisionTopology: tets sharing nodes, at most 8 nodes, e.g. the six
//     tets of a hex). A group's box in quantised coordinates (its nodes' q, inflated) is swept once:
//     every row of cells it overlaps — the row's cells k0..k1 are buckets b0 .. b0 + k1 − k0, one
//     contiguous run of the table (looked up cell by cell where the run wraps) — is filtered sixteen
//     vertices at a time (SSE2, q modulo 2¹⁶) for lying inside the box, and each survivor that lies in
//     that very row (hash collisions dropped by comparing cell indices, which also keeps a vertex at
//     most once) is kept with the group's own nodes. Each tet of the group then filters the kept
//     vertices against its own box, less its nodes, and tests each survivor with barycentric
//     coordinates
//         (λ1, λ2, λ3)ᵀ = D⁻¹ (p − x0),  D = [x1 − x0, x2 − x0, x3 − x0],  λ0 = 1 − λ1 − λ2 − λ3,
//     inside iff every λ_k ≥ −tolerance (§4.3), evaluated as |det D| λ from D's cofactors (no
//     division), formed only for tets that get such a vertex. The filters only ever keep more than
//     the barycentric test would: q is monotone in x. A group whose box covers more than 27 cells per
//     tet (tets far apart, or cells much smaller than the tets) is passed one tet at a time. A group
//     sweeps 4.5 rows for its 6 tets where a tet alone swept 3.5 (bench's myoma scene), and its tets
//     filter about 8 kept vertices instead of 30 found.
// Scenes must lie within 2²⁰ cells of x_ref (a tet beyond is a tessera::Error naming it).
// The tet pass runs on OpenMP threads, which take the groups in chunks as they ask; the paper keeps the hashing
// serial, and here each thread hashes all vertices into its own copy of the table (O(vertices + n),
// no shared writes, no barrier), the same table for any thread count. Each thread sorts its
// contacts, and the sorted lists are merged, so the contact list is the brute-force one — ordered by vertex (object, index), then tet (object, index) — for any
// cell size, table size and thread count. A vertex is not tested against the tets of its own object
// that use it (so a conforming mesh shows no contacts with itself).
//
// Penetration estimate per contact (the framework paper's fallback of §4.3; Heidelberger et al. 2004's
// consistent depth is not used): if the host tet owns boundary faces, the depth is the smallest
// distance from the vertex to those faces' planes and the direction that face's outward normal;
// otherwise the closest point on the boundary triangles that touch the host tet's nodes gives both,
// and if no node of the host tet is on the boundary, the closest point on the whole boundary.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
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
  // Tet groups of the detector's tet pass: tets sharing nodes, at most kMaxGroupTets on at most
  // kMaxGroupNodes distinct nodes. Group g is the tets group_tets[group_begin[g] .. [g + 1]) on the
  // nodes group_nodes[group_node_begin[g] .. [g + 1]); bit i of group_tet_mask[k] is set iff the
  // group's node i is one of tet group_tets[k]'s.
  static constexpr int kMaxGroupNodes = 8, kMaxGroupTets = 16;
  std::vector<int> group_begin;
  std::vector<int> group_tets;
  std::vector<int> group_node_begin;
  std::vector<int> group_nodes;
  std::vector<std::uint16_t> group_tet_mask;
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
  int num_threads = 0;                    // 0: OpenMP's default
};

// What one detect() did, for benchmarks. Phases: 0 input check (serial), 1 vertex hashing and 2 table
// (counting sort), both on every thread for its own copy, 3 tet pass, 4 merge of the sorted contact
// lists (serial).
struct SpatialHashStats {
  static constexpr int kPhases = 5;
  int threads = 0;                         // threads that ran the parallel phases
  double wall_s[kPhases] = {};             // as seen by the calling thread
  double max_thread_cpu_s[kPhases] = {};   // the busiest thread's CPU time: the phase's length on idle cores
  double sum_thread_cpu_s[kPhases] = {};
  long groups = 0;                         // tet groups passed (a group too spread out counts its tets)
  long group_cells = 0;                    // (group, cell) pairs
  long group_rows = 0;                     // (group, row) pairs: bucket runs swept
  long bucket_vertices = 0;                // vertices found in those runs, each tested against the group's box
  long kept_vertices = 0;                  // the groups' nodes and, of those found, the others inside the box
  long box_hits = 0;                       // (tet, kept vertex) pairs inside the tet's box, not its nodes
  long barycentric_tests = 0;              // of those, tested (all but those of degenerate tets)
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

namespace detail {
// A vertex as the tet pass's barycentric test reads it from the table: position, cell indices and
// global index (object offset + node). The box filter before it reads 16-bit columns instead.
struct HashedVertex {
  double x[3];
  std::int32_t cell[3];
  int vertex;
};
}  // namespace detail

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
  const SpatialHashStats& last_stats() const { return stats_; }

 private:
  // One OpenMP thread's share of an update, reused between updates (no allocation once warm).
  struct alignas(64) Worker {
    long groups = 0, group_cells = 0, group_rows = 0, bucket_vertices = 0, kept_vertices = 0, box_hits = 0,
         barycentric_tests = 0;
    // The thread's copy of the table. Per bucket b: its vertices are [bucket_begin[b], bucket_begin[b + 1])
    // of the table, sorted by bucket, then global index: records for the barycentric test, and 16-bit
    // columns of the quantised coordinates for the box filter (padded by 16 entries, so the filter's
    // sixteen-wide read at a range's start stays inside). Per global vertex: its place in the table.
    std::vector<int> bucket_begin;
    std::vector<detail::HashedVertex> vertices;
    std::vector<std::uint16_t> vertex_qx, vertex_qy, vertex_qz;
    std::vector<int> vertex_slot;
    // The tet pass's group: the table slots and 16-bit coordinates of the vertices inside its union
    // box (its nodes first), and the group that last placed each global vertex among its nodes.
    std::vector<int> group_slot;
    std::vector<std::uint16_t> group_qx, group_qy, group_qz;
    std::vector<int> vertex_group;
    long error_tet = -1;             // first tet (global) this thread could not hash
    std::string error;
    double cpu_s[SpatialHashStats::kPhases] = {};
    std::vector<VertexTetContact> contacts;
  };

  SpatialHashModel model_;
  double cell_size_m_ = 0.0;
  int table_size_ = 0;
  std::uint64_t table_size_inverse_ = 0;   // ⌊(2⁶⁴ − 1) / n⌋ + 1, for the remainder by multiplication
  std::vector<int> object_tet_offset_, object_vertex_offset_, object_group_offset_;
  // Per global vertex, shared by the threads: quantised coordinates (x, y, z, 0; see spatial_hash.cpp)
  // and bucket.
  std::vector<std::array<std::int32_t, 4>> vertex_q_;
  std::vector<std::uint32_t> vertex_bucket_;
  std::vector<Worker> workers_;
  std::vector<VertexTetContact> merged_;
  SpatialHashStats stats_;
};

// Smallest prime ≥ n (n ≥ 2).
int next_prime(int n);

}  // namespace tessera::collide
