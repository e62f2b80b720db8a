#include "tessera/collide/spatial_hash.hpp"

#include <emmintrin.h>   // SSE2: part of the x86-64 baseline
#include <omp.h>
#include <time.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "tessera/collide/closest_point.hpp"
#include "tessera/common/error.hpp"
#include "tessera/mesh/faces.hpp"

namespace tessera::collide {
namespace {

constexpr std::uint32_t kP1 = 73856093, kP2 = 19349663, kP3 = 83492791;
// A tet whose bounding box covers more cells than this is an Error (a cell size far too small for
// the mesh, or an exploded element) rather than an unbounded pass. It also keeps every axis of a
// tet's cell range under 2²¹ cells, so the 21-bit fields of cell_key() are distinct within it.
constexpr long kMaxCellsPerTet = 1L << 21;
// Below this many vertices plus tets an update runs on one thread: waking the team costs more than it saves.
constexpr long kMinParallelItems = 1024;
// Cell indices of tet boxes must stay exact in 64-bit integers; vertices beyond are clamped to it
// (no tet reaches them, and the clamp keeps the double → integer conversion defined).
constexpr double kMaxCellIndex = 1e12;

// D⁻¹ (row-major) and x0 of a tet's barycentric test.
struct TetFrame {
  double D_inv[9];
  double x0[3];
};

double thread_cpu_s() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// D⁻¹ and x0 of the barycentric test; false for a degenerate tet: |det D| < ratio · (longest edge)³
// or a non-finite inverse. D⁻¹'s rows are the cofactors (e2 × e3, e3 × e1, e1 × e2) / det D of the
// edges e_k = x_k − x0: Eigen's own 3 × 3 formula, written out so that it stays inline in the tet pass
// (Eigen's inverse with determinant was a call, 19 % of the pass).
bool tet_frame(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
               const Eigen::Vector3d& x3, double degenerate_volume_ratio, TetFrame* t) {
  const Eigen::Vector3d e1 = x1 - x0, e2 = x2 - x0, e3 = x3 - x0;
  const Eigen::Vector3d c1 = e2.cross(e3), c2 = e3.cross(e1), c3 = e1.cross(e2);
  const double det = e1.dot(c1);
  const double longest2 = std::max(std::max(std::max(e1.squaredNorm(), e2.squaredNorm()), std::max(e3.squaredNorm(), (x2 - x1).squaredNorm())),
                                   std::max((x3 - x1).squaredNorm(), (x3 - x2).squaredNorm()));
  if (!std::isfinite(det) || det == 0.0 || !(longest2 > 0.0) ||
      std::abs(det) < degenerate_volume_ratio * longest2 * std::sqrt(longest2))
    return false;
  const double inv_det = 1.0 / det;
  for (int a = 0; a < 3; ++a) {
    t->D_inv[a] = c1[a] * inv_det;
    t->D_inv[3 + a] = c2[a] * inv_det;
    t->D_inv[6 + a] = c3[a] * inv_det;
    t->x0[a] = x0[a];
  }
  double sum = 0.0;
  for (const double d : t->D_inv) sum += d;
  return std::isfinite(sum);
}

// λ0..λ3 of p; the one evaluation both the hashed and the brute-force detector use.
Eigen::Vector4d lambda_of(const TetFrame& t, const double* p) {
  const double d0 = p[0] - t.x0[0], d1 = p[1] - t.x0[1], d2 = p[2] - t.x0[2];
  const double l1 = t.D_inv[0] * d0 + t.D_inv[1] * d1 + t.D_inv[2] * d2;
  const double l2 = t.D_inv[3] * d0 + t.D_inv[4] * d1 + t.D_inv[5] * d2;
  const double l3 = t.D_inv[6] * d0 + t.D_inv[7] * d1 + t.D_inv[8] * d2;
  return {1.0 - l1 - l2 - l3, l1, l2, l3};
}

bool inside(const Eigen::Vector4d& lambda, double tolerance) { return lambda.minCoeff() >= -tolerance; }

// The float copy of a coordinate the tet pass's box filter compares. Clamping to ±FLT_MAX and
// rounding to nearest are both non-decreasing, so lo ≤ x ≤ hi in double implies
// to_float(lo) ≤ to_float(x) ≤ to_float(hi): the float filter never drops a vertex the exact test keeps.
float to_float(double v) {
  constexpr double kMax = std::numeric_limits<float>::max();
  return static_cast<float>(std::min(kMax, std::max(-kMax, v)));
}

// ⌊v⌋ for |v| < 2⁶³ without a libm call (the x86-64 baseline has no SSE4.1 rounding instruction).
std::int64_t floor_to_int(double v) {
  const auto t = static_cast<std::int64_t>(v);
  return t - (static_cast<double>(t) > v);
}

std::uint32_t hash_key(std::int64_t i, std::int64_t j, std::int64_t k) {
  return (static_cast<std::uint32_t>(i) * kP1) ^ (static_cast<std::uint32_t>(j) * kP2) ^
         (static_cast<std::uint32_t>(k) * kP3);
}

// The cell's indices modulo 2²¹, packed: equal keys within one tet's cell range mean the same cell.
std::uint64_t cell_key(std::int64_t i, std::int64_t j, std::int64_t k) {
  constexpr std::uint64_t mask = (std::uint64_t{1} << 21) - 1;
  return ((static_cast<std::uint64_t>(i) & mask) << 42) | ((static_cast<std::uint64_t>(j) & mask) << 21) |
         (static_cast<std::uint64_t>(k) & mask);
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
    const Eigen::Matrix3Xd& x = *positions_m[o];
    if (x.cols() != objects[o]->num_nodes)
      throw Error("has " + std::to_string(x.cols()) + " positions for " + std::to_string(objects[o]->num_nodes) +
                      " nodes",
                  {"", 0, field, -1});
    for (int i = 0; i < x.cols(); ++i)
      if (!x.col(i).allFinite()) throw Error("non-finite node position", {"", 0, field, i});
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
  if (!tet_frame(x0, x1, x2, x3, degenerate_volume_ratio, &t)) return false;
  *lambda = lambda_of(t, p.data());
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
  object_vertex_offset_.assign(num_objects + 1, 0);
  for (int o = 0; o < num_objects; ++o) {
    object_tet_offset_[o + 1] = object_tet_offset_[o] + static_cast<int>(objects[o]->tets.cols());
    object_vertex_offset_[o + 1] = object_vertex_offset_[o] + objects[o]->num_nodes;
  }
  const long num_tets = object_tet_offset_.back(), num_vertices = object_vertex_offset_.back();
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
  const double inv_l = 1.0 / cell_size_m_;
  const double margin_scale = 4.0 * model_.barycentric_tolerance + 1e-6;
  const double tolerance = model_.barycentric_tolerance;
  const double degenerate_ratio = model_.degenerate_volume_ratio;
  const int threads = num_vertices + num_tets < kMinParallelItems ? 1
                      : model_.num_threads > 0                    ? model_.num_threads
                                                                  : omp_get_max_threads();
  if (static_cast<int>(workers_.size()) < threads) workers_.resize(threads);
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

    // Phases 1 and 2 build the table, every thread its own copy from all vertices (the paper keeps
    // the hashing serial; here it is serial on each thread). One table written by all threads and
    // read by all moved it between the cores' caches every update: on two threads the table phase
    // took 2.3× its one-thread time and the tet pass 1.16× half its one-thread time (3 polyps
    // scene), where the copy costs every thread 0.08 ms and no barrier.
    w.vertex_bucket.resize(num_vertices);
    w.vertex_cell.resize(num_vertices);
    w.vertices.resize(num_vertices);
    for (std::vector<float>* column : {&w.vertex_x, &w.vertex_y, &w.vertex_z}) column->resize(num_vertices + 8, 0.0f);
    w.vertex_slot.resize(num_vertices);
    w.bucket_begin.resize(n + 1);

    // Phase 1, vertex hashing.
    for (int o = 0; o < num_objects; ++o) {
      const Eigen::Matrix3Xd& x = *positions_m[o];
      for (int i = 0; i < x.cols(); ++i) {
        const long gv = object_vertex_offset_[o] + i;
        // A vertex beyond the cells any tet may reach (checked below) is clamped to them: no tet
        // holds it, and the clamp keeps the conversion to an integer defined.
        std::int64_t c[3];
        for (int a = 0; a < 3; ++a)
          c[a] = floor_to_int(std::min(kMaxCellIndex + 1.0, std::max(-kMaxCellIndex - 1.0, x(a, i) * inv_l)));
        w.vertex_bucket[gv] = fast_mod(hash_key(c[0], c[1], c[2]), M, n);
        w.vertex_cell[gv] = cell_key(c[0], c[1], c[2]);
      }
    }
    end_phase(1);
    if (tid == 0) wall_mark[0] = omp_get_wtime(), team = nt;

    // Phase 2, table: a counting sort by bucket — counts, their running sum, then slots handed out
    // from each bucket's end down in decreasing global index, so a bucket lists its vertices in
    // increasing global index.
    {
      int* end_of = w.bucket_begin.data();
      std::fill(end_of, end_of + n + 1, 0);
      for (long gv = 0; gv < num_vertices; ++gv) ++end_of[w.vertex_bucket[gv]];
      for (int b = 1; b <= n; ++b) end_of[b] += end_of[b - 1];   // end_of[b]: one past bucket b's last slot
      for (int o = num_objects - 1; o >= 0; --o) {
        const Eigen::Matrix3Xd& x = *positions_m[o];
        for (int i = static_cast<int>(x.cols()) - 1; i >= 0; --i) {
          const long gv = object_vertex_offset_[o] + i;
          const int slot = --end_of[w.vertex_bucket[gv]];
          detail::HashedVertex& h = w.vertices[slot];
          for (int a = 0; a < 3; ++a) h.x[a] = x(a, i);
          h.cell = w.vertex_cell[gv];
          w.vertex_x[slot] = to_float(x(0, i));
          w.vertex_y[slot] = to_float(x(1, i));
          w.vertex_z[slot] = to_float(x(2, i));
          h.vertex = static_cast<int>(gv);
          w.vertex_slot[gv] = slot;
        }
      }
      // Now bucket_begin[b] is bucket b's first slot, and bucket_begin[n] = vertices.
    }
    end_phase(2);
    if (tid == 0) wall_mark[1] = omp_get_wtime();

    // Phase 3, tet pass: this thread's contiguous range of global tets.
    w.contacts.clear();
    w.error_tet = -1;
    w.tet_cells = w.bucket_vertices = w.box_hits = w.barycentric_tests = 0;
    {
      const long t_begin = num_tets * tid / nt, t_end = num_tets * (tid + 1) / nt;
      long tet_cells = 0, bucket_vertices = 0, box_hits = 0, barycentric_tests = 0;
      const detail::HashedVertex* table = w.vertices.data();
      float* table_x = w.vertex_x.data();
      const float *table_y = w.vertex_y.data(), *table_z = w.vertex_z.data();
      const int* begin_of = w.bucket_begin.data();
      int o = object_of(object_tet_offset_, t_begin);
      for (long g = t_begin; g < t_end; ++g) {
        while (g >= object_tet_offset_[o + 1]) ++o;
        const CollisionTopology& topo = *objects[o];
        const Eigen::Matrix3Xd& x = *positions_m[o];
        const int t = static_cast<int>(g - object_tet_offset_[o]);
        const int n0 = topo.tets(0, t), n1 = topo.tets(1, t), n2 = topo.tets(2, t), n3 = topo.tets(3, t);
        // The tet's own nodes are hidden from the filter for the tet's duration: their float x in
        // this thread's copy of the table is NaN, which fails every comparison. Four stores and four
        // restores per tet, where comparing every lane's index with the four nodes cost 9 of the
        // filter's 24 instructions per four vertices; issued before the box is computed, so that the
        // filter's 16-byte loads of those entries do not wait on the 4-byte stores (5 % on the
        // myoma scene).
        const int vo = object_vertex_offset_[o];
        const int own_slot[4] = {w.vertex_slot[vo + n0], w.vertex_slot[vo + n1], w.vertex_slot[vo + n2],
                                 w.vertex_slot[vo + n3]};
        float own_x[4];
        for (int a = 0; a < 4; ++a)
          own_x[a] = table_x[own_slot[a]], table_x[own_slot[a]] = std::numeric_limits<float>::quiet_NaN();
        auto unhide = [&] {
          for (int a = 0; a < 4; ++a) table_x[own_slot[a]] = own_x[a];
        };
        const Eigen::Vector3d x0 = x.col(n0), x1 = x.col(n1), x2 = x.col(n2), x3 = x.col(n3);
        Eigen::Vector3d lo = x0.cwiseMin(x1).cwiseMin(x2.cwiseMin(x3)), hi = x0.cwiseMax(x1).cwiseMax(x2.cwiseMax(x3));
        // Inflate so every point the λ ≥ −tol test accepts is inside: such a point is within
        // 4 tol (box extent) of the box, plus a rounding allowance of 1e-6 of the extent.
        const double margin = margin_scale * (hi - lo).maxCoeff();
        lo.array() -= margin;
        hi.array() += margin;
        TetFrame frame;
        int frame_state = 0;   // 0: not formed yet, 1: valid, −1: degenerate
        if (std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff()) * inv_l > kMaxCellIndex) {
          unhide();
          if (!tet_frame(x0, x1, x2, x3, degenerate_ratio, &frame)) continue;   // never holds a vertex
          w.error_tet = g;
          w.error = "tet lies too far from the origin for hash cell size " + std::to_string(cell_size_m_) + " m";
          break;
        }
        const std::int64_t i0 = floor_to_int(lo.x() * inv_l), i1 = floor_to_int(hi.x() * inv_l);
        const std::int64_t j0 = floor_to_int(lo.y() * inv_l), j1 = floor_to_int(hi.y() * inv_l);
        const std::int64_t k0 = floor_to_int(lo.z() * inv_l), k1 = floor_to_int(hi.z() * inv_l);
        if ((i1 - i0 + 1) * (j1 - j0 + 1) * (k1 - k0 + 1) > kMaxCellsPerTet) {
          unhide();
          if (!tet_frame(x0, x1, x2, x3, degenerate_ratio, &frame)) continue;
          w.error_tet = g;
          w.error = "tet covers more than " + std::to_string(kMaxCellsPerTet) + " hash cells of " +
                    std::to_string(cell_size_m_) + " m";
          break;
        }
        // With self-collision off, no vertex of the tet's object is tested.
        const int other_begin = topo.self_collision ? 0 : vo, other_end = topo.self_collision ? 0 : object_vertex_offset_[o + 1];
        const double lo_x = lo.x(), lo_y = lo.y(), lo_z = lo.z(), hi_x = hi.x(), hi_y = hi.y(), hi_z = hi.z();
        // The filter's operands, broadcast to the four lanes: the float box.
        const __m128 flo_x = _mm_set1_ps(to_float(lo_x)), flo_y = _mm_set1_ps(to_float(lo_y)),
                     flo_z = _mm_set1_ps(to_float(lo_z)), fhi_x = _mm_set1_ps(to_float(hi_x)),
                     fhi_y = _mm_set1_ps(to_float(hi_y)), fhi_z = _mm_set1_ps(to_float(hi_z));
        // Bits 0–3: the table entries e .. e + 3 inside the float box (own nodes never are).
        auto filter4 = [&](int e) {
          const __m128 px = _mm_loadu_ps(table_x + e), py = _mm_loadu_ps(table_y + e), pz = _mm_loadu_ps(table_z + e);
          return _mm_movemask_ps(_mm_and_ps(_mm_and_ps(_mm_and_ps(_mm_cmpge_ps(px, flo_x), _mm_cmple_ps(px, fhi_x)),
                                                       _mm_and_ps(_mm_cmpge_ps(py, flo_y), _mm_cmple_ps(py, fhi_y))),
                                            _mm_and_ps(_mm_cmpge_ps(pz, flo_z), _mm_cmple_ps(pz, fhi_z))));
        };
        // One flat loop over the box's cells, (i, j, k) advanced like an odometer without branches:
        // nested loops of 1–3 trips each cost a mispredicted exit per level.
        const long num_cells = (i1 - i0 + 1) * (j1 - j0 + 1) * (k1 - k0 + 1);
        tet_cells += num_cells;
        std::int64_t i = i0, j = j0, k = k0;
        for (long cell = 0; cell < num_cells && frame_state >= 0; ++cell) {
          const std::uint32_t b = fast_mod(hash_key(i, j, k), M, n);
          const std::uint64_t key = cell_key(i, j, k);
          const bool wrap_k = k == k1, wrap_j = wrap_k & (j == j1);
          k = wrap_k ? k0 : k + 1;
          j = wrap_j ? j0 : j + wrap_k;
          i += wrap_j;
          const int e_end = begin_of[b + 1];
          bucket_vertices += e_end - begin_of[b];
          // The filter, eight of the bucket's vertices at a time (two 4-float vectors): a lane survives
          // if it is one of the bucket's, inside the float box and not a node of the tet. Most buckets
          // have at most eight vertices (3.6 on average on the bench's scenes), so this is mostly one
          // pass with no data-dependent branch (an empty bucket too: its lanes are all masked); the
          // survivors, 2 per hundred vertices, go to the exact tests. The scalar per-vertex loop took
          // twice as long; four at a time 4 % and sixteen 11 % longer than eight (myoma scene).
          int e = begin_of[b];
          do {
            const int left = e_end - e;
            int lanes = (filter4(e) | filter4(e + 4) << 4) & (left >= 8 ? 0xFF : (1 << left) - 1);
            while (lanes != 0) {
              const int slot = e + __builtin_ctz(lanes);
              lanes &= lanes - 1;
              ++box_hits;
              const detail::HashedVertex& v = table[slot];
              const int vertex = v.vertex;
              // Another cell of this bucket (a hash collision) is skipped: the visit of its own cell,
              // which the box covers if the vertex is inside, tests it, so each vertex once per tet.
              if (v.cell != key || (vertex >= other_begin && vertex < other_end) || !(v.x[0] >= lo_x) ||
                  !(v.x[0] <= hi_x) || !(v.x[1] >= lo_y) || !(v.x[1] <= hi_y) || !(v.x[2] >= lo_z) || !(v.x[2] <= hi_z))
                continue;
              if (frame_state == 0) frame_state = tet_frame(x0, x1, x2, x3, degenerate_ratio, &frame) ? 1 : -1;
              if (frame_state < 0) break;   // a degenerate tet holds no vertex
              ++barycentric_tests;
              const Eigen::Vector4d lambda = lambda_of(frame, v.x);
              if (!inside(lambda, tolerance)) continue;
              VertexTetContact c;
              c.vertex_object = object_of(object_vertex_offset_, vertex);
              c.vertex = vertex - object_vertex_offset_[c.vertex_object];
              c.tet_object = o;
              c.tet = t;
              c.barycentric = lambda;
              penetration(topo, x, t, Eigen::Map<const Eigen::Vector3d>(v.x), &c);
              w.contacts.push_back(c);
            }
          } while ((e += 8) < e_end && frame_state >= 0);
        }
        unhide();
      }
      w.tet_cells = tet_cells;
      w.bucket_vertices = bucket_vertices;
      w.box_hits = box_hits;
      w.barycentric_tests = barycentric_tests;
      std::sort(w.contacts.begin(), w.contacts.end(), contact_order);
    }
    end_phase(3);
  }
  wall_mark[2] = omp_get_wtime();

