#include "tessera/collide/spatial_hash.hpp"

#include <omp.h>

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

constexpr std::uint64_t kP1 = 73856093, kP2 = 19349663, kP3 = 83492791;
// A tet whose bounding box covers more cells than this is an Error (a cell size far too small for
// the mesh, or an exploded element) rather than an unbounded table.
constexpr long kMaxCellsPerTet = 1L << 22;
// Below this many vertices (or tets) a pass runs on one thread: waking the team costs more than it saves.
constexpr long kMinParallelItems = 512;
// Cell indices must stay exact in 64-bit integers after the hash products.
constexpr double kMaxCellIndex = 1e12;

// What pass 1 stores per tet: D⁻¹ and x0 (so the intersection test is one 3×3 product), the inflated
// bounding box, and whether it is usable at all.
struct TetFrame {
  Eigen::Matrix3d D_inv;
  Eigen::Vector3d x0;
  bool valid = false;
};

TetFrame tet_frame(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
                   const Eigen::Vector3d& x3, double degenerate_volume_ratio) {
  TetFrame f;
  f.x0 = x0;
  Eigen::Matrix3d D;
  D << x1 - x0, x2 - x0, x3 - x0;
  const double longest = std::max({(x1 - x0).norm(), (x2 - x0).norm(), (x3 - x0).norm(), (x2 - x1).norm(),
                                   (x3 - x1).norm(), (x3 - x2).norm()});
  const double det = D.determinant();
  if (!std::isfinite(det) || !(longest > 0.0) ||
      std::abs(det) < degenerate_volume_ratio * longest * longest * longest)
    return f;
  f.D_inv = D.inverse();
  f.valid = std::isfinite(f.D_inv.sum());
  return f;
}

Eigen::Vector4d lambda_of(const TetFrame& f, const Eigen::Vector3d& p) {
  const Eigen::Vector3d l = f.D_inv * (p - f.x0);
  return {1.0 - l.sum(), l.x(), l.y(), l.z()};
}

bool inside(const Eigen::Vector4d& lambda, double tolerance) { return lambda.minCoeff() >= -tolerance; }

std::int64_t cell_index(double x, double inv_l) { return static_cast<std::int64_t>(std::floor(x * inv_l)); }

