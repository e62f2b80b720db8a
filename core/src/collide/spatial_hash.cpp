#include "tessera/collide/spatial_hash.hpp"

#include <emmintrin.h>   // SSE2: part of the x86-64 baseline
#include <omp.h>
#include <time.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "tessera/collide/closest_point.hpp"
#include "tessera/common/error.hpp"
#include "tessera/mesh/faces.hpp"

namespace tessera::collide {
namespace {

constexpr std::uint32_t kP1 = 73856093, kP2 = 19349663;
// A tet whose bounding box covers more cells than this is an Error (a cell size far too small for
// the mesh, or an exploded element) rather than an unbounded pass.
constexpr long kMaxCellsPerTet = 1L << 21;
// Below this many vertices plus tets an update runs on one thread: waking the team costs more than it saves.
constexpr long kMinParallelItems = 1024;
// Coordinates are quantised, relative to the first tet's first node, as q = ⌊(x − origin) 2¹⁰ / l⌋ in
// 32-bit integers: 1/1024 of a cell, cell index q >> 10. A tet whose box reaches beyond ±kMaxQuantum
// (2²⁰ cells) is an Error; vertices beyond are clamped past it, where no tet reaches.
constexpr int kQuantumBits = 10;
constexpr std::int64_t kMaxQuantum = std::int64_t{1} << 30;
constexpr double kClampQuantum = static_cast<double>(kMaxQuantum + (1 << kQuantumBits));
// Table entries the box filter takes at a time: two vectors of eight 16-bit lanes.
constexpr int kBlock = 16;
// Tet groups a thread takes at a time in the tet pass.
constexpr int kGroupsPerChunk = 32;

// A tet's barycentric test without a division: x0, |det D| and the rows c_k of |det D| D⁻¹, the
// cofactors (e2 × e3, e3 × e1, e1 × e2) of the edges e_k = x_k − x0, negated where det D < 0. Then
// μ = |det D| λ: μ_k = c_k · (p − x0) (k = 1..3), μ0 = |det D| − μ1 − μ2 − μ3.
struct TetFrame {
  double c[9];
  double x0[3];
  double det;
};

double thread_cpu_s() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The frame; false if det D is zero or not finite. Forced inline: as a call it cost the tet pass 5 %
// (bench's three scenes).
__attribute__((always_inline)) inline bool tet_frame(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1,
                                                     const Eigen::Vector3d& x2, const Eigen::Vector3d& x3,
                                                     TetFrame* t) {
  const Eigen::Vector3d e1 = x1 - x0, e2 = x2 - x0, e3 = x3 - x0;
  Eigen::Vector3d c1 = e2.cross(e3), c2 = e3.cross(e1), c3 = e1.cross(e2);
  double det = e1.dot(c1);
  if (!std::isfinite(det) || det == 0.0) return false;
  if (det < 0) det = -det, c1 = -c1, c2 = -c2, c3 = -c3;
  for (int a = 0; a < 3; ++a) {
    t->c[a] = c1[a];
    t->c[3 + a] = c2[a];
    t->c[6 + a] = c3[a];
    t->x0[a] = x0[a];
  }
  t->det = det;
  return true;
}

// A tet with a frame is degenerate if |det D| < ratio · (longest edge)³ (tested squared, no root) or
// an edge is zero or not finite. Decided only for a vertex the frame puts inside: a degenerate tet
// holds no vertex, so rejecting the others never depends on it.
bool degenerate(const TetFrame& t, const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
                const Eigen::Vector3d& x3, double degenerate_volume_ratio) {
  const double longest2 = std::max(std::max(std::max((x1 - x0).squaredNorm(), (x2 - x0).squaredNorm()),
                                            std::max((x3 - x0).squaredNorm(), (x2 - x1).squaredNorm())),
                                   std::max((x3 - x1).squaredNorm(), (x3 - x2).squaredNorm()));
  return !(longest2 > 0.0) || !std::isfinite(longest2) ||
         t.det * t.det < degenerate_volume_ratio * degenerate_volume_ratio * longest2 * longest2 * longest2;
}

// μ = |det D| λ of p; the one evaluation both the hashed and the brute-force detector use.
Eigen::Vector4d scaled_lambda(const TetFrame& t, const double* p) {
  const double d0 = p[0] - t.x0[0], d1 = p[1] - t.x0[1], d2 = p[2] - t.x0[2];
  const double m1 = t.c[0] * d0 + t.c[1] * d1 + t.c[2] * d2;
  const double m2 = t.c[3] * d0 + t.c[4] * d1 + t.c[5] * d2;
  const double m3 = t.c[6] * d0 + t.c[7] * d1 + t.c[8] * d2;
  return {t.det - m1 - m2 - m3, m1, m2, m3};
}

// Inside iff every λ_k ≥ −tolerance, i.e. μ_k ≥ −tolerance |det D|.
bool inside(const Eigen::Vector4d& mu, const TetFrame& t, double tolerance) { return mu.minCoeff() >= -tolerance * t.det; }

// ⌊v⌋ for |v| < 2⁶³ without a libm call (the x86-64 baseline has no SSE4.1 rounding instruction).
std::int64_t floor_to_int(double v) {
  const auto t = static_cast<std::int64_t>(v);
  return t - (static_cast<double>(t) > v);
}

// The hash of the cells (i, j, ·): a row along z. A cell's key is row_key(i, j) + k (32-bit), so the
// cells of one row take consecutive buckets (see the header).
std::uint32_t row_key(std::int64_t i, std::int64_t j) {
  return (static_cast<std::uint32_t>(i) * kP1) ^ (static_cast<std::uint32_t>(j) * kP2);
}

// Lane-wise signed 32-bit min and max (SSE4.1's pminsd / pmaxsd, not in the x86-64 baseline).
__m128i min_epi32(__m128i a, __m128i b) {
  const __m128i a_greater = _mm_cmpgt_epi32(a, b);
  return _mm_or_si128(_mm_and_si128(a_greater, b), _mm_andnot_si128(a_greater, a));
}
__m128i max_epi32(__m128i a, __m128i b) {
  const __m128i a_greater = _mm_cmpgt_epi32(a, b);
  return _mm_or_si128(_mm_and_si128(a_greater, a), _mm_andnot_si128(a_greater, b));
}

// h mod n by two multiplications instead of a division (Lemire, Kaser, Kurz, "Faster remainder by
// direct computation", Software: Practice and Experience 49(6), 2019, eq. 2 / algorithm 1): with
// M = ⌊(2⁶⁴ − 1) / n⌋ + 1, h mod n = ⌊((M h) mod 2⁶⁴) · n / 2⁶⁴⌋ for every 32-bit h and n. A division
// costs 14–46 cycles on the development machine's Zen 1 and runs once per (tet, cell) pair; written
// here because the packaged fast-division library (libdivide 3.0, Debian 12) gives quotients only.
std::uint32_t fast_mod(std::uint32_t h, std::uint64_t M, std::uint32_t n) {
  const std::uint64_t low = M * h;
  return static_cast<std::uint32_t>((static_cast<unsigned __int128>(low) * n) >> 64);
}

// Outward unit normal of boundary triangle f of `topo` (pointing away from the owner tet's opposite
// node, so it does not rely on the tet's orientation); zero for a zero-area triangle.
Eigen::Vector3d boundary_normal(const CollisionTopology& topo, const Eigen::Matrix3Xd& x, int f) {
  const Eigen::Vector3d a = x.col(topo.boundary_triangles(0, f));
  Eigen::Vector3d n = (x.col(topo.boundary_triangles(1, f)) - a).cross(x.col(topo.boundary_triangles(2, f)) - a);
  const double len = n.norm();
  if (!(len > 0)) return Eigen::Vector3d::Zero();
  n /= len;
  if ((x.col(topo.boundary_opposite[f]) - a).dot(n) > 0) n = -n;
  return n;
}

// The penetration estimate of the header: host tet's boundary face planes, else the closest boundary point.
void penetration(const CollisionTopology& topo, const Eigen::Matrix3Xd& x, int tet, const Eigen::Vector3d& p,
                 VertexTetContact* c) {
  double best = std::numeric_limits<double>::infinity();
  for (int q = topo.tet_boundary_begin[tet]; q < topo.tet_boundary_begin[tet + 1]; ++q) {
    const int f = topo.tet_boundary[q];
    const Eigen::Vector3d n = boundary_normal(topo, x, f);
    if (n.isZero()) continue;
    const double d = std::max(0.0, (x.col(topo.boundary_triangles(0, f)) - p).dot(n));
    if (d < best) best = d, c->depth_m = d, c->direction = n;
  }
  if (std::isfinite(best)) return;
  c->depth_m = 0.0;
  c->direction.setZero();
  auto try_triangle = [&](int f) {
    const Eigen::Vector3d q = closest_point_on_triangle(p, x.col(topo.boundary_triangles(0, f)),
                                                  x.col(topo.boundary_triangles(1, f)),
                                                  x.col(topo.boundary_triangles(2, f)));
    const double d = (q - p).norm();
    if (d < best) {
      best = d;
      c->depth_m = d;
      c->direction = d > 0 ? Eigen::Vector3d((q - p) / d) : boundary_normal(topo, x, f);
    }
  };
  for (int a = 0; a < 4; ++a) {
    const int node = topo.tets(a, tet);
    for (int q = topo.node_boundary_begin[node]; q < topo.node_boundary_begin[node + 1]; ++q)
      try_triangle(topo.node_boundary[q]);
  }
  if (std::isfinite(best)) return;
  for (int f = 0; f < topo.boundary_triangles.cols(); ++f) try_triangle(f);
}

// The brute-force order: vertex (object, index), then tet (object, index).
bool contact_order(const VertexTetContact& a, const VertexTetContact& b) {
  if (a.vertex_object != b.vertex_object) return a.vertex_object < b.vertex_object;
  if (a.vertex != b.vertex) return a.vertex < b.vertex;
  if (a.tet_object != b.tet_object) return a.tet_object < b.tet_object;
  return a.tet < b.tet;
}

bool uses_node(const CollisionTopology& topo, int tet, int node) {
  return (topo.tets.col(tet).array() == node).any();
}

void check_inputs(const std::vector<const CollisionTopology*>& objects,
                  const std::vector<const Eigen::Matrix3Xd*>& positions_m) {
  if (objects.size() != positions_m.size())
    throw Error("collision objects and position sets differ in number (" + std::to_string(objects.size()) + " vs " +
                std::to_string(positions_m.size()) + ")");
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const std::string field = "collision object " + std::to_string(o);
    if (!objects[o] || !positions_m[o]) throw Error("missing topology or positions", {"", 0, field, -1});
    const CollisionTopology& topo = *objects[o];
    if (topo.group_begin.empty() || topo.group_begin.back() != topo.tets.cols() ||
        topo.group_node_begin.size() != topo.group_begin.size() ||
        static_cast<Eigen::Index>(topo.group_tets.size()) != topo.tets.cols() ||
        topo.group_tet_mask.size() != topo.group_tets.size())
      throw Error("topology's tet groups do not match its tets (build it with make_collision_topology)", {"", 0, field, -1});
    const Eigen::Matrix3Xd& x = *positions_m[o];
    if (x.cols() != objects[o]->num_nodes)
      throw Error("has " + std::to_string(x.cols()) + " positions for " + std::to_string(objects[o]->num_nodes) +
                      " nodes",
                  {"", 0, field, -1});
    for (int i = 0; i < x.cols(); ++i)
      if (!x.col(i).allFinite()) throw Error("non-finite node position", {"", 0, field, i});
  }
}

// The tet groups of CollisionTopology, greedily: the lowest tet not yet grouped starts a group, which
// then takes, while it has fewer than kMaxGroupTets tets, the ungrouped tet on its nodes that adds the
// fewest nodes (the lowest such), as long as the nodes stay at most kMaxGroupNodes. On a hex mesh split
// into tets a group is a hex's tets; the mesh's tet order does not matter.
void form_groups(CollisionTopology* topo) {
  const Eigen::Matrix4Xi& tets = topo->tets;
  const int num_tets = static_cast<int>(tets.cols());
  std::vector<int> node_tets_begin(topo->num_nodes + 1, 0), node_tets(4 * static_cast<std::size_t>(num_tets));
  for (int t = 0; t < num_tets; ++t)
    for (int a = 0; a < 4; ++a) ++node_tets_begin[tets(a, t) + 1];
  for (int i = 0; i < topo->num_nodes; ++i) node_tets_begin[i + 1] += node_tets_begin[i];
  std::vector<int> fill(node_tets_begin.begin(), node_tets_begin.end() - 1);
  for (int t = 0; t < num_tets; ++t)
    for (int a = 0; a < 4; ++a) node_tets[fill[tets(a, t)]++] = t;
  std::vector<char> grouped(num_tets, 0);
  std::vector<int> nodes, members, node_group(topo->num_nodes, -1);   // node_group: the seed of the node's group
  auto place = [&](int node) { return static_cast<int>(std::find(nodes.begin(), nodes.end(), node) - nodes.begin()); };
  topo->group_begin.assign(1, 0);
  topo->group_node_begin.assign(1, 0);
  topo->group_tets.clear();
  topo->group_nodes.clear();
  topo->group_tet_mask.clear();
  for (int seed = 0; seed < num_tets; ++seed) {
    if (grouped[seed]) continue;
    nodes.clear();
    members.clear();
    for (int t = seed; t >= 0;) {
      for (int a = 0; a < 4; ++a)
        if (node_group[tets(a, t)] != seed) node_group[tets(a, t)] = seed, nodes.push_back(tets(a, t));
      members.push_back(t);
      grouped[t] = 1;
      if (static_cast<int>(members.size()) == CollisionTopology::kMaxGroupTets) break;
      int best = -1, best_added = 5;
      for (std::size_t i = 0; i < nodes.size(); ++i)
        for (int k = node_tets_begin[nodes[i]]; k < node_tets_begin[nodes[i] + 1]; ++k) {
          const int u = node_tets[k];
          if (grouped[u]) continue;
          int more = 0;
          for (int a = 0; a < 4; ++a) more += node_group[tets(a, u)] != seed;
          if (static_cast<int>(nodes.size()) + more <= CollisionTopology::kMaxGroupNodes &&
              (more < best_added || (more == best_added && u < best)))
            best = u, best_added = more;
        }
      t = best;
    }
    for (const int t : members) {
      std::uint16_t mask = 0;
      for (int a = 0; a < 4; ++a) mask = static_cast<std::uint16_t>(mask | (1u << place(tets(a, t))));
      topo->group_tets.push_back(t);
      topo->group_tet_mask.push_back(mask);
    }
    topo->group_nodes.insert(topo->group_nodes.end(), nodes.begin(), nodes.end());
    topo->group_begin.push_back(static_cast<int>(topo->group_tets.size()));
    topo->group_node_begin.push_back(static_cast<int>(topo->group_nodes.size()));
  }
}

}  // namespace

