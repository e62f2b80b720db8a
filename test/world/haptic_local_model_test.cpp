// The contact's local model between tissue updates (penalty_contact.hpp, simulation.hpp): the
// tissue's step compliance it is built from, checked against perturbed steps.
#include <gtest/gtest.h>

#include <filesystem>

#include "tessera/world/simulation.hpp"

namespace tessera::world {
namespace {

const std::filesystem::path kProbeScene = std::filesystem::path(TESSERA_DATA_DIR) / "scenes/tissue_probe.yaml";

// DeformableBody::step_compliance_m_N against finite differences of the step itself: the probe
// scene's block (corotational, cg_lagged) stepped 2 ms from rest with a contact spring at a top node,
// once as is and once with 10 mN more on one DOF of each listed node. The linearised implicit step is
// linear in its external force, so (x' − x) / δ must equal C's column to the solver tolerance.
TEST(TissueStepCompliance, EqualsThePerturbedStepsResponse) {
  Simulation sim(scene::load_scene_file(kProbeScene), builtin_registry());
  tissue::DeformableBody& body = *sim.tissue();
  const Eigen::Matrix3Xd& X = body.rest_mesh().positions_m;
  auto nearest = [&](const Eigen::Vector3d& p) {
    Eigen::Index best;
    (X.colwise() - p).colwise().squaredNorm().minCoeff(&best);
    return static_cast<int>(best);
  };
  const int top = nearest({0.02, 0.02, 0.02}), side = nearest({0.025, 0.02, 0.02}), base = nearest({0.02, 0.02, 0.0});
  const std::vector<int> nodes = {top, side, base};
  const Eigen::Vector3d n(0.0, 0.0, 1.0);
  const double h = 0.002, delta = 0.01;
  auto step_with = [&](int node, int axis) {
    body.reset();
    Eigen::Matrix3Xd f = Eigen::Matrix3Xd::Zero(3, X.cols());
    f(2, top) = 0.05;
    if (node >= 0) f(axis, node) += delta;
    body.set_external_forces(f);
    body.set_external_stiffness({top}, {500.0 * n * n.transpose()}, {0.05 * n * n.transpose()});
    body.step(h);
    return Eigen::Matrix3Xd(body.positions_m());
  };
  const Eigen::Matrix3Xd x = step_with(-1, 0);
  const Eigen::MatrixXd C = body.step_compliance_m_N(nodes);
  ASSERT_EQ(C.rows(), 9);
  ASSERT_EQ(C.cols(), 9);
  EXPECT_LT((C - C.transpose()).norm(), 1e-6 * C.norm());  // h² S⁻¹ is symmetric
  EXPECT_EQ((C.block<3, 9>(6, 0).norm()), 0.0);  // the glued base node does not move
  for (int col = 0; col < 6; ++col) {
    const Eigen::Matrix3Xd dx = (step_with(nodes[col / 3], col % 3) - x) / delta;
    Eigen::VectorXd fd(9);
    for (int a = 0; a < 3; ++a) fd.segment<3>(3 * a) = dx.col(nodes[a]);
    EXPECT_LT((fd - C.col(col)).norm(), 1e-4 * C.col(col).norm()) << "column " << col;
  }
  // The contact spring at the top node stiffens its normal response: far less than the side node's.
  EXPECT_LT(C(2, 2), 0.5 * C(5, 5));
  EXPECT_THROW(body.step_compliance_m_N({-1}), Error);
  body.reset();
  EXPECT_THROW(body.step_compliance_m_N(nodes), Error);  // no step since reset
}

}  // namespace
}  // namespace tessera::world
