// Muscle fibres (tongue paper eq. 2, spec §2.5–2.7, §8.5–8.6) and the Table 1 tongue case.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cstdio>
#include <random>

#include "fixtures.hpp"
#include "tessera/common/error.hpp"
#include "tessera/mesh/quality.hpp"
#include "tessera/tissue/tongue.hpp"

namespace tessera::tissue {
namespace {

FemBody fibre_block(FibreWeighting weighting = FibreWeighting::kNormalised) {
  const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.02, 0.01, 0.01), 2, 1, 1, mesh::HexSplit::kFive);
  FemSpec s;
  s.material = testing::material(MaterialLaw::kCorotational, 1e4, 0.45);
  s.fibre_weighting = weighting;
  MuscleSpec m{"x_fibres", {{0, 1}, {1, 2}, {3, 4}, {4, 5}, {6, 7}, {7, 8}, {9, 10}, {10, 11}}};
  s.muscles.push_back(m);
  return testing::make_body(box, s);
}

TEST(Muscle, FibreJacobianMatchesFiniteDifferencesAndIsNegativeSemidefinite) {
  FemBody body = fibre_block();
  body.set_activation(0, 1.5);
  EXPECT_NEAR(body.model().fibre_weight.sum(), 1.0, 1e-14);  // normalised weights: tensions sum to a_m
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Matrix3Xd x = body.model().rest_positions_m;
  for (int i = 0; i < x.size(); ++i) x(i) += 0.002 * u(rng);
  const FemEvaluation ev = body.evaluate(x, true);
  const Eigen::MatrixXd Kf = Eigen::MatrixXd(ev.fibre_stiffness);  // −F_m
  const int n = static_cast<int>(x.size());
  Eigen::MatrixXd fd(n, n);
  for (int d = 0; d < n; ++d) {
    Eigen::Matrix3Xd xp = x, xm = x;
    xp(d) += 1e-7;
    xm(d) -= 1e-7;
    const Eigen::Matrix3Xd df = body.evaluate(xp, false).fibre_force_N - body.evaluate(xm, false).fibre_force_N;
    fd.col(d) = -Eigen::Map<const Eigen::VectorXd>(df.data(), n) / 2e-7;
  }
  EXPECT_LT((Kf - fd).norm(), 1e-6 * Kf.norm());
  EXPECT_LT((Kf - Kf.transpose()).norm(), 1e-14 * Kf.norm());
  const Eigen::VectorXd eig = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Kf).eigenvalues();
  EXPECT_GE(eig.minCoeff(), -1e-12 * Kf.norm());  // F_m negative semidefinite
  // Fibre forces are internal: zero net force (linear momentum is conserved, spec §8.6).
  EXPECT_LT(ev.fibre_force_N.rowwise().sum().norm(), 1e-15);
  EXPECT_THROW(body.set_activation(0, -0.1), Error);
  EXPECT_THROW(body.set_activation(1, 1.0), Error);
}

TEST(Muscle, FreeFloatingContractionKeepsZeroMomentum) {
  FemBody body = fibre_block();
  body.set_activation(0, 0.5);
  for (int k = 0; k < 50; ++k) body.step(0.005);
  const Eigen::Vector3d p = body.velocities_m_s() * body.model().mass_kg;
  EXPECT_LT(p.norm(), 1e-15);
  // The muscle shortened the block along x.
  const Eigen::Matrix3Xd& x = body.positions_m();
  EXPECT_LT(x.row(0).maxCoeff() - x.row(0).minCoeff(), 0.02 - 1e-4);
  EXPECT_THROW(body.model().muscle_index("no_such_muscle"), Error);
}

// A static contraction: the block's x = 0 face is held and its x fibres pull. The static solve's
// relative residual is scaled by the fibre load, so it converges in a few Newton iterations (it used
// to run all of them and report a residual of 1e285), and the block shortens along x.
TEST(Muscle, StaticContractionConverges) {
  const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.02, 0.01, 0.01), 2, 1, 1, mesh::HexSplit::kFive);
  FemSpec s;
  s.material = testing::material(MaterialLaw::kCorotational, 1e4, 0.45);
  s.muscles.push_back(MuscleSpec{"x_fibres", {{0, 1}, {1, 2}, {3, 4}, {4, 5}, {6, 7}, {7, 8}, {9, 10}, {10, 11}}});
  for (int i = 0; i < box.num_nodes(); ++i)
    if (box.positions_m(0, i) < 1e-12) s.fixed_nodes.push_back(i);
  FemBody body = testing::make_body(box, s);
  body.set_activation(0, 0.05);
  const StepReport r = body.solve_static(50, 1e-10);
  EXPECT_LE(r.residual, 1e-10);
  EXPECT_LT(r.iterations, 20);
  EXPECT_LT(body.positions_m().row(0).maxCoeff(), 0.02 - 1e-5);
}