int next_prime(int n) {
  if (n <= 2) return 2;
  for (int c = n | 1;; c += 2) {
    bool prime = true;
    for (int d = 3; static_cast<long>(d) * d <= c; d += 2)
      if (c % d == 0) {
        prime = false;
        break;
      }
    if (prime) return c;
  }
}

CollisionTopology make_collision_topology(const Eigen::Matrix4Xi& tets, int num_nodes, bool self_collision) {
  if (num_nodes < 0) throw Error("negative node count", {"", 0, "num_nodes", -1});
  for (int t = 0; t < tets.cols(); ++t)
    for (int a = 0; a < 4; ++a) {
      if (tets(a, t) < 0 || tets(a, t) >= num_nodes)
        throw Error("node index " + std::to_string(tets(a, t)) + " outside [0, " + std::to_string(num_nodes) + ")",
                    {"", 0, "tets", t});
      for (int b = 0; b < a; ++b)
        if (tets(a, t) == tets(b, t))
          throw Error("tet repeats node " + std::to_string(tets(a, t)), {"", 0, "tets", t});
    }
  CollisionTopology topo;
  topo.num_nodes = num_nodes;
  topo.tets = tets;
  topo.self_collision = self_collision;
  form_groups(&topo);
  mesh::TetMesh m;
  m.tets = tets;
  const std::vector<mesh::OrientedFace> faces = mesh::sorted_faces(m);
  std::vector<int> boundary;
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i + 1;
    while (j < faces.size() && faces[j].key == faces[i].key) ++j;
    if (j == i + 1) boundary.push_back(static_cast<int>(i));
    i = j;
  }
  topo.boundary_triangles.resize(3, static_cast<int>(boundary.size()));
  topo.tet_boundary_begin.assign(tets.cols() + 1, 0);
  for (std::size_t b = 0; b < boundary.size(); ++b) {
    const mesh::OrientedFace& f = faces[boundary[b]];
    for (int a = 0; a < 3; ++a) topo.boundary_triangles(a, b) = tets(mesh::kTetFaces[f.local][a], f.tet);
    topo.boundary_owner_tet.push_back(f.tet);
    topo.boundary_opposite.push_back(tets(f.local, f.tet));
    ++topo.tet_boundary_begin[f.tet + 1];
  }
  for (int t = 0; t < tets.cols(); ++t) topo.tet_boundary_begin[t + 1] += topo.tet_boundary_begin[t];
  topo.tet_boundary.resize(boundary.size());
  std::vector<int> fill(topo.tet_boundary_begin.begin(), topo.tet_boundary_begin.end() - 1);
  for (std::size_t b = 0; b < boundary.size(); ++b) topo.tet_boundary[fill[topo.boundary_owner_tet[b]]++] = b;
  topo.node_boundary_begin.assign(num_nodes + 1, 0);
  for (std::size_t b = 0; b < boundary.size(); ++b)
    for (int a = 0; a < 3; ++a) ++topo.node_boundary_begin[topo.boundary_triangles(a, b) + 1];
  for (int i = 0; i < num_nodes; ++i) topo.node_boundary_begin[i + 1] += topo.node_boundary_begin[i];
  topo.node_boundary.resize(3 * boundary.size());
  fill.assign(topo.node_boundary_begin.begin(), topo.node_boundary_begin.end() - 1);
  for (std::size_t b = 0; b < boundary.size(); ++b)
    for (int a = 0; a < 3; ++a) topo.node_boundary[fill[topo.boundary_triangles(a, b)]++] = b;
  return topo;
}

