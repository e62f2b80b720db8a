// Mesh mass properties against closed-form solids, OBJ reading errors, and the jaw model's bodies.
#include "tessera/rigid/mass_properties.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include "tessera/common/error.hpp"
#include "tessera/rigid/jaw_model.hpp"

namespace tessera::rigid {
namespace {

// Box [0, a] × [0, b] × [0, c] as 12 outward triangles.
mesh::TriMesh box(double a, double b, double c) {
  mesh::TriMesh m;
  m.positions_m.resize(3, 8);
  for (int i = 0; i < 8; ++i) m.positions_m.col(i) = Eigen::Vector3d((i & 1) * a, ((i >> 1) & 1) * b, ((i >> 2) & 1) * c);
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  m.triangles.resize(3, 12);
  for (int t = 0; t < 12; ++t) m.triangles.col(t) = Eigen::Vector3i(f[t][0], f[t][1], f[t][2]);
  return m;
}

// Icosphere of radius r: icosahedron subdivided `levels` times, vertices pushed onto the sphere.
mesh::TriMesh icosphere(double r, int levels) {
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, p, 0}, {1, p, 0}, {-1, -p, 0}, {1, -p, 0}, {0, -1, p}, {0, 1, p},
                                    {0, -1, -p}, {0, 1, -p}, {p, 0, -1}, {p, 0, 1}, {-p, 0, -1}, {-p, 0, 1}};
  for (auto& x : v) x.normalize();
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                                    {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> g;
    for (const auto& t : f) {
      const int a = midpoint(t[0], t[1]), b = midpoint(t[1], t[2]), c = midpoint(t[2], t[0]);
      g.insert(g.end(), {{t[0], a, c}, {t[1], b, a}, {t[2], c, b}, {a, b, c}});
    }
    f = g;
  }
  mesh::TriMesh m;
  m.positions_m.resize(3, static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) m.positions_m.col(static_cast<Eigen::Index>(i)) = r * v[i];
  m.triangles.resize(3, static_cast<Eigen::Index>(f.size()));
  for (std::size_t i = 0; i < f.size(); ++i) m.triangles.col(static_cast<Eigen::Index>(i)) = f[i];
  return m;
}

TEST(MassProperties, CubeMatchesClosedForm) {
  const MassProperties p = mass_properties(box(0.1, 0.1, 0.1), 2.0);
  EXPECT_NEAR(p.volume_m3, 1e-3, 1e-15);
  EXPECT_LT((p.centroid_m - Eigen::Vector3d(0.05, 0.05, 0.05)).norm(), 1e-15);
  const double I = 2.0 * (0.01 + 0.01) / 12.0;  // m (a² + b²) / 12
  EXPECT_LT((p.inertia_kg_m2 - I * Eigen::Matrix3d::Identity()).norm(), 1e-12 * I);
}

TEST(MassProperties, RotatedOffCentreBoxMatchesClosedForm) {
  const double a = 0.03, b = 0.05, c = 0.11, m = 0.7;
  mesh::TriMesh s = box(a, b, c);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.2, -0.4, 0.15);
  for (int i = 0; i < s.num_vertices(); ++i) s.positions_m.col(i) = R * s.positions_m.col(i) + t;
  const MassProperties p = mass_properties(s, m);
  const Eigen::Vector3d I_body = Eigen::Vector3d(b * b + c * c, a * a + c * c, a * a + b * b) * (m / 12.0);
  EXPECT_NEAR(p.volume_m3, a * b * c, 1e-3 * 1e-3 * a * b * c);
  EXPECT_LT((p.centroid_m - (R * Eigen::Vector3d(a, b, c) / 2 + t)).norm(), 1e-12);
  const Eigen::Matrix3d I_exact = R * I_body.asDiagonal() * R.transpose();
  EXPECT_LT((p.inertia_kg_m2 - I_exact).norm(), 1e-3 * I_exact.norm());
  EXPECT_LT((p.principal_kg_m2 - Eigen::Vector3d(I_body.z(), I_body.y(), I_body.x())).norm(), 1e-3 * I_body.norm());
  EXPECT_NEAR(p.R_mesh_principal.determinant(), 1.0, 1e-12);
}

