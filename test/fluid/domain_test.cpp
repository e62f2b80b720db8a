// Voxelisation of closed surfaces, wall pressure forces, slices and moving walls.
#include <gtest/gtest.h>

#include <cmath>

#include "fluid_cases.hpp"
#include "tessera/mesh/generate.hpp"
#include "tessera/mesh/io.hpp"
#include "tessera/mesh/surface.hpp"

namespace tessera::fluid {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Latitude–longitude sphere, outward counter-clockwise triangles.
mesh::TriMesh sphere(const Eigen::Vector3d& c, double r, int rings, int sectors) {
  mesh::TriMesh s;
  s.positions_m.resize(3, 2 + (rings - 1) * sectors);
  s.positions_m.col(0) = c + Eigen::Vector3d(0, 0, r);
  s.positions_m.col(1) = c - Eigen::Vector3d(0, 0, r);
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < sectors; ++j) {
      const double th = kPi * i / rings, ph = 2 * kPi * j / sectors;
      s.positions_m.col(2 + (i - 1) * sectors + j) = c + r * Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    }
  std::vector<Eigen::Vector3i> t;
  auto v = [&](int i, int j) { return 2 + (i - 1) * sectors + (j % sectors); };
  for (int j = 0; j < sectors; ++j) {
    t.emplace_back(0, v(1, j), v(1, j + 1));
    t.emplace_back(1, v(rings - 1, j + 1), v(rings - 1, j));
    for (int i = 1; i + 1 < rings; ++i) {
      t.emplace_back(v(i, j), v(i + 1, j), v(i + 1, j + 1));
      t.emplace_back(v(i, j), v(i + 1, j + 1), v(i, j + 1));
    }
  }
  s.triangles.resize(3, static_cast<int>(t.size()));
  for (size_t k = 0; k < t.size(); ++k) s.triangles.col(static_cast<int>(k)) = t[k];
  return s;
}

TEST(Voxelize, SphereSurfaceMatchesImplicitSphere) {
  const Eigen::Vector3d c(0.0101, 0.0099, 0.0100);
  const double r = 0.008;
  const Grid g = grid_around(c - Eigen::Vector3d::Constant(r), c + Eigen::Vector3d::Constant(r), 5e-4, 1);
  const mesh::TriMesh s = sphere(c, r, 64, 128);
  const double v_poly = mesh::enclosed_volume_m3(s);
  const CellMask a = voxelize_surface(g, s);
  const CellMask b = voxelize_implicit(g, [&](const Eigen::Vector3d& x) { return (x - c).norm() < r; });
  long na = 0, differ = 0;
  for (size_t n = 0; n < a.size(); ++n) na += a[n], differ += a[n] != b[n];
  const double v_vox = na * std::pow(g.spacing_m, 3);
  EXPECT_NEAR(v_vox / v_poly, 1.0, 0.01);
  EXPECT_LT(differ, 0.01 * na);  // only cells whose centre lies between polygon and sphere
}

TEST(Voxelize, BoxMeshSurfaceGivesExactCellBlock) {
  // Box [2h, 8h]×[1h, 5h]×[3h, 6h] from a tet mesh whose nodes sit on cell faces.
  const double h = 1e-3;
  const mesh::TetMesh box = mesh::make_box({2 * h, 1 * h, 3 * h}, {6 * h, 4 * h, 3 * h}, 3, 2, 3);
  const mesh::Surface surf = mesh::extract_surface(box);
  Grid g;
  g.cells = {10, 7, 9};
  g.spacing_m = h;
  const CellMask mask = voxelize_surface(g, surf.mesh);
  for (int k = 0; k < g.nz(); ++k)
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) {
        const bool inside = i >= 2 && i < 8 && j >= 1 && j < 5 && k >= 3 && k < 6;
        ASSERT_EQ(mask[g.dense_index(i, j, k)], inside ? 1 : 0) << i << " " << j << " " << k;
      }
}

TEST(Voxelize, BadSurfaceThrowsWithElement) {
  Grid g;
  g.cells = {4, 4, 4};
  mesh::TriMesh s = sphere({0.002, 0.002, 0.002}, 0.001, 6, 8);
  s.triangles(1, 5) = 999;
  try {
    voxelize_surface(g, s);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.context().field, "triangles");
    EXPECT_EQ(e.context().element, 5);
  }
}

// Cavity pressure on a closed sphere: the +x half carries P π R², and the net force is the weight
// of the enclosed fluid, ρ g V (hydrostatic pressure, ∮ p n dA = ∫ ∇p dV).
TEST(WallForces, UniformPressureOnSphere) {
  const Eigen::Vector3d c(0.01, 0.01, 0.01);
  const double r = 0.008, P = 6000.0;
  StableFluidsModel m;
  m.grid = grid_around(c - Eigen::Vector3d::Constant(r), c + Eigen::Vector3d::Constant(r), 1e-3, 1);
  m.initial_cavity_pressure_Pa = P;
  m.initial_commands = {0, 0, 0};
  const mesh::TriMesh s = sphere(c, r, 32, 64);
  StableFluids f(m, voxelize_surface(m.grid, s));
  f.set_wall(s);
  const Eigen::Matrix3Xd F = f.wall_forces_N(s);
  const Eigen::Vector3d net = F.rowwise().sum();
  const double weight = m.density_kg_m3 * 9.81 * mesh::enclosed_volume_m3(s);
  EXPECT_NEAR(net.z() / -weight, 1.0, 0.05);
  EXPECT_LT(std::hypot(net.x(), net.y()), 0.01 * weight);
  double fx = 0.0;
  for (int v = 0; v < F.cols(); ++v)
    if (s.positions_m(0, v) > c.x() + 1e-9) fx += F(0, v);
  EXPECT_NEAR(fx / (P * kPi * r * r), 1.0, 0.02);
  // Outward: every node is pushed away from the centre.
  for (int v = 0; v < F.cols(); ++v) EXPECT_GT(F.col(v).dot(s.positions_m.col(v) - c), 0.0);
}

