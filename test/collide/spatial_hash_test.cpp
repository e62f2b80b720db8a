#include "tessera/collide/spatial_hash.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <tuple>

#include "tessera/collide/closest_point.hpp"
#include "tessera/common/error.hpp"
#include "tessera/mesh/generate.hpp"

namespace tessera::collide {
namespace {

using Objects = std::vector<const CollisionTopology*>;
using Positions = std::vector<const Eigen::Matrix3Xd*>;

bool same(const VertexTetContact& a, const VertexTetContact& b) {
  return a.vertex_object == b.vertex_object && a.vertex == b.vertex && a.tet_object == b.tet_object &&
         a.tet == b.tet && a.barycentric == b.barycentric && a.depth_m == b.depth_m && a.direction == b.direction;
}

void expect_same_contacts(const std::vector<VertexTetContact>& a, const std::vector<VertexTetContact>& b,
                          const std::string& where) {
  ASSERT_EQ(a.size(), b.size()) << where;
  for (std::size_t i = 0; i < a.size(); ++i)
    ASSERT_TRUE(same(a[i], b[i])) << where << ": contact " << i << " vertex " << a[i].vertex << "/" << b[i].vertex
                                  << " tet " << a[i].tet << "/" << b[i].tet;
}

int count_vertex(const std::vector<VertexTetContact>& c, int object, int vertex) {
  int n = 0;
  for (const VertexTetContact& x : c) n += x.vertex_object == object && x.vertex == vertex;
  return n;
}

TEST(Barycentric, CentroidCornerFaceAndOutside) {
  const Eigen::Vector3d x0(0, 0, 0), x1(1, 0, 0), x2(0, 1, 0), x3(0, 0, 1);
  Eigen::Vector4d l;
  ASSERT_TRUE(barycentric_coordinates(x0, x1, x2, x3, (x0 + x1 + x2 + x3) / 4, 1e-9, &l));
  EXPECT_NEAR((l - Eigen::Vector4d::Constant(0.25)).norm(), 0.0, 1e-15);
  ASSERT_TRUE(barycentric_coordinates(x0, x1, x2, x3, x2, 1e-9, &l));
  EXPECT_EQ(l, Eigen::Vector4d(0, 0, 1, 0));
  ASSERT_TRUE(barycentric_coordinates(x0, x1, x2, x3, {0.25, 0.25, 0.0}, 1e-9, &l));   // on face 3
  EXPECT_EQ(l[3], 0.0);
  ASSERT_TRUE(barycentric_coordinates(x0, x1, x2, x3, {0.5, 0.5, 0.5}, 1e-9, &l));
  EXPECT_NEAR(l[0], -0.5, 1e-15);
  // Coplanar corners and a sliver below the volume ratio are rejected, λ untouched, no NaN.
  l.setConstant(7.0);
  EXPECT_FALSE(barycentric_coordinates(x0, x1, x2, {0.3, 0.3, 0.0}, {0.1, 0.1, 0}, 1e-9, &l));
  EXPECT_FALSE(barycentric_coordinates(x0, x1, x2, {0.3, 0.3, 1e-10}, {0.1, 0.1, 0}, 1e-9, &l));
  EXPECT_FALSE(barycentric_coordinates(x0, x0, x2, x3, {0.1, 0.1, 0}, 1e-9, &l));
  EXPECT_EQ(l, Eigen::Vector4d::Constant(7.0));
}

TEST(CollisionTopology, BoundaryOfABoxAndBadTets) {
  const mesh::TetMesh box = mesh::make_box({0, 0, 0}, {1, 1, 1}, 2, 2, 2);
  const CollisionTopology topo = make_collision_topology(box.tets, box.num_nodes());
  EXPECT_EQ(topo.boundary_triangles.cols(), 6 * 2 * 2 * 2);   // 6 faces × 4 squares × 2 triangles
  EXPECT_EQ(topo.tet_boundary_begin.back(), topo.boundary_triangles.cols());
  Eigen::Matrix4Xi bad = box.tets;
  bad(2, 5) = box.num_nodes();
  try {
    make_collision_topology(bad, box.num_nodes());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().element, 5);
    EXPECT_EQ(e.context().field, "tets");
  }
  bad = box.tets;
  bad(3, 9) = bad(0, 9);
  EXPECT_THROW(make_collision_topology(bad, box.num_nodes()), Error);
}

// Every tet is in exactly one group; a group has at most kMaxGroupNodes distinct nodes and
// kMaxGroupTets tets, and each tet's mask names exactly its four nodes among the group's. A box
// meshed as hexes of six Kuhn tets, in the generator's order, groups into its hexes.
void expect_valid_groups(const CollisionTopology& topo, const std::string& where) {
  const int num_tets = static_cast<int>(topo.tets.cols());
  ASSERT_EQ(topo.group_begin.front(), 0) << where;
  ASSERT_EQ(topo.group_begin.back(), num_tets) << where;
  ASSERT_EQ(topo.group_tets.size(), static_cast<std::size_t>(num_tets)) << where;
  std::vector<int> seen(num_tets, 0);
  for (std::size_t g = 0; g + 1 < topo.group_begin.size(); ++g) {
    const int nodes = topo.group_node_begin[g + 1] - topo.group_node_begin[g];
    ASSERT_LE(nodes, CollisionTopology::kMaxGroupNodes) << where;
    ASSERT_LE(topo.group_begin[g + 1] - topo.group_begin[g], CollisionTopology::kMaxGroupTets) << where;
    for (int k = topo.group_begin[g]; k < topo.group_begin[g + 1]; ++k) {
      const int t = topo.group_tets[k];
      ++seen[t];
      std::vector<int> named;
      for (int i = 0; i < nodes; ++i)
        if (topo.group_tet_mask[k] >> i & 1) named.push_back(topo.group_nodes[topo.group_node_begin[g] + i]);
      ASSERT_EQ(topo.group_tet_mask[k] >> nodes, 0) << where;
      std::vector<int> own(topo.tets.col(t).data(), topo.tets.col(t).data() + 4);
      std::sort(named.begin(), named.end());
      std::sort(own.begin(), own.end());
      ASSERT_EQ(named, own) << where << ": tet " << t;
    }
  }
  for (int t = 0; t < num_tets; ++t) ASSERT_EQ(seen[t], 1) << where << ": tet " << t;
}

TEST(CollisionTopology, TetGroupsAreAHexMeshsHexesInAnyTetOrder) {
  const mesh::TetMesh box = mesh::make_box({0, 0, 0}, {1, 1, 1}, 3, 2, 2, mesh::HexSplit::kSix);
  const CollisionTopology topo = make_collision_topology(box.tets, box.num_nodes());
  expect_valid_groups(topo, "generator's order");
  ASSERT_EQ(topo.group_begin.size(), 3u * 2 * 2 + 1);
  for (std::size_t g = 0; g + 1 < topo.group_begin.size(); ++g) {
    EXPECT_EQ(topo.group_begin[g + 1] - topo.group_begin[g], 6);
    EXPECT_EQ(topo.group_node_begin[g + 1] - topo.group_node_begin[g], 8);
  }
  const mesh::TetMesh uterus = mesh::make_uterus(mesh::UterusSpec{});
  for (const mesh::TetMesh* m : {&box, &uterus}) {
    Eigen::Matrix4Xi shuffled = m->tets;
    std::mt19937 rng(7);
    for (int t = static_cast<int>(shuffled.cols()) - 1; t > 0; --t)
      shuffled.col(t).swap(shuffled.col(std::uniform_int_distribution<int>(0, t)(rng)));
    const CollisionTopology s = make_collision_topology(shuffled, m->num_nodes());
    expect_valid_groups(s, "shuffled");
    // Groups stay near a hex's size: more than 3 tets each on average.
    EXPECT_GT(static_cast<double>(shuffled.cols()) / static_cast<double>(s.group_begin.size() - 1), 3.0);
  }
  EXPECT_EQ(make_collision_topology(Eigen::Matrix4Xi(4, 0), 3).group_begin, std::vector<int>{0});
}

// The same contacts whatever the tets' order: a wall with a polyp, its tets shuffled, gives the
// unshuffled contacts with the tet indices mapped, and the brute-force list.
TEST(SpatialHash, ShuffledTetOrderFindsTheSameContacts) {
  const mesh::UterusSpec spec;
  const mesh::TetMesh wall = mesh::make_uterus(spec);
  const mesh::WallPoint at = mesh::UterusProfile(spec).inner_wall(0.6, 1.0);
  mesh::PolypSpec ps;
  ps.base_center_m = at.position_m - 0.001 * at.normal;
  ps.axis = at.normal;
  const mesh::TetMesh polyp = mesh::make_polyp(ps);
  std::vector<int> order(wall.num_tets());
  for (int t = 0; t < wall.num_tets(); ++t) order[t] = t;
  std::mt19937 rng(11);
  std::shuffle(order.begin(), order.end(), rng);
  Eigen::Matrix4Xi shuffled(4, wall.num_tets());
  for (int t = 0; t < wall.num_tets(); ++t) shuffled.col(t) = wall.tets.col(order[t]);
  const CollisionTopology tw = make_collision_topology(wall.tets, wall.num_nodes());
  const CollisionTopology ts = make_collision_topology(shuffled, wall.num_nodes());
  const CollisionTopology tp = make_collision_topology(polyp.tets, polyp.num_nodes());
  SpatialHash hash;
  std::vector<VertexTetContact> ordered, mixed, brute;
  hash.detect({&tw, &tp}, {&wall.positions_m, &polyp.positions_m}, &ordered);
  hash.detect({&ts, &tp}, {&wall.positions_m, &polyp.positions_m}, &mixed);
  SpatialHash::detect_brute_force(SpatialHashModel{}, {&ts, &tp}, {&wall.positions_m, &polyp.positions_m}, &brute);
  expect_same_contacts(mixed, brute, "shuffled wall");
  ASSERT_GT(ordered.size(), 5u);
  ASSERT_EQ(mixed.size(), ordered.size());
  for (VertexTetContact& c : mixed)
    if (c.tet_object == 0) c.tet = order[c.tet];
  auto by_vertex_then_tet = [](const VertexTetContact& a, const VertexTetContact& b) {
    return std::tie(a.vertex_object, a.vertex, a.tet_object, a.tet) < std::tie(b.vertex_object, b.vertex, b.tet_object, b.tet);
  };
  std::sort(mixed.begin(), mixed.end(), by_vertex_then_tet);
  for (std::size_t i = 0; i < ordered.size(); ++i) {
    EXPECT_EQ(mixed[i].vertex_object, ordered[i].vertex_object);
    EXPECT_EQ(mixed[i].vertex, ordered[i].vertex);
    EXPECT_EQ(mixed[i].tet, ordered[i].tet);
    EXPECT_NEAR(mixed[i].depth_m, ordered[i].depth_m, 1e-15);
  }
}

// Two long thin tets on one node, one along x and one along y: their group's box covers far more than
// 27 cells a tet, so each is passed alone (stats count two groups), and points inside each are found
// as by brute force.
TEST(SpatialHash, SpreadOutGroupIsPassedTetByTet) {
  Eigen::Matrix4Xi tets(4, 2);
  tets << 0, 0, 1, 4, 2, 5, 3, 6;
  Eigen::Matrix3Xd x(3, 7);
  x << 0, 1.0, 1.0, 1.0, 0, 0.01, 0,  //
      0, 0, 0.01, 0, 1.0, 1.0, 1.0,   //
      0, 0, 0, 0.01, 0, 0, 0.01;
  const CollisionTopology topo = make_collision_topology(tets, 7);
  ASSERT_EQ(topo.group_begin.size(), 2u);   // one group of both tets
  Eigen::Matrix3Xd p(3, 3);
  p << 0.5, 0.002, 0.3,  //
      0.002, 0.5, 0.3,   //
      0.001, 0.001, 0.3;
  const CollisionTopology points = make_collision_topology(Eigen::Matrix4Xi(4, 0), 3);
  SpatialHashModel model;
  model.cell_size_m = 0.01;
  SpatialHash hash(model);
  std::vector<VertexTetContact> c, brute;
  hash.detect({&topo, &points}, {&x, &p}, &c);
  SpatialHash::detect_brute_force(model, {&topo, &points}, {&x, &p}, &brute);
  ASSERT_EQ(brute.size(), 2u);
  expect_same_contacts(c, brute, "spread-out group");
  EXPECT_EQ(hash.last_stats().groups, 2);
}

TEST(SpatialHash, NonFinitePositionIsAnErrorNamingTheNode) {
  const mesh::TetMesh box = mesh::make_box({0, 0, 0}, {1, 1, 1}, 1, 1, 1);
  const CollisionTopology topo = make_collision_topology(box.tets, box.num_nodes());
  Eigen::Matrix3Xd x = box.positions_m;
  x(1, 6) = std::nan("");
  SpatialHash hash;
  std::vector<VertexTetContact> c;
  try {
    hash.detect({&topo}, {&x}, &c);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().element, 6);
    EXPECT_EQ(e.context().field, "collision object 0");
  }
  const Eigen::Matrix3Xd short_x = box.positions_m.leftCols(3);
  EXPECT_THROW(hash.detect({&topo}, {&short_x}, &c), Error);
  EXPECT_THROW(SpatialHash(SpatialHashModel{-1.0, 0, 1e-12, 1e-9, 0}), Error);
}