bool barycentric_coordinates(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
                             const Eigen::Vector3d& x3, const Eigen::Vector3d& p, double degenerate_volume_ratio,
                             Eigen::Vector4d* lambda) {
  TetFrame t;
  if (!tet_frame(x0, x1, x2, x3, &t) || degenerate(t, x0, x1, x2, x3, degenerate_volume_ratio)) return false;
  *lambda = scaled_lambda(t, p.data()) / t.det;
  return true;
}

SpatialHash::SpatialHash(SpatialHashModel model) : model_(model) {
  if (!(model_.cell_size_m >= 0.0) || !std::isfinite(model_.cell_size_m))
    throw Error("cell size must be finite and >= 0", {"", 0, "cell_size_m", -1});
  if (model_.table_size < 0) throw Error("table size must be >= 0", {"", 0, "table_size", -1});
  if (!(model_.barycentric_tolerance >= 0.0) || !(model_.barycentric_tolerance < 0.5))
    throw Error("barycentric tolerance must be in [0, 0.5)", {"", 0, "barycentric_tolerance", -1});
  if (!(model_.degenerate_volume_ratio >= 0.0) || !std::isfinite(model_.degenerate_volume_ratio))
    throw Error("degenerate volume ratio must be finite and >= 0", {"", 0, "degenerate_volume_ratio", -1});
  if (model_.num_threads < 0) throw Error("thread count must be >= 0", {"", 0, "num_threads", -1});
}

