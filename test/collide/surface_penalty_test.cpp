// Triangle penalty contact (surface_penalty.hpp): a sphere sliding over a coarse block at constant
// depth feels a constant force where the node penalty ripples, a tool over an edge or corner of the
// mesh counts one contact, and the linearisation is the finite-difference derivative of the forces.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numeric>

#include "tessera/collide/penalty_contact.hpp"
#include "tessera/collide/surface_penalty.hpp"
#include "tessera/mesh/generate.hpp"
#include "tessera/mesh/surface.hpp"

namespace tessera::collide {
namespace {

struct Block {
  mesh::TetMesh tets;
  Eigen::Matrix3Xi triangles;  // over tet-mesh node indices
  std::vector<int> surface_nodes;
};

// 40 × 40 × 20 mm, 5 mm cells (the default scene's block): top face at z = 20 mm.
Block coarse_block() {
  Block b;
  b.tets = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.04, 0.04, 0.02), 8, 8, 4);
  const mesh::Surface s = mesh::extract_surface(b.tets);
  b.surface_nodes = s.nodes;
  b.triangles = s.mesh.triangles;
  for (int t = 0; t < b.triangles.cols(); ++t)
    for (int k = 0; k < 3; ++k) b.triangles(k, t) = s.nodes[b.triangles(k, t)];
  return b;
}

std::vector<int> all(int n) {
  std::vector<int> v(n);
  std::iota(v.begin(), v.end(), 0);
  return v;
}

ToolState sphere_at(const Eigen::Vector3d& centre) {
  ToolState s;
  s.T_world_tool.translation() = centre;
  return s;
}

// The 5 mm probe 1 mm into the top face, slid 20 mm along a line that crosses node rows, edges and
// corners at all offsets: the triangle contact is k δ straight up at every position, the node
// penalty's force swings as nodes enter and leave the sphere.
TEST(SurfacePenalty, SphereSlidingAtConstantDepthFeelsAConstantForceWhereTheNodePenaltyRipples) {
  const Block b = coarse_block();
  const Eigen::Matrix3Xd& x = b.tets.positions_m;
  const Eigen::Matrix3Xd v = Eigen::Matrix3Xd::Zero(3, x.cols());
  const PenaltyContactModel model{500.0, 0.0};
  const ToolModel probe{"probe", 0.005, 0.0};
  const SurfaceAdjacency surface(b.triangles, static_cast<int>(x.cols()));
  const double depth = 0.001;
  double tri_min = 1e9, tri_max = 0.0, node_min = 1e9, node_max = 0.0, lateral = 0.0;
  for (int i = 0; i <= 200; ++i) {
    const Eigen::Vector3d c(0.01 + 0.0001 * i, 0.0175 + 0.00005 * i, 0.02 + 0.005 - depth);
    ContactResult tri, node;
    compute_surface_penalty_contact(model, probe, sphere_at(c), x, v, surface, all(static_cast<int>(b.triangles.cols())), &tri);
    compute_penalty_contact(model, probe, sphere_at(c), x, v, b.surface_nodes, &node);
    ASSERT_EQ(tri.num_contacts, 1) << "i = " << i;
    tri_min = std::min(tri_min, tri.force_on_tool_world_N.z()), tri_max = std::max(tri_max, tri.force_on_tool_world_N.z());
    node_min = std::min(node_min, node.force_on_tool_world_N.z()), node_max = std::max(node_max, node.force_on_tool_world_N.z());
    lateral = std::max(lateral, tri.force_on_tool_world_N.head<2>().norm());
    // The tissue's nodal forces are the reaction, shared by barycentric weights.
    EXPECT_NEAR((tri.node_force_N.rowwise().sum() + tri.force_on_tool_world_N).norm(), 0.0, 1e-15);
  }
  std::printf("triangle contact Fz %.6f..%.6f N; node penalty Fz %.4f..%.4f N\n", tri_min, tri_max, node_min, node_max);
  const double expected = model.stiffness_N_m * depth;  // upwards on the tool
  EXPECT_NEAR(tri_min, expected, 1e-12);
  EXPECT_NEAR(tri_max, expected, 1e-12);
  EXPECT_LT(lateral, 1e-12);
  EXPECT_GT((node_max - node_min) / node_max, 0.5);  // ripple of the node penalty on this mesh
}

