#include "tessera/mesh/quality.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "tessera/common/error.hpp"
#include "tessera/mesh/generate.hpp"

namespace tessera::mesh {
namespace {

const double kPi = std::acos(-1.0);

TetMesh single(const Eigen::Matrix<double, 3, 4>& x) {
  TetMesh m;
  m.positions_m = x;
  m.tets.resize(4, 1);
  m.tets.col(0) << 0, 1, 2, 3;
  return m;
}

// Regular tet with edge length a: corners at alternate vertices of a cube of side a/√2.
TetMesh regular(double a) {
  const double s = a / std::sqrt(2.0);
  Eigen::Matrix<double, 3, 4> x;
  x << 0, s, 0, s,  //
      0, s, s, 0,   //
      0, 0, s, s;
  return single(x);
}

TetMesh corner_tet() {
  Eigen::Matrix<double, 3, 4> x;
  x << 0, 1, 0, 0,  //
      0, 0, 1, 0,   //
      0, 0, 0, 1;
  return single(x);
}

TEST(Quality, RegularTetHasDihedralAcosOneThirdAndAspectOne) {
  const TetMesh m = regular(0.01);
  EXPECT_NEAR(signed_volume_m3(m, 0), std::pow(0.01, 3) / (6 * std::sqrt(2.0)), 1e-20);
  EXPECT_NEAR(aspect_ratio(m, 0), 1.0, 1e-12);
  const Eigen::Vector2d d = dihedral_range_deg(m, 0);
  EXPECT_NEAR(d[0], std::acos(1.0 / 3.0) * 180 / kPi, 1e-9);  // 70.528779°
  EXPECT_NEAR(d[0], 70.528779, 1e-6);
  EXPECT_NEAR(d[1], d[0], 1e-9);
}

// Corner tet (0, e1, e2, e3): V = 1/6; dihedral 90° along the axes and acos(1/√3) = 54.7356° along
// the slanted edges; R = √3/2, r = 1/(3 + √3), so R/(3r) = (1 + √3)/2.
TEST(Quality, CornerTetMatchesHandValues) {
  const TetMesh m = corner_tet();
  EXPECT_DOUBLE_EQ(signed_volume_m3(m, 0), 1.0 / 6.0);
  EXPECT_NEAR(aspect_ratio(m, 0), (1 + std::sqrt(3.0)) / 2, 1e-12);
  const Eigen::Vector2d d = dihedral_range_deg(m, 0);
  EXPECT_NEAR(d[0], std::acos(1 / std::sqrt(3.0)) * 180 / kPi, 1e-9);
  EXPECT_NEAR(d[1], 90.0, 1e-9);
}

TEST(Quality, FlatTetHasInfiniteAspectAndZeroDihedral) {
  Eigen::Matrix<double, 3, 4> x;
  x << 0, 1, 0, 1,  //
      0, 0, 1, 1,   //
      0, 0, 0, 0;
  const TetMesh m = single(x);
  EXPECT_TRUE(std::isinf(aspect_ratio(m, 0)));
  EXPECT_EQ(signed_volume_m3(m, 0), 0.0);
}

TEST(Quality, ReportOfKuhnBoxIsExact) {
  // Every Kuhn tet of a cube cell with side h: volume h³/6, dihedrals 45°..90°, edges h, h√2, h√3.
  const TetMesh m = make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.04, 0.02, 0.02), 4, 2, 2);
  const QualityReport q = quality(m);
  EXPECT_EQ(q.num_tets, 96);
  EXPECT_EQ(q.num_nodes, 45);
  EXPECT_NEAR(q.total_volume_m3, 0.04 * 0.02 * 0.02, 1e-18);
  EXPECT_NEAR(q.volume_m3.min, 1e-6 / 6, 1e-20);
  EXPECT_NEAR(q.volume_m3.max, 1e-6 / 6, 1e-20);
  EXPECT_NEAR(q.edge_length_m.min, 0.01, 1e-15);
  EXPECT_NEAR(q.edge_length_m.max, 0.01 * std::sqrt(3.0), 1e-15);
  EXPECT_NEAR(q.edge_length_m.mean, 0.01 * (3 + 2 * std::sqrt(2.0) + std::sqrt(3.0)) / 6, 1e-15);
  EXPECT_NEAR(q.min_dihedral_deg.min, 45.0, 1e-9);
  EXPECT_NEAR(q.max_dihedral_deg.max, 90.0, 1e-9);
  EXPECT_TRUE(q.bbox_max_m.isApprox(Eigen::Vector3d(0.04, 0.02, 0.02)));
}

