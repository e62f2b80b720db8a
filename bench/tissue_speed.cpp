// Per-step cost of the stiffness-warped (corotational) implicit Euler step on one core, per solver
// and mesh size: the demo block (~1.5k tets, goal 500–1000 Hz), the tongue-sized body (3.6k tets,
// goal <= 10 ms), 5k, 12k (quick) and 24k, 53k, 98k tets (full: cells 20, 26 and 32). Usage: bench_tissue_speed [--quick] [--csv out.csv] [--cells N] [--solver NAME] [--tolerance TOL] [--five]
// (--five: 5 tets per hexahedron instead of 6)
#include <omp.h>

#include <cstring>

#include "harness/sweep.hpp"
#include "tessera/mesh/generate.hpp"
#include "tessera/tissue/fem_body.hpp"
#include "tessera/tissue/tongue.hpp"

using namespace tessera;

int main(int argc, char** argv) {
  bool quick = false;
  std::string csv = "tissue_speed.csv", cells_only, solver_only;
  double tolerance = 1e-6;
  mesh::HexSplit split = mesh::HexSplit::kSix;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
    if (!std::strcmp(argv[i], "--cells") && i + 1 < argc) cells_only = argv[++i];
    if (!std::strcmp(argv[i], "--solver") && i + 1 < argc) solver_only = argv[++i];
    if (!std::strcmp(argv[i], "--tolerance") && i + 1 < argc) tolerance = std::atof(argv[++i]);
    if (!std::strcmp(argv[i], "--five")) split = mesh::HexSplit::kFive;
  }
  omp_set_num_threads(1);
  // Meshes: block 0.04 × 0.04 × 0.02 m with n × n × n/2 cells, 6 tets per cell.
  // "tongue": the 3600-tet procedural tongue (tongue.hpp), task A, h = 10 ms (paper: 100 ms per step).
  std::vector<std::string> sizes = {"8", "tongue", "12", "16"};
  if (!quick) sizes = {"8", "tongue", "12", "16", "20", "26", "32"};
  std::vector<std::string> solvers = solve::solver_names();
  if (!cells_only.empty()) sizes = {cells_only};
  if (!solver_only.empty()) solvers = {solver_only};
  bench::Sweep sweep("tissue_speed", {{"cells", sizes}, {"solver", solvers}}, "-");
  sweep.run([&](const bench::Config& c) {
    tissue::FemOptions o;
    o.solver.kind = solve::solver_kind(c.at("solver"));
    o.solver.tolerance = tolerance;
    if (c.at("cells") == "tongue") {
      const tissue::Tongue tongue = tissue::make_tongue(1);
      tissue::FemSpec s = tongue.spec;
      s.material = tissue::tongue_material(tissue::MaterialLaw::kCorotational);
      tissue::FemBody body(tissue::FemModel::build(tongue.mesh, s), o);
      body.set_activation(body.model().muscle_index(tongue.tasks[0].muscle), tongue.tasks[0].activation_N);
      int iters = 0;
      body.step(0.01);
      const bench::Timing t = bench::time_ms([&] { iters += body.step(0.01).iterations; }, 20);
      bench::PointResult r;
      r.cost_ms = t.cpu_ms;
      r.extra["wall_ms"] = t.wall_ms;
      r.extra["tets"] = tongue.mesh.num_tets();
      r.extra["dofs"] = static_cast<double>(body.model().reduced.free_dofs.size());
      r.extra["iterations"] = iters / 20.0;
      r.extra["rate_Hz"] = 1000.0 / t.cpu_ms;
      return r;
    }
    const int n = std::stoi(c.at("cells"));
    const mesh::TetMesh box = mesh::make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.04, 0.04, 0.02), n, n, n / 2, split);
    tissue::FemSpec s;
    s.material.law = tissue::MaterialLaw::kCorotational;
    s.material.young_modulus_Pa = 5e3;
    s.material.poisson_ratio = 0.45;
    s.rayleigh_alpha_1_s = 1.0;
    s.rayleigh_beta_s = 0.01;
    s.gravity_m_s2 = Eigen::Vector3d(0, 0, -9.81);
    for (int i = 0; i < box.num_nodes(); ++i)
      if (box.positions_m(2, i) < 1e-9) s.fixed_nodes.push_back(i);
    tissue::FemBody body(tissue::FemModel::build(box, s), o);
    Eigen::Matrix3Xd f = Eigen::Matrix3Xd::Zero(3, box.num_nodes());
    f(2, box.num_nodes() - 1 - n / 2) = -0.05;  // a probe pushing on the top face
    body.set_external_forces(f);
    const double dt = 0.002;
    int iters = 0, steps = 0;
    const int nsteps = n >= 20 ? 10 : 50;
    body.step(dt);
    const bench::Timing t = bench::time_ms([&] { iters += body.step(dt).iterations; ++steps; }, nsteps);
    const double ms = t.cpu_ms;
    bench::PointResult r;
    r.cost_ms = ms;
    r.extra["wall_ms"] = t.wall_ms;
    r.extra["tets"] = box.num_tets();
    r.extra["dofs"] = 3.0 * (box.num_nodes() - s.fixed_nodes.size());
    r.extra["iterations"] = static_cast<double>(iters) / steps;
    r.extra["rate_Hz"] = 1000.0 / ms;
    return r;
  });
  sweep.write_csv(csv);
  return 0;
}