void SpatialHash::detect(const std::vector<const CollisionTopology*>& objects,
                         const std::vector<const Eigen::Matrix3Xd*>& positions_m,
                         std::vector<VertexTetContact>* contacts) {
  const double wall0 = omp_get_wtime(), cpu0 = thread_cpu_s();
  check_inputs(objects, positions_m);
  contacts->clear();
  const int num_objects = static_cast<int>(objects.size());
  object_tet_offset_.assign(num_objects + 1, 0);
  object_group_offset_.assign(num_objects + 1, 0);
  object_vertex_offset_.assign(num_objects + 1, 0);
  for (int o = 0; o < num_objects; ++o) {
    object_tet_offset_[o + 1] = object_tet_offset_[o] + static_cast<int>(objects[o]->tets.cols());
    object_group_offset_[o + 1] = object_group_offset_[o] + static_cast<int>(objects[o]->group_begin.size()) - 1;
    object_vertex_offset_[o + 1] = object_vertex_offset_[o] + objects[o]->num_nodes;
  }
  const long num_tets = object_tet_offset_.back(), num_vertices = object_vertex_offset_.back();
  const long num_groups = object_group_offset_.back();
  if (cell_size_m_ == 0.0) {
    cell_size_m_ = model_.cell_size_m;
    if (cell_size_m_ == 0.0) {
      // Teschner et al. 2003, §5: the cell size that performs best is the mean edge length.
      double sum = 0.0;
      long count = 0;
      for (int o = 0; o < num_objects; ++o)
        for (int t = 0; t < objects[o]->tets.cols(); ++t)
          for (int a = 0; a < 4; ++a)
            for (int b = a + 1; b < 4; ++b, ++count)
              sum += (positions_m[o]->col(objects[o]->tets(a, t)) - positions_m[o]->col(objects[o]->tets(b, t))).norm();
      cell_size_m_ = count > 0 && sum > 0 ? sum / count : 1.0;
    }
  }
  if (table_size_ == 0) {
    table_size_ = model_.table_size > 0 ? model_.table_size
                                        : next_prime(static_cast<int>(std::max(2L, 2 * (num_vertices + num_tets))));
    table_size_inverse_ = ~std::uint64_t{0} / static_cast<std::uint32_t>(table_size_) + 1;
  }
  const int n = table_size_;
  const std::uint64_t M = table_size_inverse_;
  const double s = (1 << kQuantumBits) / cell_size_m_;   // quanta per metre
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (int o = 0; o < num_objects; ++o)
    if (objects[o]->tets.cols() > 0) {
      origin = positions_m[o]->col(objects[o]->tets(0, 0));
      break;
    }
  const double margin_scale = 4.0 * model_.barycentric_tolerance + 1e-6;
  // Below this extent (quanta) the inflation margin_scale (extent + 2) is under one quantum.
  const std::int64_t small_extent = static_cast<std::int64_t>(std::min(1e9, 1.0 / margin_scale)) - 2;
  const double tolerance = model_.barycentric_tolerance;
  const double degenerate_ratio = model_.degenerate_volume_ratio;
  const int threads = num_vertices + num_tets < kMinParallelItems ? 1
                      : model_.num_threads > 0                    ? model_.num_threads
                                                                  : omp_get_max_threads();
  if (static_cast<int>(workers_.size()) < threads) workers_.resize(threads);
  vertex_q_.resize(num_vertices);
  vertex_bucket_.resize(num_vertices);
  stats_ = SpatialHashStats{};
  stats_.wall_s[0] = omp_get_wtime() - wall0;
  stats_.max_thread_cpu_s[0] = stats_.sum_thread_cpu_s[0] = thread_cpu_s() - cpu0;
  double wall_mark[3] = {};
  int team = 1;

#pragma omp parallel num_threads(threads)
  {
    const int tid = omp_get_thread_num(), nt = omp_get_num_threads();
    Worker& w = workers_[tid];
    double cpu_mark = thread_cpu_s();
    auto end_phase = [&](int phase) {
      const double now = thread_cpu_s();
      w.cpu_s[phase] = now - cpu_mark;
      cpu_mark = now;
    };
    auto object_of = [](const std::vector<int>& offset, long global) {
      return static_cast<int>(std::upper_bound(offset.begin(), offset.end(), global) - offset.begin()) - 1;
    };

    // Phase 1 splits the vertices among the threads, into shared arrays that are read-only after a
    // barrier; phase 2 builds the table, every thread its own copy from all vertices (the paper keeps
    // the hashing serial). One table written by all threads and read by all moved it between the
    // cores' caches every update: on two threads the table phase took 2.3× its one-thread time and
    // the tet pass 1.16× half its one-thread time (3 polyps scene), where the copy costs every thread
    // 0.05 ms and no barrier; the tet pass also writes to its thread's copy (hidden nodes).
    w.vertex_slot.resize(num_vertices);
    w.vertices.resize(num_vertices);
    for (std::vector<std::uint16_t>* column : {&w.vertex_qx, &w.vertex_qy, &w.vertex_qz})
      column->resize(num_vertices + kBlock, 0);
    w.bucket_begin.resize(n + 1);

    // Phase 1, vertex hashing: quantised coordinates q = ⌊(x − origin) s⌋, s = 2¹⁰ / l, clamped to
    // ±(kMaxQuantum + 2¹⁰) (beyond every cell a tet may reach, checked below), then the cell
    // q >> 10 and its bucket.
    {
      const long v_begin = num_vertices * tid / nt, v_end = num_vertices * (tid + 1) / nt;
      for (int o = v_begin < v_end ? object_of(object_vertex_offset_, v_begin) : num_objects; o < num_objects; ++o) {
        const Eigen::Matrix3Xd& x = *positions_m[o];
        const int vo = object_vertex_offset_[o];
        const int i_end = static_cast<int>(std::min<long>(x.cols(), v_end - vo));
        for (int i = static_cast<int>(std::max<long>(0, v_begin - vo)); i < i_end; ++i) {
          std::int32_t* q = vertex_q_[vo + i].data();
          for (int a = 0; a < 3; ++a)
            q[a] = static_cast<std::int32_t>(floor_to_int(std::min(kClampQuantum, std::max(-kClampQuantum, (x(a, i) - origin[a]) * s))));
          q[3] = 0;
          vertex_bucket_[vo + i] = fast_mod(row_key(q[0] >> kQuantumBits, q[1] >> kQuantumBits) +
                                                static_cast<std::uint32_t>(q[2] >> kQuantumBits),
                                            M, n);
        }
        if (i_end < x.cols()) break;
      }
    }
#pragma omp barrier
    end_phase(1);
    if (tid == 0) wall_mark[0] = omp_get_wtime(), team = nt;

    // Phase 2, table: a counting sort by bucket — counts, their running sum, then slots handed out
    // from each bucket's end down in decreasing global index, so a bucket lists its vertices in
    // increasing global index.
    {
      int* end_of = w.bucket_begin.data();
      std::fill(end_of, end_of + n + 1, 0);
      for (long gv = 0; gv < num_vertices; ++gv) ++end_of[vertex_bucket_[gv]];
      for (int b = 1; b <= n; ++b) end_of[b] += end_of[b - 1];   // end_of[b]: one past bucket b's last slot
      for (int o = num_objects - 1; o >= 0; --o) {
        const Eigen::Matrix3Xd& x = *positions_m[o];
        for (int i = static_cast<int>(x.cols()) - 1; i >= 0; --i) {
          const long gv = object_vertex_offset_[o] + i;
          const int slot = --end_of[vertex_bucket_[gv]];
          const std::int32_t* q = vertex_q_[gv].data();
          detail::HashedVertex& h = w.vertices[slot];
          for (int a = 0; a < 3; ++a) h.x[a] = x(a, i), h.cell[a] = q[a] >> kQuantumBits;
          h.vertex = static_cast<int>(gv);
          w.vertex_qx[slot] = static_cast<std::uint16_t>(q[0]);
          w.vertex_qy[slot] = static_cast<std::uint16_t>(q[1]);
          w.vertex_qz[slot] = static_cast<std::uint16_t>(q[2]);
          w.vertex_slot[gv] = slot;
        }
      }
      // Now bucket_begin[b] is bucket b's first slot, and bucket_begin[n] = vertices.
    }
    end_phase(2);
    if (tid == 0) wall_mark[1] = omp_get_wtime();

    // Phase 3, tet pass over the objects' tet groups (CollisionTopology). A group sweeps the rows of
    // its box once: its own nodes are placed first in the group's columns, and the sweep adds the
    // other vertices inside that box; each tet of the group then filters only those columns.
    w.contacts.clear();
    w.error_tet = -1;
    w.groups = w.group_cells = w.group_rows = w.bucket_vertices = w.kept_vertices = w.box_hits = w.barycentric_tests = 0;
    w.vertex_group.assign(num_vertices, -1);
    {
      long groups = 0, group_cells = 0, group_rows = 0, bucket_vertices = 0, kept_vertices = 0, box_hits = 0,
           barycentric_tests = 0;
      const detail::HashedVertex* table = w.vertices.data();
      const __m128i* vertex_q = reinterpret_cast<const __m128i*>(vertex_q_.data());
      std::uint16_t* table_qx = w.vertex_qx.data();
      const std::uint16_t *table_qy = w.vertex_qy.data(), *table_qz = w.vertex_qz.data();
      const int* begin_of = w.bucket_begin.data();
      const int* vertex_slot = w.vertex_slot.data();
      int* vertex_group = w.vertex_group.data();
      // A group keeps every vertex at most once; the columns are padded for the filter's sixteen-wide read.
      w.group_slot.resize(num_vertices + kBlock);
      for (std::vector<std::uint16_t>* column : {&w.group_qx, &w.group_qy, &w.group_qz}) column->resize(num_vertices + kBlock, 0);
      int* kept_slot = w.group_slot.data();
      std::uint16_t *kept_qx = w.group_qx.data(), *kept_qy = w.group_qy.data(), *kept_qz = w.group_qz.data();
      // Lanes of the sixteen entries e .. e + 15 of the columns (qx, qy, qz) inside the box (lo, width)
      // (bit i: entry e + i). Per axis, d = q − lo modulo 2¹⁶, then d − width saturated at 0 is zero
      // iff d ≤ width: a vertex inside the box has 0 ≤ q − lo ≤ width < 2¹⁶, so it always passes.
      struct Box16 {
        __m128i lo[3], width[3];
      };
      // The filter's box from a node box (q_min, q_max) inflated by Δ (32-bit lanes: boxes are passed
      // only within range): lows modulo 2¹⁶ and widths (0xFFFF, every vertex passes that axis, for a
      // box 2¹⁶ − 1 quanta or wider), each broadcast to the eight 16-bit lanes in registers.
      auto box16_of = [](__m128i q_min, __m128i q_max, __m128i inflate) __attribute__((always_inline)) {
        const __m128i lo = _mm_sub_epi32(q_min, inflate);
        // min(hi, lo + 0xFFFF) − lo: hi − lo itself may be 2³¹ for a box spanning the whole range.
        const __m128i width =
            _mm_sub_epi32(min_epi32(_mm_add_epi32(q_max, inflate), _mm_add_epi32(lo, _mm_set1_epi32(0xFFFF))), lo);
        auto words = [](__m128i v) { return _mm_shufflehi_epi16(_mm_shufflelo_epi16(v, 0), 0); };
        Box16 b;
        b.lo[0] = words(_mm_shuffle_epi32(lo, _MM_SHUFFLE(0, 0, 0, 0)));
        b.lo[1] = words(_mm_shuffle_epi32(lo, _MM_SHUFFLE(1, 1, 1, 1)));
        b.lo[2] = words(_mm_shuffle_epi32(lo, _MM_SHUFFLE(2, 2, 2, 2)));
        b.width[0] = words(_mm_shuffle_epi32(width, _MM_SHUFFLE(0, 0, 0, 0)));
        b.width[1] = words(_mm_shuffle_epi32(width, _MM_SHUFFLE(1, 1, 1, 1)));
        b.width[2] = words(_mm_shuffle_epi32(width, _MM_SHUFFLE(2, 2, 2, 2)));
        return b;
      };
      auto inside16 = [](const Box16& b, const std::uint16_t* qx, const std::uint16_t* qy, const std::uint16_t* qz,
                         int e) __attribute__((always_inline)) {
        auto outside8 = [&](int f) {
          const __m128i dx = _mm_sub_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(qx + f)), b.lo[0]);
          const __m128i dy = _mm_sub_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(qy + f)), b.lo[1]);
          const __m128i dz = _mm_sub_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(qz + f)), b.lo[2]);
          return _mm_or_si128(_mm_or_si128(_mm_subs_epu16(dx, b.width[0]), _mm_subs_epu16(dy, b.width[1])),
                              _mm_subs_epu16(dz, b.width[2]));
        };
        const __m128i zero = _mm_setzero_si128();
        return _mm_movemask_epi8(_mm_packs_epi16(_mm_cmpeq_epi16(outside8(e), zero), _mm_cmpeq_epi16(outside8(e + 8), zero)));
      };
      auto lane = [](__m128i v, int a) {
        return static_cast<std::int64_t>(_mm_cvtsi128_si32(a == 0 ? v : a == 1 ? _mm_shuffle_epi32(v, _MM_SHUFFLE(3, 2, 1, 1))
                                                                           : _mm_shuffle_epi32(v, _MM_SHUFFLE(3, 2, 1, 2))));
      };
      // One group of object o: tets group_tets[0 .. count) on the distinct nodes nodes[0 .. num_nodes)
      // (object-local), tet m's own nodes the bits of own_mask[m]; `stamp` names it in vertex_group.
      // False if its union box is out of range or covers more cells than 27 per tet (tets far apart:
      // the caller then passes its tets one at a time); a single tet out of range or over
      // kMaxCellsPerTet records this thread's error.
      auto pass_group = [&](int o, const int* group_tets, int count, const int* nodes, int num_nodes,
                            const std::uint16_t* own_mask, int stamp) -> bool {
        const CollisionTopology& topo = *objects[o];
        const int vo = object_vertex_offset_[o];
        __m128i u_min = vertex_q[vo + nodes[0]], u_max = u_min;
        for (int i = 1; i < num_nodes; ++i) {
          const __m128i q = vertex_q[vo + nodes[i]];
          u_min = min_epi32(u_min, q), u_max = max_epi32(u_max, q);
        }
        // The boxes, in quantised coordinates: the nodes' (q is monotone in x, so every point of the
        // nodes' box maps into it), inflated by Δ quanta so that each holds every point the λ ≥ −tol
        // test accepts — within 4 tol (box extent) of the nodes' box, plus a rounding allowance of
        // 1e-6 of the extent, plus one quantum for the rounding of q. The union's extent bounds each
        // tet's, so one Δ serves the group.
        const __m128i q_ext = _mm_sub_epi32(u_max, u_min);
        const __m128i q_ext2 = max_epi32(q_ext, _mm_shuffle_epi32(q_ext, _MM_SHUFFLE(3, 0, 2, 1)));
        const std::int64_t extent = _mm_cvtsi128_si32(max_epi32(q_ext2, _mm_shuffle_epi32(q_ext, _MM_SHUFFLE(3, 1, 0, 2))));
        const std::int64_t inflate =
            extent < small_extent ? 2 : 2 + static_cast<std::int64_t>(margin_scale * static_cast<double>(extent + 2));
        std::int64_t q_lo[3], q_hi[3];
        for (int a = 0; a < 3; ++a) q_lo[a] = lane(u_min, a) - inflate, q_hi[a] = lane(u_max, a) + inflate;
        TetFrame frame;
        int frame_state = 0;   // 0: not formed yet, 1: formed, 2: formed and not degenerate, −1: degenerate
        int t = group_tets[0];   // the tet whose frame is formed
        const Eigen::Matrix3Xd& x = *positions_m[o];
        auto form_frame = [&] {
          frame_state = tet_frame(x.col(topo.tets(0, t)), x.col(topo.tets(1, t)), x.col(topo.tets(2, t)),
                                  x.col(topo.tets(3, t)), &frame) ? 1 : -1;
        };
        auto check_degenerate = [&] {
          frame_state = degenerate(frame, x.col(topo.tets(0, t)), x.col(topo.tets(1, t)), x.col(topo.tets(2, t)),
                                   x.col(topo.tets(3, t)), degenerate_ratio) ? -1 : 2;
        };
        const bool out_of_range = std::min(std::min(q_lo[0], q_lo[1]), q_lo[2]) < -kMaxQuantum ||
                                  std::max(std::max(q_hi[0], q_hi[1]), q_hi[2]) > kMaxQuantum;
        const std::int64_t i0 = q_lo[0] >> kQuantumBits, i1 = q_hi[0] >> kQuantumBits;
        const std::int64_t j0 = q_lo[1] >> kQuantumBits, j1 = q_hi[1] >> kQuantumBits;
        const std::int64_t k0 = q_lo[2] >> kQuantumBits, k1 = q_hi[2] >> kQuantumBits;
        const std::int64_t cells = out_of_range ? 0 : (i1 - i0 + 1) * (j1 - j0 + 1) * (k1 - k0 + 1);
        if (count > 1 && (out_of_range || cells > 27 * count)) return false;
        if (out_of_range || cells > kMaxCellsPerTet) {
          form_frame();
          if (frame_state > 0) check_degenerate();
          if (frame_state < 0) return true;   // a degenerate tet never holds a vertex
          const long g = object_tet_offset_[o] + t;
          if (w.error_tet >= 0 && w.error_tet < g) return true;
          w.error_tet = g;
          w.error = out_of_range ? "tet lies more than 2^20 hash cells of " + std::to_string(cell_size_m_) +
                                       " m from the first tet's first node"
                                 : "tet covers more than " + std::to_string(kMaxCellsPerTet) + " hash cells of " +
                                       std::to_string(cell_size_m_) + " m";
          return true;
        }
        // The group's columns: its nodes first (with self-collision on), each hidden from the sweep for
        // the group's duration — its x quantum in this thread's table is the box's low corner − 1,
        // 0xFFFF quanta past its width — and, for a box 0xFFFF wide, told by its stamp.
        int kept = 0;
        const std::uint16_t hidden = static_cast<std::uint16_t>(q_lo[0] - 1);
        if (topo.self_collision)
          for (; kept < num_nodes; ++kept) {
            const int slot = vertex_slot[vo + nodes[kept]];
            vertex_group[vo + nodes[kept]] = stamp;
            kept_slot[kept] = slot;
            kept_qx[kept] = table_qx[slot], kept_qy[kept] = table_qy[slot], kept_qz[kept] = table_qz[slot];
            table_qx[slot] = hidden;
          }
        // With self-collision off, no vertex of the group's object is kept.
        const int other_begin = topo.self_collision ? 0 : vo, other_end = topo.self_collision ? 0 : object_vertex_offset_[o + 1];
        // Then the other vertices inside the union box: a row's table entries [e, e_end) sixteen at a
        // time; a lane is kept if it is one of the range's, inside the box, and its cell is in row
        // (ri, rj) — or is cell (ri, rj, rk) where the row is looked up cell by cell: a vertex of
        // another row or cell in the same buckets (a hash collision) is kept on the visit of its own,
        // which the box covers if the vertex is inside, so each vertex once.
        const __m128i inflate_v = _mm_set1_epi32(static_cast<int>(inflate));
        const Box16 union16 = box16_of(u_min, u_max, inflate_v);
        auto sweep = [&](int e, int e_end, std::int64_t ri, std::int64_t rj, std::int64_t rk, bool whole_row)
            __attribute__((always_inline)) {
          bucket_vertices += e_end - e;
          do {
            const int left = e_end - e;
            int lanes = inside16(union16, table_qx, table_qy, table_qz, e) & (left >= kBlock ? 0xFFFF : (1 << left) - 1);
            while (lanes != 0) {
              const int slot = e + __builtin_ctz(lanes);
              lanes &= lanes - 1;
              const detail::HashedVertex& v = table[slot];
              if (v.cell[0] != ri || v.cell[1] != rj || (!whole_row && v.cell[2] != rk) ||
                  (v.vertex >= other_begin && v.vertex < other_end) || vertex_group[v.vertex] == stamp)
                continue;
              kept_slot[kept] = slot;
              kept_qx[kept] = table_qx[slot], kept_qy[kept] = table_qy[slot], kept_qz[kept] = table_qz[slot];
              ++kept;
            }
          } while ((e += kBlock) < e_end);
        };
        // One flat loop over the box's rows (i, j), advanced like an odometer without branches (nested
        // loops of 1–3 trips each cost a mispredicted exit per level). A row's cells k0..k1 take
        // consecutive buckets b0 .. b0 + k1 − k0, hence one contiguous run of the sorted table, unless
        // row_key + k wraps at 2³² or the bucket index at n within the row; such a row is looked up
        // cell by cell.
        const long num_rows = (i1 - i0 + 1) * (j1 - j0 + 1);
        const std::uint32_t run = static_cast<std::uint32_t>(k1 - k0);
        ++groups;
        group_cells += num_rows * (k1 - k0 + 1);
        group_rows += num_rows;
        std::int64_t i = i0, j = j0;
        for (long row = 0; row < num_rows; ++row) {
          const std::int64_t ri = i, rj = j;
          const bool wrap_j = j == j1;
          j = wrap_j ? j0 : j + 1;
          i += wrap_j;
          const std::uint32_t h0 = row_key(ri, rj) + static_cast<std::uint32_t>(k0);
          const std::uint32_t b0 = fast_mod(h0, M, n);
          if (h0 <= UINT32_MAX - run && b0 + run < static_cast<std::uint32_t>(n)) {
            sweep(begin_of[b0], begin_of[b0 + run + 1], ri, rj, 0, true);
            continue;
          }
          for (std::int64_t k = k0; k <= k1; ++k) {
            const std::uint32_t b = fast_mod(row_key(ri, rj) + static_cast<std::uint32_t>(k), M, n);
            sweep(begin_of[b], begin_of[b + 1], ri, rj, k, false);
          }
        }
        if (topo.self_collision)
          for (int a = 0; a < num_nodes; ++a) table_qx[kept_slot[a]] = kept_qx[a];
        kept_vertices += kept;
        // Each tet: the kept vertices inside its own box, less its nodes, to the barycentric test.
        for (int m = 0; m < count; ++m) {
          t = group_tets[m];
          const __m128i a = vertex_q[vo + topo.tets(0, t)], b = vertex_q[vo + topo.tets(1, t)];
          const __m128i c = vertex_q[vo + topo.tets(2, t)], d = vertex_q[vo + topo.tets(3, t)];
          const __m128i t_min = min_epi32(min_epi32(a, b), min_epi32(c, d)), t_max = max_epi32(max_epi32(a, b), max_epi32(c, d));
          const Box16 tet16 = box16_of(t_min, t_max, inflate_v);
          const int own = topo.self_collision ? own_mask[m] : 0;
          frame_state = 0;
          for (int e = 0; e < kept && frame_state >= 0; e += kBlock) {
            const int left = kept - e;
            int lanes = inside16(tet16, kept_qx, kept_qy, kept_qz, e) & (left >= kBlock ? 0xFFFF : (1 << left) - 1) &
                        ~(e == 0 ? own : 0);
            while (lanes != 0) {
              const detail::HashedVertex& v = table[kept_slot[e + __builtin_ctz(lanes)]];
              lanes &= lanes - 1;
              ++box_hits;
              if (frame_state == 0) form_frame();
              if (frame_state < 0) break;   // a degenerate tet holds no vertex
              ++barycentric_tests;
              const Eigen::Vector4d mu = scaled_lambda(frame, v.x);
              if (!inside(mu, frame, tolerance)) continue;
              if (frame_state == 1) check_degenerate();
              if (frame_state < 0) break;
              VertexTetContact contact;
              contact.vertex_object = object_of(object_vertex_offset_, v.vertex);
              contact.vertex = v.vertex - object_vertex_offset_[contact.vertex_object];
              contact.tet_object = o;
              contact.tet = t;
              contact.barycentric = mu / frame.det;
              penetration(topo, *positions_m[o], t, Eigen::Map<const Eigen::Vector3d>(v.x), &contact);
              w.contacts.push_back(contact);
            }
          }
        }
        return true;
      };
      // Groups in chunks, handed out as threads ask (costs differ between regions: equal ranges left one
      // thread 8 % more of the 3 polyps scene's pass). Every group is passed, even after an error, and
      // each thread keeps its lowest erring tet, so the error reported is the lowest of all.
      int o = 0;