TEST(MassProperties, IcosphereConvergesToTheBall) {
  const double r = 0.05, m = 1.0;
  const MassProperties p = mass_properties(icosphere(r, 5), m);
  // The inscribed polyhedron (20 480 faces) lacks a thin cap under each face: relative deficit ≈ 5.4e-4.
  const double V = 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_NEAR(p.volume_m3 / V, 1.0, 1e-3);
  EXPECT_LT(p.volume_m3, V);
  EXPECT_LT(p.centroid_m.norm(), 1e-12);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(p.principal_kg_m2[k] / (0.4 * m * r * r), 1.0, 1e-3);
}

TEST(MassProperties, RejectsOpenOrInvertedSurfaces) {
  mesh::TriMesh s = box(0.1, 0.1, 0.1);
  mesh::TriMesh inverted = s;
  inverted.triangles.row(1).swap(inverted.triangles.row(2));
  EXPECT_THROW(mass_properties(inverted, 1.0, "inverted.obj"), Error);
  EXPECT_THROW(mass_properties(s, -1.0), Error);
  s.triangles(0, 3) = 42;
  EXPECT_THROW(mass_properties(s, 1.0), Error);
}

TEST(ReadObj, ReportsTheBadLine) {
  const std::string path = ::testing::TempDir() + "bad_jaw.obj";
  std::ofstream(path) << "# test\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";
  try {
    read_obj(path, 1.0);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().line, 5);
    EXPECT_EQ(e.context().file, path);
  }
  EXPECT_THROW(read_obj(::testing::TempDir() + "missing.obj", 1.0), Error);
}

TEST(JawModel, BodiesMusclesAndMassProperties) {
  const JawModel m = load_default_jaw_model();
  EXPECT_EQ(m.muscles.size(), 45u);
  EXPECT_EQ(m.hinges.size(), 1u);
  const std::map<std::string, double> mass = {{"mandible", 0.200}, {"hyoid", 0.010}, {"thyroid", 0.024}, {"cricoid", 0.023}};
  for (const auto& [name, kg] : mass) EXPECT_DOUBLE_EQ(m.bodies[m.body(name)].mass_kg, kg) << name;
  EXPECT_TRUE(m.bodies[m.body("skull")].fixed);
  EXPECT_TRUE(m.bodies[m.body("sternum")].fixed);
  // Mandible principal moments: positive, triangle inequality, and within a factor 1.5 of the ADAMS jaw
  // model's diag(92, 182, 125) kg·mm² (spec §2), compared sorted.
  const Eigen::Vector3d I = m.bodies[m.body("mandible")].principal_inertia_kg_m2;
  const Eigen::Vector3d ref = Eigen::Vector3d(92, 125, 182) * 1e-6;
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(I[k], 0.0);
    EXPECT_LT(I[k], I[(k + 1) % 3] + I[(k + 2) % 3]);
    EXPECT_GT(I[k] / ref[k], 1.0 / 1.5) << k;
    EXPECT_LT(I[k] / ref[k], 1.5) << k;
  }
  // Mirror symmetry: the mandible's centroid lies in the mid-sagittal plane.
  EXPECT_LT(std::fabs(m.mass_properties[m.body("mandible")].centroid_m.x()), 1e-12);
  // Length calibration (spec §5.3): l_opt = reference length, l_max = ratio · l_opt; the jaw-closer
  // lengths are near the open-source model's (AT 75.5, MT 65.8, PT 77.1, SM 51.5, DM 29.1, MP 40.5,
  // SLP 27.7, ILP 31.5 mm), within 10 %.
  const std::map<std::string, double> l_ref = {{"r_AT", 75.5}, {"r_MT", 65.8}, {"r_PT", 77.1}, {"r_SM", 51.5},
                                               {"r_DM", 29.1}, {"r_MP", 40.5}, {"r_SLP", 27.7}, {"r_ILP", 31.5}};
  for (const auto& [name, mm] : l_ref) {
    const MuscleElement& e = m.muscles[m.muscle(name)];
    EXPECT_NEAR(e.params.optimal_length_m * 1e3 / mm, 1.0, 0.10) << name;
  }
  const MuscleElement& at = m.muscles[m.muscle("l_AT")];
  EXPECT_NEAR(at.params.max_length_m / at.params.optimal_length_m, 1.270, 1e-12);
  EXPECT_DOUBLE_EQ(at.params.max_force_N, 158.0);
  // Groups: closers are 6 pairs, openers 4 pairs, bilateral pair names resolve to both sides.
  auto group = [&](const std::string& g) {
    for (const muscle::Group& x : m.groups)
      if (x.name == g) return x.members.size();
    return std::size_t{0};
  };
  EXPECT_EQ(group("closers"), 12u);
  EXPECT_EQ(group("openers"), 8u);
  EXPECT_EQ(group("hyoid_depressors"), 8u);
  EXPECT_EQ(group("AT"), 2u);
}