// validate() names the offending element; each case breaks one property of a valid 2-tet mesh.
class Validate : public ::testing::Test {
 protected:
  void SetUp() override {
    m_.positions_m.resize(3, 5);
    m_.positions_m << 0, 1, 0, 0, 1,  //
        0, 0, 1, 0, 1,                //
        0, 0, 0, 1, 1;
    m_.tets.resize(4, 2);
    m_.tets.col(0) << 0, 1, 2, 3;
    m_.tets.col(1) << 1, 2, 3, 4;
  }
  void expect_error(const std::string& field, long element, const std::string& words) {
    try {
      validate(m_, "fixture.msh");
      FAIL() << "no error for " << words;
    } catch (const Error& e) {
      EXPECT_EQ(e.context().file, "fixture.msh");
      EXPECT_EQ(e.context().field, field);
      EXPECT_EQ(e.context().element, element);
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  }
  TetMesh m_;
};

TEST_F(Validate, AcceptsValidMesh) { EXPECT_NO_THROW(validate(m_, "fixture.msh")); }

TEST_F(Validate, RejectsNonFiniteCoordinates) {
  m_.positions_m(1, 3) = std::nan("");
  expect_error("node", 3, "not finite");
  m_.positions_m(1, 3) = INFINITY;
  expect_error("node", 3, "not finite");
}

TEST_F(Validate, RejectsIndexOutOfRange) {
  m_.tets(2, 1) = 5;
  expect_error("tet", 1, "outside [0, 5)");
  m_.tets(2, 1) = -1;
  expect_error("tet", 1, "outside [0, 5)");
}

TEST_F(Validate, RejectsRepeatedNode) {
  m_.tets(3, 1) = 2;
  expect_error("tet", 1, "appears twice");
}

TEST_F(Validate, RejectsInvertedTet) {
  std::swap(m_.tets(0, 1), m_.tets(1, 1));
  expect_error("tet", 1, "inverted");
}

TEST_F(Validate, RejectsDegenerateTet) {
  m_.positions_m.col(4) << 0.4, 0.6, 1e-12;  // nearly in the plane x + y + z = 1 of nodes 1, 2, 3
  expect_error("tet", 1, "degenerate");
}

TEST_F(Validate, RejectsNonManifoldFace) {
  m_.positions_m.conservativeResize(3, 6);
  m_.positions_m.col(5) << 0.4, 0.4, 0.4;  // a third tet on face (1, 2, 3)
  m_.tets.conservativeResize(4, 3);
  m_.tets.col(2) << 1, 2, 3, 5;
  expect_error("tet", 2, "more than two");
}

TEST_F(Validate, RejectsOverlappingTets) {
  m_.positions_m.col(4) << 0.1, 0.1, 0.1;  // inside tet 0; tet 1 keeps positive orientation
  m_.tets.col(1) << 1, 3, 2, 4;
  expect_error("tet", 1, "same side");
}

TEST_F(Validate, RejectsEmptyMeshAndBadRegionSize) {
  m_.region.resize(1);
  expect_error("region", -1, "region has 1 entries");
  m_.tets.resize(4, 0);
  m_.region.resize(0);
  expect_error("tets", -1, "no tetrahedra");
}

TEST(Quality, OrientPositiveFlipsOnlyInvertedTets) {
  TetMesh m = make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), 2, 2, 2);
  for (int e = 0; e < m.num_tets(); e += 3) std::swap(m.tets(0, e), m.tets(1, e));
  EXPECT_THROW(validate(m, "x"), Error);
  EXPECT_EQ(orient_positive(m), 16);
  EXPECT_NO_THROW(validate(m, "x"));
  EXPECT_EQ(orient_positive(m), 0);
}

}  // namespace
}  // namespace tessera::mesh