#pragma omp for schedule(dynamic, kGroupsPerChunk) nowait
      for (long g = 0; g < num_groups; ++g) {
        while (g >= object_group_offset_[o + 1]) ++o;
        while (g < object_group_offset_[o]) --o;
        const CollisionTopology& topo = *objects[o];
        const int gl = static_cast<int>(g - object_group_offset_[o]);
        const int first = topo.group_begin[gl], count = topo.group_begin[gl + 1] - first;
        const int node_begin = topo.group_node_begin[gl];
        if (pass_group(o, &topo.group_tets[first], count, &topo.group_nodes[node_begin],
                       topo.group_node_begin[gl + 1] - node_begin, &topo.group_tet_mask[first], static_cast<int>(g)))
          continue;
        static constexpr std::uint16_t kAllFour = 0xF;
        for (int m = 0; m < count; ++m) {
          const int t = topo.group_tets[first + m];
          const int nodes[4] = {topo.tets(0, t), topo.tets(1, t), topo.tets(2, t), topo.tets(3, t)};
          pass_group(o, &t, 1, nodes, 4, &kAllFour, -2 - (object_tet_offset_[o] + t));
        }
      }
      w.groups = groups;
      w.group_cells = group_cells;
      w.group_rows = group_rows;
      w.bucket_vertices = bucket_vertices;
      w.kept_vertices = kept_vertices;
      w.box_hits = box_hits;
      w.barycentric_tests = barycentric_tests;
      std::sort(w.contacts.begin(), w.contacts.end(), contact_order);
    }
    end_phase(3);
  }
  wall_mark[2] = omp_get_wtime();

  // Phase 4: the first error (lowest tet), else the sorted lists merged.
  const double cpu4 = thread_cpu_s();
  int first_error = -1;
  for (int k = 0; k < team; ++k)
    if (workers_[k].error_tet >= 0 && (first_error < 0 || workers_[k].error_tet < workers_[first_error].error_tet))
      first_error = k;
  if (first_error >= 0) {
    const long g = workers_[first_error].error_tet;
    const int o = static_cast<int>(std::upper_bound(object_tet_offset_.begin(), object_tet_offset_.end(), g) -
                                   object_tet_offset_.begin()) - 1;
    throw Error(workers_[first_error].error, {"", 0, "collision object " + std::to_string(o), g - object_tet_offset_[o]});
  }
  for (int k = 0; k < team; ++k) {
    merged_.swap(*contacts);
    contacts->resize(merged_.size() + workers_[k].contacts.size());
    std::merge(merged_.begin(), merged_.end(), workers_[k].contacts.begin(), workers_[k].contacts.end(),
               contacts->begin(), contact_order);
    stats_.groups += workers_[k].groups;
    stats_.group_cells += workers_[k].group_cells;
    stats_.group_rows += workers_[k].group_rows;
    stats_.bucket_vertices += workers_[k].bucket_vertices;
    stats_.kept_vertices += workers_[k].kept_vertices;
    stats_.box_hits += workers_[k].box_hits;
    stats_.barycentric_tests += workers_[k].barycentric_tests;
    for (int phase = 1; phase <= 3; ++phase) {
      stats_.max_thread_cpu_s[phase] = std::max(stats_.max_thread_cpu_s[phase], workers_[k].cpu_s[phase]);
      stats_.sum_thread_cpu_s[phase] += workers_[k].cpu_s[phase];
    }
  }
  stats_.threads = team;
  const double wall4 = omp_get_wtime();
  stats_.wall_s[1] = wall_mark[0] - (wall0 + stats_.wall_s[0]);
  stats_.wall_s[2] = wall_mark[1] - wall_mark[0];
  stats_.wall_s[3] = wall_mark[2] - wall_mark[1];
  stats_.wall_s[4] = wall4 - wall_mark[2];
  stats_.max_thread_cpu_s[4] = stats_.sum_thread_cpu_s[4] = thread_cpu_s() - cpu4;
}