// The chain weighting makes the muscle's pull a_m independent of how many edges a fibre is cut into:
// a 2 cm bar of 4 parallel fibre chains, cut into 2 or 4 cells along x, pulls its end face with
// exactly a_m at rest (fibres are straight there), where the normalised weighting gives ≈ a_m / cells.
TEST(Muscle, ChainWeightingPullsWithTheActivationAtAnyRefinement) {
  for (int cells : {2, 4}) {
    const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.02, 0.01, 0.01), cells, 1, 1, mesh::HexSplit::kFive);
    for (FibreWeighting w : {FibreWeighting::kChain, FibreWeighting::kNormalised}) {
      FemSpec s;
      s.material = testing::material(MaterialLaw::kCorotational, 1e4, 0.45);
      s.fibre_weighting = w;
      MuscleSpec m{"x_fibres", {}};
      for (int chain = 0; chain < 4; ++chain)
        for (int i = 0; i < cells; ++i) m.edges.push_back({chain * (cells + 1) + i, chain * (cells + 1) + i + 1});
      s.muscles.push_back(m);
      FemBody body = testing::make_body(box, s);
      body.set_activation(0, 0.3);
      const FemEvaluation ev = body.evaluate(body.model().rest_positions_m, false);
      double pull_N = 0.0;  // −x force on the x = 0.02 m face
      for (int i = 0; i < box.num_nodes(); ++i)
        if (box.positions_m(0, i) > 0.02 - 1e-12) pull_N -= ev.fibre_force_N(0, i);
      if (w == FibreWeighting::kChain)
        EXPECT_NEAR(pull_N, 0.3, 1e-14) << cells << " cells";
      else  // the end edges' share of the muscle's mass: about a_m / cells (0.075 N of 0.3 at 4 cells)
        EXPECT_NEAR(pull_N, 0.3 / cells, 0.3 * 0.3 / cells) << cells << " cells";
    }
  }
  // A branching edge set is not a chain: refused, naming the muscle and the node.
  const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.02, 0.01, 0.01), 2, 1, 1, mesh::HexSplit::kFive);
  FemSpec s;
  s.material = testing::material(MaterialLaw::kCorotational, 1e4, 0.45);
  s.fibre_weighting = FibreWeighting::kChain;
  s.muscles.push_back(MuscleSpec{"fan", {{1, 0}, {1, 2}, {1, 4}}});
  try {
    testing::make_body(box, s);
    ADD_FAILURE() << "a branching muscle was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("fan' branch at node 1"), std::string::npos) << e.what();
  }
}