TEST(JawModel, BadFilesNameTheEntry) {
  const std::string dir = ::testing::TempDir();
  std::ifstream src(jaw_data_dir() / "jaw_muscles.yaml");
  std::string text((std::istreambuf_iterator<char>(src)), std::istreambuf_iterator<char>());
  const std::string bad = dir + "jaw_muscles_bad.yaml";
  const std::size_t at = text.find("max_force_N: 158.0");
  ASSERT_NE(at, std::string::npos);
  std::ofstream(bad) << text.substr(0, at) << "max_force_N: -3" << text.substr(at + 18);
  try {
    load_jaw_model(jaw_data_dir() / "jaw.urdf", bad);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "muscles.AT.max_force_N");
    EXPECT_GT(e.context().line, 0);
  }
  EXPECT_THROW(load_jaw_model(dir + "nothing.urdf", jaw_data_dir() / "jaw_muscles.yaml"), Error);
  // A length limit needs a tendon (its stiffness is the tendon's): ILP has r_t = 0.
  const std::string closers = "muscles: \"AT MT PT SM DM MP\"";
  const std::size_t lim = text.find(closers);
  ASSERT_NE(lim, std::string::npos);
  std::ofstream(bad) << text.substr(0, lim) << "muscles: \"AT ILP\"" << text.substr(lim + closers.size());
  try {
    load_jaw_model(jaw_data_dir() / "jaw.urdf", bad);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "muscle_length_limits.muscles");
    EXPECT_NE(e.message().find("ILP"), std::string::npos);
  }
}

TEST(JawModel, CloserLengthLimitsAreTendonStiffStrandsSlackUpToLmax) {
  // One tension-only strand per closer and side, rest length l_max, stiffness F_max / (0.033 r_t l_opt).
  const JawModel m = load_default_jaw_model();
  int count = 0;
  for (const Strand& st : m.strands) {
    if (st.name.size() < 6 || st.name.compare(st.name.size() - 6, 6, "_limit") != 0) continue;
    ++count;
    const MuscleElement& e = m.muscles[m.muscle(st.name.substr(0, st.name.size() - 6))];
    EXPECT_TRUE(st.tension_only) << st.name;
    EXPECT_DOUBLE_EQ(st.rest_length_m, e.params.max_length_m) << st.name;
    EXPECT_NEAR(st.stiffness_N_per_m, e.params.max_force_N / (0.033 * e.params.tendon_ratio * e.params.optimal_length_m),
                1e-9 * st.stiffness_N_per_m)
        << st.name;
  }
  EXPECT_EQ(count, 12);
  // r_AT: 158 N / (0.033 · 0.5 · 73.2 mm) ≈ 131 kN/m.
  const Strand& at = *std::find_if(m.strands.begin(), m.strands.end(), [](const Strand& s) { return s.name == "r_AT_limit"; });
  EXPECT_NEAR(at.stiffness_N_per_m, 1.31e5, 0.01e5);
}

}  // namespace
}  // namespace tessera::rigid