TEST(Slice, ImageHasGridShapeAndMarksFluid) {
  StableFluidsModel m = testing::no_ports(StableFluidsModel{});
  m.grid.cells = {6, 5, 4};
  StableFluids f(m, testing::framed(m.grid));
  f.set_velocity([](const Eigen::Vector3d&) -> Eigen::Vector3d { return {0.3, 0.4, 0.0}; });
  const SliceImage img = f.slice(SliceField::kSpeed, 2, 1);
  EXPECT_EQ(img.width, 6);
  EXPECT_EQ(img.height, 5);
  EXPECT_EQ(img.fluid[0], 0);
  EXPECT_EQ(img.fluid[2 * 6 + 2], 1);
  // Interior cell away from the walls: both faces carry the set velocity → speed 0.5.
  EXPECT_NEAR(img.values[2 * 6 + 2], 0.5, 1e-6);
  EXPECT_THROW(f.slice(SliceField::kSpeed, 2, 4), Error);
}

// A wall translating at V with the fluid inside (moving boundary): after it pushes through the
// walls, the enclosed fluid moves rigidly with it, u ≈ V in the interior.
TEST(MovingWall, FluidInsideTranslatingWallFollowsIt) {
  const Eigen::Vector3d c(0.01, 0.01, 0.01);
  StableFluidsModel m = testing::accurate(StableFluidsModel{});
  m.grid = grid_around(c - Eigen::Vector3d::Constant(0.008), c + Eigen::Vector3d::Constant(0.008), 1e-3, 1);
  m.initial_commands = {0, 0, 0};
  m.viscosity_Pa_s = 0.2;  // diffusion time r²/ν ≈ 0.3 s
  const mesh::TriMesh s = sphere(c, 0.007, 24, 48);
  StableFluids f(m, voxelize_surface(m.grid, s));
  const Eigen::Vector3d V(0.0, 0.01, 0.0);
  Eigen::Matrix3Xd vel(3, s.num_vertices());
  vel.colwise() = V;
  f.set_wall(s.positions_m, s.triangles, vel);
  for (int k = 0; k < 40; ++k) f.step(0.05);
  EXPECT_NEAR(f.velocity_m_s(c).y(), V.y(), 0.02 * V.y());
  EXPECT_NEAR(f.velocity_m_s(c).x(), 0.0, 0.02 * V.y());
}

}  // namespace
}  // namespace tessera::fluid

namespace tessera::fluid {
namespace {

// The shipped uterus: the cavity surface of the wall mesh (open through its cervical canal: the inner
// surface, 552 triangles, and a 22-triangle cap over the 24 rim nodes of the external os), voxelised
// at 1.5 mm, holds the enclosed volume within the voxel error, and the cavity fills under the pump
// with the outflow shut.
TEST(UterusCavity, ShippedMeshVoxelisesAndFills) {
  const mesh::TetMesh wall = mesh::read_tet_mesh(std::string(TESSERA_DATA_DIR) + "/meshes/uterus_cavity.msh");
  const CavitySurface cav = cavity_surface(wall);
  EXPECT_EQ(cav.mesh.num_triangles(), 552 + 22);
  const double v_surface = mesh::enclosed_volume_m3(cav.mesh);  // outward from the cavity: positive
  ASSERT_GT(v_surface, 0.0);
  Eigen::Vector3d lo = cav.mesh.positions_m.rowwise().minCoeff(), hi = cav.mesh.positions_m.rowwise().maxCoeff();
  StableFluidsModel m;
  m.grid = grid_around(lo, hi, 1.5e-3, 1);
  m.initial_commands = {1.0, 0.0, 13332.0};
  Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();  // scope in the canal, jet along +z
  tip.translation() = Eigen::Vector3d(0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), lo.z() + 0.015);
  m.initial_T_world_tip = tip;
  const CellMask mask = voxelize_surface(m.grid, cav.mesh);
  long fluid = 0;
  for (auto c : mask) fluid += c;
  EXPECT_NEAR(fluid * std::pow(m.grid.spacing_m, 3) / v_surface, 1.0, 0.05);
  StableFluids f(m, mask);
  f.set_wall(cav.mesh);
  FluidStepReport r;
  for (int s = 0; s < 10; ++s) r = f.step(0.03);
  EXPECT_GT(r.max_speed_m_s, 0.0);
  EXPECT_GT(f.hydraulics().cavity_pressure_Pa, 0.0);
  const Eigen::Matrix3Xd F = f.wall_forces_N(cav.mesh);
  // Net force of a uniform pressure on a closed surface vanishes; the dynamic part is small against P A.
  double pa = 0.0;
  for (int t = 0; t < cav.mesh.num_triangles(); ++t) {
    const auto& T = cav.mesh.triangles.col(t);
    pa += 0.5 * (cav.mesh.positions_m.col(T[1]) - cav.mesh.positions_m.col(T[0]))
                    .cross(cav.mesh.positions_m.col(T[2]) - cav.mesh.positions_m.col(T[0]))
                    .norm();
  }
  pa *= f.hydraulics().cavity_pressure_Pa;
  EXPECT_LT(F.rowwise().sum().norm(), 0.05 * pa);
}

TEST(UterusCavity, SolidBlockHasNoCavity) {
  EXPECT_THROW(cavity_surface(mesh::make_box({0, 0, 0}, {0.01, 0.01, 0.01}, 2, 2, 2)), Error);
}

}  // namespace
}  // namespace tessera::fluid
