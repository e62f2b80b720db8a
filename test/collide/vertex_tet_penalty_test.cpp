#include "tessera/collide/vertex_tet_penalty.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "tessera/mesh/generate.hpp"
#include "tessera/mesh/tet_mesh.hpp"

namespace tessera::collide {
namespace {

// Two overlapping boxes: the response pushes box b's penetrating nodes out, the spring law holds at
// each node, and the total force and total moment over both bodies vanish to rounding (framework
// paper spec §8.3 item 6: force on tissue = −force on instrument).
TEST(VertexTetPenalty, SpringLawAndMomentumBalance) {
  const mesh::TetMesh a = mesh::make_box({0, 0, 0}, {0.02, 0.02, 0.02}, 3, 3, 3);
  mesh::TetMesh b = mesh::make_box({0.004, 0.003, 0.017}, {0.01, 0.01, 0.01}, 2, 2, 2);   // 3 mm into a's top
  const CollisionTopology ta = make_collision_topology(a.tets, a.num_nodes());
  const CollisionTopology tb = make_collision_topology(b.tets, b.num_nodes());
  const std::vector<const CollisionTopology*> objects{&ta, &tb};
  const std::vector<const Eigen::Matrix3Xd*> x{&a.positions_m, &b.positions_m};
  const Eigen::Matrix3Xd va = Eigen::Matrix3Xd::Zero(3, a.num_nodes());
  Eigen::Matrix3Xd vb = Eigen::Matrix3Xd::Zero(3, b.num_nodes());
  vb.row(2).setConstant(-0.05);   // b moving further in: damping adds to the push
  SpatialHash hash;
  std::vector<VertexTetContact> contacts;
  hash.detect(objects, x, &contacts);
  ASSERT_FALSE(contacts.empty());
  const VertexTetPenaltyModel model{1e6, 10.0};   // 1e6 N/m: stiff, still finite and balanced
  std::vector<Eigen::Matrix3Xd> f;
  compute_vertex_tet_penalty(model, contacts, x, {&va, &vb}, objects, &f);
  Eigen::Vector3d total = Eigen::Vector3d::Zero(), moment = Eigen::Vector3d::Zero();
  double largest = 0.0;
  for (int o = 0; o < 2; ++o)
    for (int i = 0; i < f[o].cols(); ++i) {
      total += f[o].col(i);
      moment += x[o]->col(i).cross(f[o].col(i));
      largest = std::max(largest, f[o].col(i).norm());
      ASSERT_TRUE(f[o].col(i).allFinite());
    }
  EXPECT_LT(total.norm(), 1e-12 * largest * contacts.size());
  EXPECT_LT(moment.norm(), 1e-12 * largest * 0.03 * contacts.size());
  // b's bottom nodes at z = 0.017 sit 3 mm below a's top face: f = (k 0.003 + c 0.05) ẑ for those
  // found in a tet owning the top face (one contact per such node away from shared faces).
  int checked = 0;
  for (const VertexTetContact& c : contacts) {
    if (c.vertex_object != 1 || std::abs(c.direction.z() - 1.0) > 1e-12) continue;
    EXPECT_NEAR(c.depth_m, 0.003, 1e-12);
    int same_vertex = 0;
    for (const VertexTetContact& d : contacts) same_vertex += d.vertex_object == 1 && d.vertex == c.vertex;
    if (same_vertex == 1) {
      EXPECT_NEAR(f[1](2, c.vertex), 1e6 * 0.003 + 10.0 * 0.05, 1e-6);
      ++checked;
    }
  }
  EXPECT_GT(checked, 0);
}

}  // namespace
}  // namespace tessera::collide
