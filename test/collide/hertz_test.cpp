// Hertz contact: a rigid sphere pressed into an elastic block through the node-penalty contact and its
// implicit linearisation (DeformableBody::set_external_stiffness).
//
// Reference (Johnson, Contact Mechanics, 1985, eq. 4.23): F = 4/3 E* √R d^{3/2}, E* = E/(1 − ν²), for a
// rigid sphere of radius R indenting an elastic half-space by d (contact radius a = √(R d)).
//
// Model: a quarter of a 20 × 20 × 20 mm block (symmetry planes x = 0 and y = 0 hold their normal
// component, bottom glued), linear elasticity (small strain, as Hertz), 4-node tets on a tensor grid
// that is uniform over the contact (fine_cells cells over 0.8 mm ≈ 1.6 a at the deepest press) and
// grows geometrically over 10 cells to the block's edge. The static solve is backward Euler with h = 1e3 s: its
// matrix M + h²(K + K_c) is then K + K_c to 1e-12, so each step is a Newton step of the static
// contact problem with the penalty re-linearised (no inertia, no damping). The indentation d is the
// displacement of the node under the sphere's apex (the approach of the sphere to the glued base,
// minus the penalty's own penetration); the force is 4 × the quarter's contact force.
//
// Mesh convergence (measured with this code, F_FEM / F_Hertz at d = 0.02 / 0.05 mm, R = 5 mm, ν = 0.3,
// penalty 100 E × spacing per node, penetration < 0.3 % of d):
//   fine_cells  4 (0.20 mm): 1.147 / 1.118     fine_cells  6 (0.13 mm): 1.102 / 1.084
//   fine_cells  8 (0.10 mm): 1.074 / 1.077     fine_cells 10 (0.08 mm): 1.061 / 1.074  (6.6 s CPU)
// The test runs fine_cells 8 (about 3 s CPU). What stays above 1 is the finite block (a 10 mm block
// gave 1.099 at d = 0.05 mm with fine_cells 10, the 20 mm one 1.074) and the stiffness of 4-node tets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "tessera/collide/penalty_contact.hpp"
#include "tessera/mesh/generate.hpp"
#include "tessera/tissue/fem_body.hpp"

