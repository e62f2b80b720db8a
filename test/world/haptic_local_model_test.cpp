// The contact's local model between tissue updates (penalty_contact.hpp, simulation.hpp): the
// tissue's step compliance it is built from, checked against perturbed steps.
#include <gtest/gtest.h>

#include <filesystem>

#include "tessera/common/error.hpp"
#include "tessera/tissue/fem_body.hpp"
#include "tessera/world/simulation.hpp"

namespace tessera::world {
namespace {

const std::filesystem::path kProbeScene = std::filesystem::path(TESSERA_DATA_DIR) / "scenes/tissue_probe.yaml";

// DeformableBody::static_compliance_m_N against finite differences of static equilibria: the probe
// scene's block (corotational, bottom glued) with gravity cancelled, solved once unloaded and once
// with 10 µN on one DOF of a listed node; at 10 µN the displacement is ~0.5 µm, where the warped law is
// linear to ~1e-4, so (x' − x) / δ must equal C's column.
TEST(TissueStaticCompliance, EqualsTheStaticResponseToASmallForce) {
  Simulation sim(scene::load_scene_file(kProbeScene), builtin_registry());
  auto& body = dynamic_cast<tissue::FemBody&>(*sim.tissue());
  const Eigen::Matrix3Xd& X = body.rest_mesh().positions_m;
  auto nearest = [&](const Eigen::Vector3d& p) {
    Eigen::Index best;
    (X.colwise() - p).colwise().squaredNorm().minCoeff(&best);
    return static_cast<int>(best);
  };
  const int top = nearest({0.02, 0.02, 0.02}), side = nearest({0.025, 0.02, 0.02}), base = nearest({0.02, 0.02, 0.0});
  const std::vector<int> nodes = {top, side, base};
  const double delta = 1e-5;
  auto equilibrium_with = [&](int node, int axis) {
    body.reset();
    Eigen::Matrix3Xd f = -body.model().gravity_force_N;
    if (node >= 0) f(axis, node) += delta;
    body.set_external_forces(f);
    body.solve_static(3, 1e-9);
    return Eigen::Matrix3Xd(body.positions_m());
  };
  const Eigen::Matrix3Xd x = equilibrium_with(-1, 0);
  const Eigen::MatrixXd C = body.static_compliance_m_N(nodes);
  ASSERT_EQ(C.rows(), 9);
  ASSERT_EQ(C.cols(), 9);
  EXPECT_LT((C - C.transpose()).norm(), 1e-9 * C.norm());  // K⁻¹ is symmetric
  EXPECT_EQ((C.block<3, 9>(6, 0).norm()), 0.0);            // the glued base node does not move
  for (const int col : {0, 2, 4, 5}) {  // top x and z, side y and z
    const Eigen::Matrix3Xd du = (equilibrium_with(nodes[col / 3], col % 3) - x) / delta;
    Eigen::VectorXd fd(9);
    for (int a = 0; a < 3; ++a) fd.segment<3>(3 * a) = du.col(nodes[a]);
    EXPECT_LT((fd - C.col(col)).norm(), 1e-3 * C.col(col).norm()) << "column " << col;
  }
  // A top node under a vertical force yields tens of N/m: 1/C_zz within the block's 10–100 N/m.
  EXPECT_GT(1.0 / C(2, 2), 10.0);
  EXPECT_LT(1.0 / C(2, 2), 100.0);
  EXPECT_TRUE((body.static_compliance_m_N({side, top}).block<3, 3>(3, 0) == C.block<3, 3>(0, 3)));  // any node order
  EXPECT_THROW(body.static_compliance_m_N({-1}), Error);
}

}  // namespace
}  // namespace tessera::world