TEST(SpatialHash, DepthAndDirectionUnderABoundaryFace) {
  const mesh::TetMesh box = mesh::make_box({0, 0, 0}, {1, 1, 1}, 4, 4, 4);
  const CollisionTopology tissue = make_collision_topology(box.tets, box.num_nodes());
  // A rigid tool as a point set (no tets): one point 0.1 below the top face, one 0.05 inside the
  // x = 0 face but deeper in z, one outside.
  const CollisionTopology tool = make_collision_topology(Eigen::Matrix4Xi(4, 0), 3);
  Eigen::Matrix3Xd tool_x(3, 3);
  tool_x << 0.41, 0.05, 1.3,   //
      0.37, 0.43, 0.5,          //
      0.9, 0.37, 0.5;
  SpatialHash hash;
  std::vector<VertexTetContact> c;
  hash.detect({&tissue, &tool}, {&box.positions_m, &tool_x}, &c);
  ASSERT_EQ(count_vertex(c, 1, 0), 1);
  ASSERT_EQ(count_vertex(c, 1, 1), 1);
  EXPECT_EQ(count_vertex(c, 1, 2), 0);
  EXPECT_EQ(c.size(), 2u);   // the conforming box has no self contacts
  for (const VertexTetContact& k : c) {
    if (k.vertex == 0) {
      EXPECT_NEAR(k.depth_m, 0.1, 1e-12);
      EXPECT_NEAR((k.direction - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
    } else {
      // (0.05, 0.43, 0.37) is in a tet of the x = 0 layer: nearest boundary plane is x = 0.
      EXPECT_NEAR(k.depth_m, 0.05, 1e-12);
      EXPECT_NEAR((k.direction + Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
    }
    EXPECT_NEAR(k.barycentric.sum(), 1.0, 1e-12);
  }
  // A point in an interior tet (no boundary faces): the closest boundary point gives the depth.
  Eigen::Matrix3Xd deep(3, 1);
  deep << 0.52, 0.45, 0.3;
  const CollisionTopology probe = make_collision_topology(Eigen::Matrix4Xi(4, 0), 1);
  hash.detect({&tissue, &probe}, {&box.positions_m, &deep}, &c);
  ASSERT_GE(c.size(), 1u);
  EXPECT_NEAR(c[0].depth_m, 0.3, 1e-12);
  EXPECT_NEAR((c[0].direction + Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
}

// 10⁴ random two- and three-object scenes of small jittered boxes with planted hard cases, random
// cell sizes (0.25–4× the edge length, the framework spec's range) and table sizes (down to 7
// buckets, so most buckets mix cells): the hashed contact list equals the brute-force one exactly,
// and the planted cases come out as constructed. (Scenes this small run serially; thread-count
// invariance is checked on the uterus below.)
TEST(SpatialHash, EqualsBruteForceOnTenThousandRandomScenes) {
  std::mt19937 rng(20260101);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  long total_contacts = 0, planted_inside = 0, planted_outside = 0, degenerate_skipped = 0;
  for (int scene = 0; scene < 10000; ++scene) {
    const int nx = 1 + scene % 2;
    mesh::TetMesh a = mesh::make_box({0, 0, 0}, {1, 1, 1}, nx, 1, 1, scene % 3 ? mesh::HexSplit::kSix
                                                                                 : mesh::HexSplit::kFive);
    mesh::TetMesh b = mesh::make_box({0, 0, 0}, {1, 1, 1}, 1, 1 + (scene / 2) % 2, 1);
    for (int i = 0; i < a.num_nodes(); ++i) a.positions_m.col(i) += 0.15 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
                                  .toRotationMatrix();
    const Eigen::Vector3d shift(0.8 * u(rng), 0.8 * u(rng), 0.8 * u(rng));
    for (int i = 0; i < b.num_nodes(); ++i)
      b.positions_m.col(i) = R * (b.positions_m.col(i) + 0.1 * Eigen::Vector3d(u(rng), u(rng), u(rng))) + shift;

    // Planted cases on object b's vertices, against tet 0 of object a (x0..x3).
    const Eigen::Vector3d x0 = a.positions_m.col(a.tets(0, 0)), x1 = a.positions_m.col(a.tets(1, 0)),
                          x2 = a.positions_m.col(a.tets(2, 0)), x3 = a.positions_m.col(a.tets(3, 0));
    const Eigen::Vector3d n = (x2 - x1).cross(x3 - x1).normalized();   // face 0 (x1 x2 x3), either side
    const Eigen::Vector3d on_face = (x1 + x2 + x3) / 3.0;
    const double side = (x0 - x1).dot(n) > 0 ? 1.0 : -1.0;              // +: towards x0 (inside)
    const double h = 1e-7 * (x1 - x0).norm();
    const int kind = scene % 6;
    int planted = -1;
    bool planted_in = false;
    switch (kind) {
      case 0:  // exactly a corner of tet 0
        b.positions_m.col(0) = x2;
        break;
      case 1:  // exactly a face centroid (λ0 = 0 up to rounding, inside the tolerance)
        b.positions_m.col(0) = on_face;
        break;
      case 2:  // just inside face 0, away from every other face
        b.positions_m.col(0) = on_face + side * h * n, planted = 0, planted_in = true;
        break;
      case 3:  // just outside face 0 (the neighbour across it, if any, may hold it: checked below)
        b.positions_m.col(0) = on_face - side * h * n, planted = 0, planted_in = false;
        break;
      case 4:  // b's first tet shares a face with a's tet 0: same corners on that face
        b.positions_m.col(b.tets(1, 0)) = x1, b.positions_m.col(b.tets(2, 0)) = x2,
        b.positions_m.col(b.tets(3, 0)) = x3;
        break;
      case 5:  // a degenerate (flat) tet in a: corner 3 of tet 0 moved onto the plane of 0, 1, 2
        a.positions_m.col(a.tets(3, 0)) = (x0 + x1 + x2) / 3.0;
        b.positions_m.col(0) = (x0 + x1 + x2) / 3.0 + 1e-3 * (x0 - x1);
        break;
    }
    const CollisionTopology ta = make_collision_topology(a.tets, a.num_nodes());
    const CollisionTopology tb = make_collision_topology(b.tets, b.num_nodes(), scene % 4 != 0);
    Objects objects{&ta, &tb};
    Positions positions{&a.positions_m, &b.positions_m};
    Eigen::Matrix3Xd points;
    CollisionTopology tp;
    if (scene % 5 == 0) {   // a third object: a rigid point set
      points.resize(3, 8);
      for (int i = 0; i < 8; ++i) points.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng)) + Eigen::Vector3d(0.5, 0.5, 0.5);
      tp = make_collision_topology(Eigen::Matrix4Xi(4, 0), 8);
      objects.push_back(&tp);
      positions.push_back(&points);
    }
    SpatialHashModel model;
    model.cell_size_m = std::pow(4.0, -1.0 + 2.0 * u01(rng)) * 0.6;   // 0.25× … 4× the edge length
    model.table_size = scene % 7 == 0 ? 7 : next_prime(1 + static_cast<int>(500 * u01(rng)));
    SpatialHash hash(model);
    std::vector<VertexTetContact> hashed, brute;
    hash.detect(objects, positions, &hashed);
    SpatialHash::detect_brute_force(model, objects, positions, &brute);
    expect_same_contacts(hashed, brute, "scene " + std::to_string(scene));
    total_contacts += hashed.size();
    for (const VertexTetContact& c : hashed) {
      ASSERT_TRUE(c.barycentric.allFinite() && std::isfinite(c.depth_m) && c.direction.allFinite());
      ASSERT_GE(c.depth_m, 0.0);
      ASSERT_GE(c.barycentric.minCoeff(), -model.barycentric_tolerance);
    }
    auto hit_tet0 = [&](int v) {
      for (const VertexTetContact& c : hashed)
        if (c.vertex_object == 1 && c.vertex == v && c.tet_object == 0 && c.tet == 0) return true;
      return false;
    };
    if (kind == 0 || kind == 1) {
      ASSERT_TRUE(hit_tet0(0)) << "scene " << scene;
    }
    if (planted == 0 && planted_in) {
      ASSERT_TRUE(hit_tet0(0)) << "scene " << scene;
      ++planted_inside;
    }
    if (planted == 0 && !planted_in) {
      ASSERT_FALSE(hit_tet0(0)) << "scene " << scene;
      ++planted_outside;
    }
    if (kind == 4) {
      for (int k = 1; k < 4; ++k) {
        ASSERT_TRUE(hit_tet0(b.tets(k, 0))) << "scene " << scene;   // on its face
      }
    }
    if (kind == 5) {
      ASSERT_FALSE(hit_tet0(0)) << "scene " << scene;
      ++degenerate_skipped;
    }
  }
  EXPECT_GT(total_contacts, 10000);   // the scenes do overlap
  EXPECT_GT(planted_inside, 1500);
  EXPECT_GT(planted_outside, 1500);
  EXPECT_GT(degenerate_skipped, 1500);
}

// Far from the origin (3·10⁴ m, where a double's spacing is 4e-12 m against a 1e-6 m box margin)
// the quantised coordinates the filter compares (relative to the first tet's first node, 1/1024 of
// a cell) still keep every vertex on a tet's box bounds: a vertex planted exactly on another
// object's corner or face is still found, and the list still equals brute force.
TEST(SpatialHash, QuantisedFilterStaysConservativeFarFromTheOrigin) {
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d far(3.1e4, -2.7e4, 2.9e4);
  long contacts = 0;
  for (int scene = 0; scene < 300; ++scene) {
    mesh::TetMesh a = mesh::make_box({0, 0, 0}, {1, 1, 1}, 2, 2, 1);
    mesh::TetMesh b = mesh::make_box({0, 0, 0}, {1, 1, 1}, 1, 1, 1);
    for (int i = 0; i < a.num_nodes(); ++i) a.positions_m.col(i) += far + 0.1 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    for (int i = 0; i < b.num_nodes(); ++i) b.positions_m.col(i) += far + Eigen::Vector3d(0.7 * u(rng), 0.7 * u(rng), 0.7 * u(rng));
    const int tet = scene % a.num_tets();
    const Eigen::Vector3d x1 = a.positions_m.col(a.tets(1, tet)), x2 = a.positions_m.col(a.tets(2, tet)),
                          x3 = a.positions_m.col(a.tets(3, tet));
    b.positions_m.col(0) = x2;                      // on a corner: on the tet's box bounds
    b.positions_m.col(1) = (x1 + x2 + x3) / 3.0;    // on a face
    const CollisionTopology ta = make_collision_topology(a.tets, a.num_nodes());
    const CollisionTopology tb = make_collision_topology(b.tets, b.num_nodes());
    SpatialHashModel model;
    model.cell_size_m = 0.3 + 0.2 * (scene % 5);
    SpatialHash hash(model);
    std::vector<VertexTetContact> hashed, brute;
    hash.detect({&ta, &tb}, {&a.positions_m, &b.positions_m}, &hashed);
    SpatialHash::detect_brute_force(model, {&ta, &tb}, {&a.positions_m, &b.positions_m}, &brute);
    expect_same_contacts(hashed, brute, "scene " + std::to_string(scene));
    bool corner_found = false;
    for (const VertexTetContact& c : hashed)
      corner_found |= c.vertex_object == 1 && c.vertex == 0 && c.tet_object == 0 && c.tet == tet;
    ASSERT_TRUE(corner_found) << "scene " << scene;
    contacts += hashed.size();
  }
  EXPECT_GT(contacts, 600);
}

// The uterine wall with a polyp whose base sits in it: no self contacts in the conforming wall, the
// polyp's rim nodes inside the wall, and the same list for any table size and thread count.
TEST(SpatialHash, UterusAndPolypInvariantToTableSizeAndThreads) {
  const mesh::UterusSpec spec;
  const mesh::TetMesh wall = mesh::make_uterus(spec);
  const mesh::UterusProfile profile(spec);
  const mesh::WallPoint at = profile.inner_wall(0.7, 0.5);
  mesh::PolypSpec ps;
  ps.base_center_m = at.position_m - 0.001 * at.normal;   // base pushed 1 mm into the wall
  ps.axis = at.normal;
  const mesh::TetMesh polyp = mesh::make_polyp(ps);
  const CollisionTopology tw = make_collision_topology(wall.tets, wall.num_nodes());
  const CollisionTopology tp = make_collision_topology(polyp.tets, polyp.num_nodes());
  const Objects objects{&tw, &tp};
  const Positions positions{&wall.positions_m, &polyp.positions_m};
  std::vector<VertexTetContact> reference;
  SpatialHash::detect_brute_force(SpatialHashModel{}, objects, positions, &reference);
  ASSERT_GT(reference.size(), 5u);
  int polyp_contacts = 0;
  for (const VertexTetContact& c : reference) {
    EXPECT_NE(c.vertex_object, c.tet_object);   // no self contacts
    if (c.vertex_object == 1) {
      // On this gently curved wall the estimate (host face plane, or closest adjacent boundary
      // triangle) is the exact distance to the wall's boundary, found here over all its triangles.
      const Eigen::Vector3d p = polyp.positions_m.col(c.vertex);
      double exact = std::numeric_limits<double>::infinity();
      for (int f = 0; f < tw.boundary_triangles.cols(); ++f)
        exact = std::min(exact, (closest_point_on_triangle(p, wall.positions_m.col(tw.boundary_triangles(0, f)),
                                                           wall.positions_m.col(tw.boundary_triangles(1, f)),
                                                           wall.positions_m.col(tw.boundary_triangles(2, f))) -
                                 p).norm());
      EXPECT_NEAR(c.depth_m, exact, 1e-4) << "polyp vertex " << c.vertex;
      EXPECT_LT(c.depth_m, 0.003);   // 1 mm push + the base's sag into the curved wall
      ++polyp_contacts;
    }
  }
  EXPECT_GT(polyp_contacts, 10);
  for (const int table : {0, 101, 100003})
    for (const int threads : {1, 2, 3}) {
      for (const double cell_scale : {0.0, 0.25, 4.0}) {
        SpatialHashModel m;
        m.table_size = table;
        m.num_threads = threads;
        m.cell_size_m = cell_scale * 0.005;
        SpatialHash hash(m);
        std::vector<VertexTetContact> c;
        hash.detect(objects, positions, &c);
        hash.detect(objects, positions, &c);   // reuse of the table between steps
        expect_same_contacts(c, reference, "table " + std::to_string(table) + " threads " + std::to_string(threads));
      }
    }
}

// The benchmark's kind of scene (a wall with three polyps, 4 objects) deforming over a few updates:
// 1, 2, 3 and 4 threads give the brute-force list, element for element, at every update.
TEST(SpatialHash, DeformingWallWithPolypsSameForAnyThreadCount) {
  const mesh::UterusSpec spec;
  std::vector<mesh::TetMesh> meshes{mesh::make_uterus(spec)};
  const mesh::UterusProfile profile(spec);
  for (int p = 0; p < 3; ++p) {
    const mesh::WallPoint at = profile.inner_wall(0.55 + 0.12 * p, 1.7 * p);
    mesh::PolypSpec ps;
    ps.base_center_m = at.position_m - 0.001 * at.normal;
    ps.axis = at.normal;
    meshes.push_back(mesh::make_polyp(ps));
  }
  std::vector<CollisionTopology> topo;
  std::vector<Eigen::Matrix3Xd> x;
  for (const mesh::TetMesh& m : meshes) topo.push_back(make_collision_topology(m.tets, m.num_nodes())), x.push_back(m.positions_m);
  Objects objects;
  Positions positions;
  for (std::size_t i = 0; i < meshes.size(); ++i) objects.push_back(&topo[i]), positions.push_back(&x[i]);
  std::vector<SpatialHash> hashes;
  for (const int threads : {1, 2, 3, 4}) {
    SpatialHashModel m;
    m.num_threads = threads;
    hashes.emplace_back(m);
  }
  long total = 0;
  for (int step = 0; step < 4; ++step) {
    for (std::size_t i = 0; i < x.size(); ++i)   // a 0.5 mm wave travelling over the scene
      for (int c = 0; c < x[i].cols(); ++c)
        x[i].col(c) = meshes[i].positions_m.col(c) +
                      5e-4 * Eigen::Vector3d::Constant(std::sin(0.8 * step + 300.0 * meshes[i].positions_m(2, c)));
    std::vector<VertexTetContact> reference;
    SpatialHash::detect_brute_force(SpatialHashModel{}, objects, positions, &reference);
    total += reference.size();
    for (SpatialHash& h : hashes) {
      std::vector<VertexTetContact> c;
      h.detect(objects, positions, &c);
      EXPECT_EQ(h.last_stats().threads, h.model().num_threads);
      expect_same_contacts(c, reference, "step " + std::to_string(step) + " threads " +
                                             std::to_string(h.model().num_threads));
    }
  }
  EXPECT_GT(total, 4 * 30);
}

// A tet spanning more than 2²¹ cells is an Error naming it; a vertex far beyond every cell any tet
// reaches (1e300 m) is clamped, finds nothing and corrupts nothing.
TEST(SpatialHash, OversizedTetIsAnErrorAndFarVertexFindsNothing) {
  const mesh::TetMesh box = mesh::make_box({0, 0, 0}, {1, 1, 1}, 2, 2, 2);
  const CollisionTopology topo = make_collision_topology(box.tets, box.num_nodes());
  SpatialHashModel fine;
  fine.cell_size_m = 0.5 / 200.0;   // a 0.5 m tet spans 201³ > 2²¹ cells
  SpatialHash hash(fine);
  std::vector<VertexTetContact> c;
  try {
    hash.detect({&topo}, {&box.positions_m}, &c);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "collision object 0");
    EXPECT_EQ(e.context().element, 0);
  }
  const CollisionTopology points = make_collision_topology(Eigen::Matrix4Xi(4, 0), 3);
  Eigen::Matrix3Xd p(3, 3);
  p << 1e300, 0.3, -1e300,  //
      -1e300, 0.2, 0.2,     //
      0.1, 0.1, 1e300;
  SpatialHash coarse;
  coarse.detect({&topo, &points}, {&box.positions_m, &p}, &c);
  ASSERT_EQ(c.size(), 1u);   // only the point at (0.3, 0.2, 0.1), inside one tet
  EXPECT_EQ(c[0].vertex_object, 1);
  EXPECT_EQ(c[0].vertex, 1);
  std::vector<VertexTetContact> brute;
  SpatialHash::detect_brute_force(SpatialHashModel{}, {&topo, &points}, {&box.positions_m, &p}, &brute);
  expect_same_contacts(c, brute, "far points");
}

// A tet more than 2²⁰ cells from the first tet's first node is an Error naming its object and tet;
// the detector is not corrupted by it (the next update, with the object moved back, equals brute
// force), and a degenerate tet out there is skipped as it holds no vertex.
TEST(SpatialHash, TetBeyondTheQuantisedRangeIsAnError) {
  const mesh::TetMesh a = mesh::make_box({0, 0, 0}, {1, 1, 1}, 2, 2, 2);
  mesh::TetMesh b = mesh::make_box({0, 0, 0}, {1, 1, 1}, 1, 1, 1);
  const CollisionTopology ta = make_collision_topology(a.tets, a.num_nodes());
  const CollisionTopology tb = make_collision_topology(b.tets, b.num_nodes());
  SpatialHashModel model;
  model.cell_size_m = 0.5;
  SpatialHash hash(model);
  Eigen::Matrix3Xd far = b.positions_m;
  far.row(1).array() += 1.1 * 0.5 * (1 << 20);   // 1.1 × 2²⁰ cells along y
  std::vector<VertexTetContact> c;
  try {
    hash.detect({&ta, &tb}, {&a.positions_m, &far}, &c);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "collision object 1");
    EXPECT_EQ(e.context().element, 0);
    EXPECT_NE(std::string(e.what()).find("2^20 hash cells"), std::string::npos) << e.what();
  }
  b.positions_m.array() += 0.3;   // overlapping the first box
  std::vector<VertexTetContact> brute;
  hash.detect({&ta, &tb}, {&a.positions_m, &b.positions_m}, &c);
  SpatialHash::detect_brute_force(model, {&ta, &tb}, {&a.positions_m, &b.positions_m}, &brute);
  ASSERT_GT(brute.size(), 8u);
  expect_same_contacts(c, brute, "after the error");
  Eigen::Matrix3Xd flat = far;
  flat.row(2).setConstant(0.25);   // every far tet flat: zero volume, skipped
  hash.detect({&ta, &tb}, {&a.positions_m, &flat}, &c);
  SpatialHash::detect_brute_force(model, {&ta, &tb}, {&a.positions_m, &flat}, &brute);
  expect_same_contacts(c, brute, "flat far tets");
}

// Self-collision: one object made of two overlapping boxes (not connected) finds each box's nodes
// inside the other; with self_collision off it finds none.
TEST(SpatialHash, SelfCollisionOfOneObject) {
  const mesh::TetMesh box = mesh::make_box({0, 0, 0}, {1, 1, 1}, 2, 2, 2);
  const int n = box.num_nodes();
  Eigen::Matrix3Xd x(3, 2 * n);
  x << box.positions_m, (box.positions_m.array() + 0.3).matrix();
  Eigen::Matrix4Xi tets(4, 2 * box.num_tets());
  tets << box.tets, (box.tets.array() + n).matrix();
  std::vector<VertexTetContact> c;
  SpatialHash hash;
  const CollisionTopology self = make_collision_topology(tets, 2 * n, true);
  hash.detect({&self}, {&x}, &c);
  // Nodes of box 2 strictly inside box 1: grid coordinates 0.3 + {0, .5, 1} < 1 on every axis → 2³.
  std::vector<char> hit(2 * n, 0);
  for (const VertexTetContact& k : c) hit[k.vertex] = 1;
  int hits_second = 0, hits_first = 0;
  for (int i = 0; i < n; ++i) hits_first += hit[i], hits_second += hit[n + i];
  EXPECT_EQ(hits_second, 8);
  EXPECT_EQ(hits_first, 8);   // box 1's nodes with coordinates in {0.5, 1}³ lie in box 2
  const CollisionTopology no_self = make_collision_topology(tets, 2 * n, false);
  SpatialHash hash2;
  hash2.detect({&no_self}, {&x}, &c);
  EXPECT_TRUE(c.empty());
}

}  // namespace
}  // namespace tessera::collide