namespace tessera::collide {
namespace {

// Grid coordinates on [0, length]: n_fine uniform cells over [0, fine_length], then n_coarse cells
// growing by a common ratio (found by bisection) to reach `length`.
std::vector<double> graded_axis(int n_fine, double fine_length, int n_coarse, double length) {
  std::vector<double> x;
  const double s = fine_length / n_fine;
  for (int i = 0; i <= n_fine; ++i) x.push_back(i * s);
  double lo = 1.0, hi = 4.0;
  for (int it = 0; it < 100; ++it) {
    const double r = 0.5 * (lo + hi);
    double sum = 0.0, c = s;
    for (int i = 0; i < n_coarse; ++i) sum += (c *= r);
    (fine_length + sum > length ? hi : lo) = r;
  }
  double c = s;
  for (int i = 0; i < n_coarse; ++i) x.push_back(x.back() + (c *= lo));
  x.back() = length;
  return x;
}

struct HertzRun {
  std::vector<double> indentation_m, force_N, max_penetration_m;
};

HertzRun press(int fine_cells, const std::vector<double>& sphere_travel_m) {
  const double L = 0.02, R = 0.005, E = 1e4, nu = 0.3;
  const std::vector<double> xy = graded_axis(fine_cells, 0.8e-3, 10, L);
  std::vector<double> z = graded_axis(fine_cells, 0.8e-3, 10, L);  // fine at the top: mirror
  for (double& v : z) v = L - v;
  std::reverse(z.begin(), z.end());
  const int n = static_cast<int>(xy.size()) - 1, nz = static_cast<int>(z.size()) - 1;
  mesh::TetMesh mesh = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), n, n, nz);
  tissue::FemSpec spec;
  spec.material.law = tissue::MaterialLaw::kLinear;
  spec.material.young_modulus_Pa = E;
  spec.material.poisson_ratio = nu;
  spec.min_quality = 1e-4;  // the tensor grid has needle cells where a fine column meets a coarse layer, far from the contact
  int apex = -1;
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const int id = i + (n + 1) * (j + (n + 1) * k);
        mesh.positions_m.col(id) = Eigen::Vector3d(xy[i], xy[j], z[k]);
        if (k == 0) spec.fixed_nodes.push_back(id);
        if (i == 0) spec.fixed_components.push_back({id, 0});
        if (j == 0) spec.fixed_components.push_back({id, 1});
        if (i == 0 && j == 0 && k == nz) apex = id;
      }
  tissue::FemOptions options;
  options.solver.kind = solve::SolverKind::kCgLagged;  // the matrix changes only with the contact set
  options.solver.tolerance = 1e-9;
  tissue::FemBody body(tissue::FemModel::build(mesh, spec), options);

  // Penalty ≫ the stiffness of the elements under the sphere (E · spacing): penetration ≪ d.
  const PenaltyContactModel contact{1e2 * E * (0.8e-3 / fine_cells), 0.0};
  const ToolModel sphere{"sphere", R, 0.0};
  ToolState tool;
  HertzRun out;
  ContactResult r;
  for (const double travel : sphere_travel_m) {
    tool.T_world_tool.translation() = Eigen::Vector3d(0.0, 0.0, L + R - travel);
    Eigen::Matrix3Xd x_prev = body.positions_m();
    for (int it = 0; it < 30; ++it) {
      compute_penalty_contact(contact, sphere, tool, body.positions_m(), Eigen::Matrix3Xd::Zero(3, body.positions_m().cols()),
                              body.surface_nodes(), &r);
      body.set_external_forces(r.node_force_N);
      body.set_external_stiffness(r.contact_nodes, r.node_stiffness_N_m, r.node_damping_N_s_m);
      body.step(1e3);
      const double change = (body.positions_m() - x_prev).cwiseAbs().maxCoeff();
      x_prev = body.positions_m();
      if (change < 1e-5 * travel) break;
    }
    compute_penalty_contact(contact, sphere, tool, body.positions_m(), Eigen::Matrix3Xd::Zero(3, body.positions_m().cols()),
                            body.surface_nodes(), &r);
    out.indentation_m.push_back(L - body.positions_m()(2, apex));
    out.force_N.push_back(4.0 * r.force_on_tool_world_N.z());
    out.max_penetration_m.push_back(r.max_penetration_m);
  }
  return out;
}

double hertz_force_N(double d_m) {
  const double E = 1e4, nu = 0.3, R = 0.005;
  return 4.0 / 3.0 * E / (1.0 - nu * nu) * std::sqrt(R) * std::pow(d_m, 1.5);
}

TEST(Hertz, SpherePressedIntoABlockFollowsHertzWithinTenPercent) {
  const HertzRun run = press(8, {0.02e-3, 0.05e-3});
  for (std::size_t i = 0; i < run.force_N.size(); ++i) {
    const double d = run.indentation_m[i];
    RecordProperty("ratio_" + std::to_string(i), std::to_string(run.force_N[i] / hertz_force_N(d)));
    std::printf("d = %.4g mm  F = %.4g N  Hertz %.4g N  ratio %.4f  max penetration %.3g mm\n", d * 1e3,
                run.force_N[i], hertz_force_N(d), run.force_N[i] / hertz_force_N(d), run.max_penetration_m[i] * 1e3);
    EXPECT_NEAR(run.force_N[i] / hertz_force_N(d), 1.0, 0.10) << "d = " << d;
    EXPECT_LT(run.max_penetration_m[i], 0.01 * d);  // the penalty behaves as the constraint
  }
  // F ∝ d^{3/2}: the measured exponent between the two presses.
  const double exponent = std::log(run.force_N[1] / run.force_N[0]) / std::log(run.indentation_m[1] / run.indentation_m[0]);
  EXPECT_NEAR(exponent, 1.5, 0.1);
}

}  // namespace
}  // namespace tessera::collide