void SpatialHash::detect_brute_force(const SpatialHashModel& model, const std::vector<const CollisionTopology*>& objects,
                                     const std::vector<const Eigen::Matrix3Xd*>& positions_m,
                                     std::vector<VertexTetContact>* contacts) {
  check_inputs(objects, positions_m);
  contacts->clear();
  std::vector<std::vector<TetFrame>> frames(objects.size());
  std::vector<std::vector<char>> valid(objects.size());
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const Eigen::Matrix4Xi& tets = objects[o]->tets;
    const Eigen::Matrix3Xd& x = *positions_m[o];
    frames[o].resize(tets.cols());
    valid[o].resize(tets.cols());
    for (int t = 0; t < tets.cols(); ++t)
      valid[o][t] = tet_frame(x.col(tets(0, t)), x.col(tets(1, t)), x.col(tets(2, t)), x.col(tets(3, t)), &frames[o][t]) &&
                    !degenerate(frames[o][t], x.col(tets(0, t)), x.col(tets(1, t)), x.col(tets(2, t)), x.col(tets(3, t)),
                                model.degenerate_volume_ratio);
  }
  for (std::size_t o = 0; o < objects.size(); ++o)
    for (int v = 0; v < objects[o]->num_nodes; ++v) {
      const Eigen::Vector3d p = positions_m[o]->col(v);
      for (std::size_t to = 0; to < objects.size(); ++to)
        for (int t = 0; t < objects[to]->tets.cols(); ++t) {
          if (to == o && (!objects[o]->self_collision || uses_node(*objects[o], t, v))) continue;
          if (!valid[to][t]) continue;
          const Eigen::Vector4d mu = scaled_lambda(frames[to][t], p.data());
          if (!inside(mu, frames[to][t], model.barycentric_tolerance)) continue;
          VertexTetContact c;
          c.vertex_object = static_cast<int>(o);
          c.vertex = v;
          c.tet_object = static_cast<int>(to);
          c.tet = t;
          c.barycentric = mu / frames[to][t].det;
          penetration(*objects[to], *positions_m[to], t, p, &c);
          contacts->push_back(c);
        }
    }
}

}  // namespace tessera::collide