  // Phase 4: the first error (lowest tet), else the sorted lists merged.
  const double cpu4 = thread_cpu_s();
  for (int k = 0; k < team; ++k)
    if (workers_[k].error_tet >= 0) {
      const long g = workers_[k].error_tet;
      const int o = static_cast<int>(std::upper_bound(object_tet_offset_.begin(), object_tet_offset_.end(), g) -
                                     object_tet_offset_.begin()) - 1;
      throw Error(workers_[k].error, {"", 0, "collision object " + std::to_string(o), g - object_tet_offset_[o]});
    }
  for (int k = 0; k < team; ++k) {
    merged_.swap(*contacts);
    contacts->resize(merged_.size() + workers_[k].contacts.size());
    std::merge(merged_.begin(), merged_.end(), workers_[k].contacts.begin(), workers_[k].contacts.end(),
               contacts->begin(), contact_order);
    stats_.tet_cells += workers_[k].tet_cells;
    stats_.bucket_vertices += workers_[k].bucket_vertices;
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
      valid[o][t] = tet_frame(x.col(tets(0, t)), x.col(tets(1, t)), x.col(tets(2, t)), x.col(tets(3, t)),
                              model.degenerate_volume_ratio, &frames[o][t]);
  }
  for (std::size_t o = 0; o < objects.size(); ++o)
    for (int v = 0; v < objects[o]->num_nodes; ++v) {
      const Eigen::Vector3d p = positions_m[o]->col(v);
      for (std::size_t to = 0; to < objects.size(); ++to)
        for (int t = 0; t < objects[to]->tets.cols(); ++t) {
          if (to == o && (!objects[o]->self_collision || uses_node(*objects[o], t, v))) continue;
          if (!valid[to][t]) continue;
          const Eigen::Vector4d lambda = lambda_of(frames[to][t], p.data());
          if (!inside(lambda, model.barycentric_tolerance)) continue;
          VertexTetContact c;
          c.vertex_object = static_cast<int>(o);
          c.vertex = v;
          c.tet_object = static_cast<int>(to);
          c.tet = t;
          c.barycentric = lambda;
          penetration(*objects[to], *positions_m[to], t, p, &c);
          contacts->push_back(c);
        }
    }
}

}  // namespace tessera::collide