// A capsule (the hysteroscope) across the top face, its axis 0.5 mm below the sphere-swept surface:
// one contact, at the foot of the axis point nearest the face, of depth 0.5 mm.
TEST(SurfacePenalty, CapsuleAcrossAFaceTouchesAtItsNearestAxisPoint) {
  const Block b = coarse_block();
  const Eigen::Matrix3Xd v = Eigen::Matrix3Xd::Zero(3, b.tets.positions_m.cols());
  const ToolModel scope{"scope", 0.0025, 0.03};
  ToolState s;
  // Tip at (20, 20, 22 mm); the axis goes back along −z_tool, tilted 60° from the vertical, so it
  // rises from the tip: the tip is the nearest point, 2 mm above the face.
  s.T_world_tool.linear() = Eigen::AngleAxisd(M_PI / 3, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                            Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  s.T_world_tool.translation() = Eigen::Vector3d(0.0213, 0.0187, 0.02 + 0.002);
  const SurfaceAdjacency surface(b.triangles, static_cast<int>(b.tets.positions_m.cols()));
  ContactResult out;
  compute_surface_penalty_contact({500.0, 0.0}, scope, s, b.tets.positions_m, v, surface,
                                  all(static_cast<int>(b.triangles.cols())), &out);
  ASSERT_EQ(out.num_contacts, 1);
  EXPECT_NEAR(out.max_penetration_m, 0.0005, 1e-12);
  EXPECT_NEAR(out.force_on_tool_world_N.z(), 500.0 * 0.0005, 1e-9);
  EXPECT_LT(out.force_on_tool_world_N.head<2>().norm(), 1e-9);
}

// f_a = w_a f(q) on a tilted, irregular triangle patch: the lumped blocks K_a = w_a k n nᵀ equal
// the row sums Σ_b of the finite-difference blocks −∂f_a/∂x_b along n (up to the left-out turning
// normal and moving weights, which vanish with the penetration p: at p = 5 µm they are < 1 %), each
// pair block equals w_a w_b k n nᵀ, and the damping
// blocks are −∂f_a/∂v_b = w_a w_b c n nᵀ summed the same way.
TEST(SurfacePenalty, StiffnessAndDampingBlocksAreTheFiniteDifferenceDerivative) {
  Eigen::Matrix3Xd x(3, 3);
  x.col(0) << 0.0, 0.0, 0.0;
  x.col(1) << 0.006, 0.001, 0.0008;
  x.col(2) << 0.001, 0.005, -0.0005;
  Eigen::Matrix3Xi tri(3, 1);
  tri << 0, 1, 2;
  const SurfaceAdjacency surface(tri, 3);
  const ToolModel probe{"probe", 0.005, 0.0};
  const PenaltyContactModel model{800.0, 0.3};
  const Eigen::Vector3d face_n = (x.col(1) - x.col(0)).cross(x.col(2) - x.col(0)).normalized();
  const Eigen::Vector3d centroid = x.rowwise().mean();
  const Eigen::Vector3d c = centroid + (0.005 - 0.000005) * face_n;  // 5 µm deep over the centroid
  Eigen::Matrix3Xd v = Eigen::Matrix3Xd::Zero(3, 3);
  v.col(1) << 0.0, 0.0, -0.001;  // a node moving, so the damping term is active
  auto forces = [&](const Eigen::Matrix3Xd& xx, const Eigen::Matrix3Xd& vv) {
    ContactResult out;
    compute_surface_penalty_contact(model, probe, sphere_at(c), xx, vv, surface, {0}, &out);
    return out;
  };
  const ContactResult base = forces(x, v);
  ASSERT_EQ(base.num_contacts, 1);
  ASSERT_EQ(base.contact_nodes.size(), 3u);
  const Eigen::Vector3d n = -face_n;  // the surface is pushed away from the sphere centre
  const double h = 1e-10;
  for (int a = 0; a < 3; ++a) {
    const int ka = static_cast<int>(std::find(base.contact_nodes.begin(), base.contact_nodes.end(), a) - base.contact_nodes.begin());
    double k_row = 0.0, c_row = 0.0;
    for (int bnode = 0; bnode < 3; ++bnode) {
      Eigen::Matrix3Xd xp = x, xm = x, vp = v, vm = v;
      xp.col(bnode) += h * n, xm.col(bnode) -= h * n;
      vp.col(bnode) += h * n, vm.col(bnode) -= h * n;
      const double k_ab = -n.dot(forces(xp, v).node_force_N.col(a) - forces(xm, v).node_force_N.col(a)) / (2 * h);
      const double c_ab = -n.dot(forces(x, vp).node_force_N.col(a) - forces(x, vm).node_force_N.col(a)) / (2 * h);
      // The exact pair blocks the lumping sums (surface_penalty.hpp).
      const Eigen::Vector3d w = Eigen::Vector3d::Constant(1.0 / 3.0);  // over the centroid
      EXPECT_NEAR(k_ab, w[a] * w[bnode] * model.stiffness_N_m, 0.03 * w[a] * w[bnode] * model.stiffness_N_m) << a << bnode;
      EXPECT_NEAR(c_ab, w[a] * w[bnode] * model.damping_N_s_m, 1e-6 * model.damping_N_s_m) << a << bnode;
      k_row += k_ab, c_row += c_ab;
    }
    EXPECT_NEAR(n.dot(base.node_stiffness_N_m[ka] * n), k_row, 0.02 * k_row) << "node " << a;
    EXPECT_NEAR(n.dot(base.node_damping_N_s_m[ka] * n), c_row, 1e-6 * c_row) << "node " << a;
    EXPECT_NEAR((base.node_stiffness_N_m[ka] - base.node_stiffness_N_m[ka].transpose()).norm(), 0.0, 1e-12);
  }
}

}  // namespace
}  // namespace tessera::collide