int hash_cell(std::int64_t i, std::int64_t j, std::int64_t k, int n) {
  const std::uint64_t h = (static_cast<std::uint64_t>(i) * kP1) ^ (static_cast<std::uint64_t>(j) * kP2) ^
                          (static_cast<std::uint64_t>(k) * kP3);
  return static_cast<int>(h % static_cast<std::uint64_t>(n));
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

// Per-tet frames of all objects, global tet ids in object order.
void build_frames(const SpatialHashModel& model, const std::vector<const CollisionTopology*>& objects,
                  const std::vector<const Eigen::Matrix3Xd*>& positions_m, std::vector<int>* offset,
                  std::vector<TetFrame>* frames) {
  offset->assign(objects.size() + 1, 0);
  for (std::size_t o = 0; o < objects.size(); ++o) (*offset)[o + 1] = (*offset)[o] + objects[o]->tets.cols();
  frames->resize(offset->back());
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const CollisionTopology& topo = *objects[o];
    const Eigen::Matrix3Xd& x = *positions_m[o];
    const int n = static_cast<int>(topo.tets.cols());
#pragma omp parallel for schedule(static) if (n >= kMinParallelItems) \
    num_threads(model.num_threads > 0 ? model.num_threads : omp_get_max_threads())
    for (int t = 0; t < n; ++t)
      (*frames)[(*offset)[o] + t] = tet_frame(x.col(topo.tets(0, t)), x.col(topo.tets(1, t)), x.col(topo.tets(2, t)),
                                              x.col(topo.tets(3, t)), model.degenerate_volume_ratio);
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
  const TetFrame f = tet_frame(x0, x1, x2, x3, degenerate_volume_ratio);
  if (!f.valid) return false;
  *lambda = lambda_of(f, p);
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
  check_inputs(objects, positions_m);
  contacts->clear();
  if (cell_size_m_ == 0.0) {
    cell_size_m_ = model_.cell_size_m;
    if (cell_size_m_ == 0.0) {
      // Teschner et al. 2003, §5: the cell size that performs best is the mean edge length.
      double sum = 0.0;
      long count = 0;
      for (std::size_t o = 0; o < objects.size(); ++o)
        for (int t = 0; t < objects[o]->tets.cols(); ++t)
          for (int a = 0; a < 4; ++a)
            for (int b = a + 1; b < 4; ++b, ++count)
              sum += (positions_m[o]->col(objects[o]->tets(a, t)) - positions_m[o]->col(objects[o]->tets(b, t))).norm();
      cell_size_m_ = count > 0 && sum > 0 ? sum / count : 1.0;
    }
  }
  long num_vertices = 0, num_tets = 0;
  for (const CollisionTopology* topo : objects) num_vertices += topo->num_nodes, num_tets += topo->tets.cols();
  if (table_size_ == 0)
    table_size_ = model_.table_size > 0 ? model_.table_size
                                        : next_prime(static_cast<int>(std::max(2L, 2 * (num_vertices + num_tets))));
  const double inv_l = 1.0 / cell_size_m_;
  const int threads = model_.num_threads > 0 ? model_.num_threads : omp_get_max_threads();

  // Pass 1: tet frames (parallel, independent per tet), then table insertion (serial).
  std::vector<TetFrame> frames;
  build_frames(model_, objects, positions_m, &object_tet_offset_, &frames);
  tet_box_.resize(frames.size());
  std::vector<std::int64_t>& pairs = pairs_;
  pairs.clear();
  last_tet_.assign(table_size_, -1);
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const CollisionTopology& topo = *objects[o];
    const Eigen::Matrix3Xd& x = *positions_m[o];
    for (int t = 0; t < topo.tets.cols(); ++t) {
      const int g = object_tet_offset_[o] + t;
      if (!frames[g].valid) continue;
      Eigen::Vector3d lo = x.col(topo.tets(0, t)), hi = lo;
      for (int a = 1; a < 4; ++a) lo = lo.cwiseMin(x.col(topo.tets(a, t))), hi = hi.cwiseMax(x.col(topo.tets(a, t)));
      // Inflate so every point the λ ≥ −tol test accepts is inside: such a point is within
      // 4 tol (box extent) of the box, plus a rounding allowance of 1e-6 of the extent.
      const double margin = (4.0 * model_.barycentric_tolerance + 1e-6) * (hi - lo).maxCoeff();
      lo.array() -= margin;
      hi.array() += margin;
      tet_box_[g] << lo, hi;
      for (int a = 0; a < 3; ++a)
        if (std::abs(lo[a] * inv_l) > kMaxCellIndex || std::abs(hi[a] * inv_l) > kMaxCellIndex)
          throw Error("tet lies too far from the origin for hash cell size " + std::to_string(cell_size_m_) + " m",
                      {"", 0, "collision object " + std::to_string(o), t});
      const std::int64_t i0 = cell_index(lo.x(), inv_l), i1 = cell_index(hi.x(), inv_l);
      const std::int64_t j0 = cell_index(lo.y(), inv_l), j1 = cell_index(hi.y(), inv_l);
      const std::int64_t k0 = cell_index(lo.z(), inv_l), k1 = cell_index(hi.z(), inv_l);
      if ((i1 - i0 + 1) * (j1 - j0 + 1) * (k1 - k0 + 1) > kMaxCellsPerTet)
        throw Error("tet covers more than " + std::to_string(kMaxCellsPerTet) + " hash cells of " +
                        std::to_string(cell_size_m_) + " m",
                    {"", 0, "collision object " + std::to_string(o), t});
      for (std::int64_t i = i0; i <= i1; ++i)
        for (std::int64_t j = j0; j <= j1; ++j)
          for (std::int64_t k = k0; k <= k1; ++k) {
            const int b = hash_cell(i, j, k, table_size_);
            if (last_tet_[b] == g) continue;   // two cells of this tet share a bucket
            last_tet_[b] = g;
            pairs.push_back((static_cast<std::int64_t>(b) << 32) | g);
          }
    }
  }
  bucket_begin_.assign(table_size_ + 1, 0);
  for (const std::int64_t p : pairs) ++bucket_begin_[(p >> 32) + 1];
  for (int b = 0; b < table_size_; ++b) bucket_begin_[b + 1] += bucket_begin_[b];
  bucket_entries_.resize(pairs.size());
  {
    std::vector<int> fill(bucket_begin_.begin(), bucket_begin_.end() - 1);
    for (const std::int64_t p : pairs) bucket_entries_[fill[p >> 32]++] = static_cast<int>(p & 0xffffffff);
  }
  std::vector<int> tet_object(frames.size());
  for (std::size_t o = 0; o < objects.size(); ++o)
    std::fill(tet_object.begin() + object_tet_offset_[o], tet_object.begin() + object_tet_offset_[o + 1],
              static_cast<int>(o));
  std::vector<long> vertex_offset(objects.size() + 1, 0);
  for (std::size_t o = 0; o < objects.size(); ++o) vertex_offset[o + 1] = vertex_offset[o] + objects[o]->num_nodes;

  // Pass 2: intersection tests, read-only on the table; equal contiguous vertex ranges per thread.
  thread_contacts_.resize(threads);
#pragma omp parallel num_threads(threads) if (num_vertices >= kMinParallelItems)
  {
    const int tid = omp_get_thread_num(), nt = omp_get_num_threads();
    std::vector<VertexTetContact>& mine = thread_contacts_[tid];
    mine.clear();
    const long begin = num_vertices * tid / nt, end = num_vertices * (tid + 1) / nt;
    std::size_t o = std::upper_bound(vertex_offset.begin(), vertex_offset.end(), begin) - vertex_offset.begin() - 1;
    for (long gv = begin; gv < end; ++gv) {
      while (gv >= vertex_offset[o + 1]) ++o;
      const int v = static_cast<int>(gv - vertex_offset[o]);
      const Eigen::Vector3d p = positions_m[o]->col(v);
      const int b = hash_cell(cell_index(p.x(), inv_l), cell_index(p.y(), inv_l), cell_index(p.z(), inv_l), table_size_);
      for (int e = bucket_begin_[b]; e < bucket_begin_[b + 1]; ++e) {
        const int g = bucket_entries_[e];
        const Eigen::Matrix<double, 3, 2>& box = tet_box_[g];
        if ((p.array() < box.col(0).array()).any() || (p.array() > box.col(1).array()).any()) continue;
        const int to = tet_object[g], t = g - object_tet_offset_[to];
        if (to == static_cast<int>(o) && (!objects[o]->self_collision || uses_node(*objects[o], t, v))) continue;
        const Eigen::Vector4d lambda = lambda_of(frames[g], p);
        if (!inside(lambda, model_.barycentric_tolerance)) continue;
        VertexTetContact c;
        c.vertex_object = static_cast<int>(o);
        c.vertex = v;
        c.tet_object = to;
        c.tet = t;
        c.barycentric = lambda;
        penetration(*objects[to], *positions_m[to], t, p, &c);
        mine.push_back(c);
      }
    }
  }
  for (std::vector<VertexTetContact>& part : thread_contacts_) {
    contacts->insert(contacts->end(), part.begin(), part.end());
    part.clear();   // a later serial step runs only thread 0
  }
}

void SpatialHash::detect_brute_force(const SpatialHashModel& model, const std::vector<const CollisionTopology*>& objects,
                                     const std::vector<const Eigen::Matrix3Xd*>& positions_m,
                                     std::vector<VertexTetContact>* contacts) {
  check_inputs(objects, positions_m);
  contacts->clear();
  std::vector<int> offset;
  std::vector<TetFrame> frames;
  build_frames(model, objects, positions_m, &offset, &frames);
  for (std::size_t o = 0; o < objects.size(); ++o)
    for (int v = 0; v < objects[o]->num_nodes; ++v) {
      const Eigen::Vector3d p = positions_m[o]->col(v);
      for (std::size_t to = 0; to < objects.size(); ++to)
        for (int t = 0; t < objects[to]->tets.cols(); ++t) {
          if (to == o && (!objects[o]->self_collision || uses_node(*objects[o], t, v))) continue;
          const TetFrame& f = frames[offset[to] + t];
          if (!f.valid) continue;
          const Eigen::Vector4d lambda = lambda_of(f, p);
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