// The fan-shaped stand-in (tongue.hpp, TongueShape::kFan): a valid tongue-sized mesh of the paper's
// size, 126 fixed nodes (the paper: 117), every muscle a set of serial fibre chains, and the
// genioglossus fibres radial: each chain runs from a fixed node on the 6 mm tubercle arc to a free
// dorsum node, so the chain weighting pulls the dorsum towards the tubercle.
TEST(Muscle, FanTongueGenioglossusRunsFromTheTubercleToTheDorsum) {
  const Tongue tongue = make_tongue(1, TongueShape::kFan);
  EXPECT_NO_THROW(mesh::validate(tongue.mesh, "fan tongue"));
  ASSERT_EQ(tongue.mesh.num_tets(), 3600);
  EXPECT_EQ(tongue.spec.fixed_nodes.size(), 126u);
  const mesh::QualityReport q = mesh::quality(tongue.mesh);
  EXPECT_NEAR(q.total_volume_m3, 67.15e-6, 0.01e-6);  // measured; the box stand-in: 86.9 cm³
  EXPECT_GT(q.min_dihedral_deg.min, 15.0);
  FemSpec s = tongue.spec;
  s.material = tongue_material(MaterialLaw::kCorotational);
  s.fibre_weighting = FibreWeighting::kChain;
  const FemModel model = FemModel::build(tongue.mesh, s);  // chain weighting: throws on a branching muscle
  std::vector<char> fixed(tongue.mesh.num_nodes(), 0);
  for (int n : tongue.spec.fixed_nodes) fixed[n] = 1;
  const Eigen::Vector3d tubercle(0.05, 0.0, 0.0);
  auto radius_m = [&](int n) {
    const Eigen::Vector3d d = tongue.mesh.positions_m.col(n) - tubercle;
    return std::hypot(d.x(), d.z());
  };
  for (const auto& [name, lines] : {std::pair<const char*, int>{"genioglossus_posterior", 15}, {"genioglossus_anterior", 12}}) {
    const MuscleSpec& m = tongue.spec.muscles[model.muscle_index(name)];
    std::vector<int> degree(tongue.mesh.num_nodes(), 0);
    for (const auto& [i, j] : m.edges) ++degree[i], ++degree[j];
    int tubercle_ends = 0, dorsum_ends = 0;
    for (int n = 0; n < tongue.mesh.num_nodes(); ++n) {
      if (degree[n] != 1) continue;
      if (fixed[n] && std::abs(radius_m(n) - 0.006) < 1e-12) ++tubercle_ends;
      else if (!fixed[n] && radius_m(n) > 0.02) ++dorsum_ends;
      else ADD_FAILURE() << name << ": chain end " << n << " at r = " << radius_m(n);
    }
    EXPECT_EQ(tubercle_ends, lines) << name;  // 5 (posterior) or 4 (anterior) radial lines, 3 across
    EXPECT_EQ(dorsum_ends, tubercle_ends) << name;
  }
}

// Table 1 of the tongue paper, task A (posterior genioglossus, 2 N for 1.2 s) on the 3600-tet
// procedural tongue: WRP and LSD (h = 20 ms, once-linearised implicit Euler with the fibre Jacobian,
// i.e. also the paper's 20 ms stability claim) against the Yeoh reference (Newton to 1e-6 per step),
// errors at the 10 mid-sagittal nodes (paper eq. 4). With the spec's default (normalised) weighting
// the tongue moves 0.86 mm, so the paper's goal (WRP mean ≤ 1 mm, max ≤ 1.3 mm) would hold for any
// model that barely moves: the assertion is relative to the motion instead (measured: WRP mean 1.4 %,
// max 2.8 % of it). At the chain weighting's larger pull WRP departs further (README, Table 1).
TEST(Muscle, TongueTaskAMatchesTheHyperelasticReference) {
  const Tongue tongue = make_tongue(1);
  ASSERT_EQ(tongue.mesh.num_tets(), 3600);
  std::vector<Eigen::Matrix3Xd> end;
  for (MaterialLaw law : {MaterialLaw::kCorotational, MaterialLaw::kLinear, MaterialLaw::kYeoh}) {
    FemSpec s = tongue.spec;
    s.material = tongue_material(law);
    FemOptions o;
    o.newton_iterations = law == MaterialLaw::kYeoh ? 10 : 1;
    o.newton_tolerance = 1e-6;
    FemBody body = testing::make_body(tongue.mesh, s, o);
    body.set_activation(body.model().muscle_index(tongue.tasks[0].muscle), tongue.tasks[0].activation_N);
    for (int k = 0; k < 60; ++k) body.step(0.02);
    ASSERT_TRUE(body.positions_m().allFinite());
    end.push_back(body.positions_m());
  }
  const double moved = (end[2] - tongue.mesh.positions_m).colwise().norm().maxCoeff();
  double mean[2] = {0, 0}, max[2] = {0, 0};
  for (int m = 0; m < 2; ++m)
    for (int node : tongue.evaluation_nodes) {
      const double e = (end[m].col(node) - end[2].col(node)).norm();
      mean[m] += e / 10;
      max[m] = std::max(max[m], e);
    }
  std::printf("tongue task A: max displacement %.3f mm; WRP mean %.4f max %.4f mm; LSD mean %.4f max %.4f mm\n",
              1e3 * moved, 1e3 * mean[0], 1e3 * max[0], 1e3 * mean[1], 1e3 * max[1]);
  EXPECT_GT(moved, 3e-4);
  EXPECT_LE(mean[0], 0.03 * moved);
  EXPECT_LE(max[0], 0.05 * moved);
}

}  // namespace
}  // namespace tessera::tissue
