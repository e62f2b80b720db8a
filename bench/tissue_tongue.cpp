// The tongue paper's Table 1 (spec tongue-fem-stiffness-warping §5.1, §6) on the procedural 3600-tet
// tongue (tissue/tongue.hpp): for each task A–E, WRP (stiffness-warped) and LSD (linear) at the
// paper's h = 10 ms, once-linearised implicit Euler with the fibre Jacobian, against the Yeoh
// hyperelastic reference (backward Euler, Newton to 1e-8 per step, h = --ref-dt), errors at the 10
// mid-sagittal nodes at t = 1.2 s (paper eq. 4), and over all nodes. Knob: the fibre weighting
// (normalised: the tensions of a muscle's edges sum to its activation; chain: the tensions of its
// fibre chains do, so the muscle pulls with its activation — about 9x normalised on this tongue, whose
// fibres are 7–9 edges long; mean_mass: each edge carries about the activation, the spec's sensitivity
// option). The paper: WRP mean <= 1 mm, WRP 2-3x better than LSD. Each model's smallest element volume
// ratio J = det F at the end is printed beside its error: where J falls, the linear strain measure of
// WRP and LSD departs from the hyperelastic law whatever the rotation.
// Knob: the reference law (yeoh: the paper's C₁ = 1152, C₂ = 540 Pa; neo_hookean: the same small-strain
// E and ν without Yeoh's C₂ stiffening), which separates warping's error from the law's nonlinearity.
// Knob: the stand-in's shape (box, or fan: the reference mesh's topology, radial lines from the genial
// tubercle; tissue/tongue.hpp).
// Usage: bench_tissue_tongue [--shape box|fan] [--tasks ABCDE] [--weighting normalised|chain|mean_mass] [--reference yeoh|neo_hookean]
//                            [--ref-dt 0.005] [--wrp-newton 1] [--activation-scale 1] [--duration 1.2]
//                            [--poisson NU (all models; default the paper's 0.49)] [--csv out.csv]
#include <omp.h>

#include <cstring>

#include "harness/sweep.hpp"
#include "tessera/common/error.hpp"
#include "tessera/mesh/quality.hpp"
#include "tessera/tissue/fem_body.hpp"
#include "tessera/tissue/tongue.hpp"

using namespace tessera;
using namespace tessera::tissue;

int main(int argc, char** argv) {
  std::string tasks = "ABCDE", csv = "tissue_tongue.csv";
  std::vector<std::string> weightings = {"normalised", "chain"}, references = {"yeoh"};
  double ref_dt = 0.005;
  int wrp_newton = 1;
  double activation_scale = 1.0, duration_s = 1.2, poisson = 0.0;
  TongueShape shape = TongueShape::kBox;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--tasks") && i + 1 < argc) tasks = argv[++i];
    if (!std::strcmp(argv[i], "--shape") && i + 1 < argc) shape = std::strcmp(argv[++i], "fan") ? TongueShape::kBox : TongueShape::kFan;
    if (!std::strcmp(argv[i], "--weighting") && i + 1 < argc) weightings = {argv[++i]};
    if (!std::strcmp(argv[i], "--reference") && i + 1 < argc) references = {argv[++i]};
    if (!std::strcmp(argv[i], "--ref-dt") && i + 1 < argc) ref_dt = std::atof(argv[++i]);
    if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
    if (!std::strcmp(argv[i], "--wrp-newton") && i + 1 < argc) wrp_newton = std::atoi(argv[++i]);
    if (!std::strcmp(argv[i], "--activation-scale") && i + 1 < argc) activation_scale = std::atof(argv[++i]);
    if (!std::strcmp(argv[i], "--duration") && i + 1 < argc) duration_s = std::atof(argv[++i]);
    if (!std::strcmp(argv[i], "--poisson") && i + 1 < argc) poisson = std::atof(argv[++i]);
  }
  omp_set_num_threads(1);
  const Tongue tongue = make_tongue(1, shape);
  std::vector<std::string> task_names;
  for (char t : tasks) task_names.emplace_back(1, t);
  bench::Sweep sweep("tongue_table1", {{"reference", references}, {"weighting", weightings}, {"task", task_names}}, "m");
  sweep.run([&](const bench::Config& c) {
    const TongueTask* task = nullptr;
    for (const auto& t : tongue.tasks)
      if (t.name == c.at("task")) task = &t;
    bench::PointResult r;
    if (!task) {
      r.skip = true;
      return r;
    }
    // Runs one model for 1.2 s and returns its end positions and CPU ms per step.
    int last_inverted = 0;
    auto run = [&](MaterialLaw law, double dt, int newton, solve::SolverKind solver, double& ms) {
      FemSpec s = tongue.spec;
      s.material = tongue_material(law);
      if (poisson > 0.0) s.material.poisson_ratio = poisson;
      const std::string& w = c.at("weighting");
      s.fibre_weighting = w == "mean_mass" ? FibreWeighting::kMeanMass : w == "chain" ? FibreWeighting::kChain : FibreWeighting::kNormalised;
      FemOptions o;
      o.newton_iterations = newton;
      o.newton_tolerance = 1e-8;
      o.solver.kind = solver;
      FemBody body(FemModel::build(tongue.mesh, s), o);
      body.set_activation(body.model().muscle_index(task->muscle), activation_scale * task->activation_N);
      const int steps = static_cast<int>(std::lround(duration_s / dt));
      ms = bench::time_ms([&] { last_inverted = body.step(dt).inverted_elements; }, steps).cpu_ms;
      return body.positions_m();
    };
    double wrp_ms, lsd_ms, ref_ms;
    Eigen::Matrix3Xd wrp, lsd, ref;
    try {
      wrp = run(MaterialLaw::kCorotational, 0.01, wrp_newton, solve::SolverKind::kCgLagged, wrp_ms);
      r.extra["wrp_inverted_elements"] = last_inverted;
      lsd = run(MaterialLaw::kLinear, 0.01, 1, solve::SolverKind::kCgLagged, lsd_ms);
      const MaterialLaw ref_law = c.at("reference") == "neo_hookean" ? MaterialLaw::kNeoHookean : MaterialLaw::kYeoh;
      ref = run(ref_law, ref_dt, 20, solve::SolverKind::kCholmod, ref_ms);
      r.extra["ref_inverted_elements"] = last_inverted;
    } catch (const Error& e) {
      std::printf("task %s: %s\n", task->name.c_str(), e.what());
      r.stable = false;
      return r;
    }
    // Smallest det F over the corner tets of a configuration.
    auto min_volume_ratio = [&](const Eigen::Matrix3Xd& x) {
      double min_j = 1e300;
      const mesh::TetMesh& m = tongue.mesh;
      for (int e = 0; e < m.num_tets(); ++e) {
        const auto& t = m.tets.col(e);
        const double now_m3 = mesh::signed_volume_m3(x.col(t(0)), x.col(t(1)), x.col(t(2)), x.col(t(3)));
        min_j = std::min(min_j, now_m3 / mesh::signed_volume_m3(m, e));
      }
      return min_j;
    };
    r.extra["wrp_min_J"] = min_volume_ratio(wrp);
    r.extra["lsd_min_J"] = min_volume_ratio(lsd);
    r.extra["ref_min_J"] = min_volume_ratio(ref);
    r.extra["wrp_all_nodes_mean_mm"] = 1e3 * (wrp - ref).colwise().norm().mean();
    r.extra["lsd_all_nodes_mean_mm"] = 1e3 * (lsd - ref).colwise().norm().mean();
    double mean[2] = {0, 0}, max[2] = {0, 0}, moved = 0;
    const Eigen::Matrix3Xd* models[2] = {&wrp, &lsd};
    for (int node : tongue.evaluation_nodes) {
      moved = std::max(moved, (ref.col(node) - tongue.mesh.positions_m.col(node)).norm());
      for (int m = 0; m < 2; ++m) {
        const double e = (models[m]->col(node) - ref.col(node)).norm();
        mean[m] += e / static_cast<double>(tongue.evaluation_nodes.size());
        max[m] = std::max(max[m], e);
      }
    }
    r.cost_ms = wrp_ms;
    r.error = mean[0];
    r.extra["activation_N"] = task->activation_N;
    r.extra["ref_max_displacement_mm"] = 1e3 * moved;
    r.extra["wrp_mean_mm"] = 1e3 * mean[0];
    r.extra["wrp_max_mm"] = 1e3 * max[0];
    r.extra["lsd_mean_mm"] = 1e3 * mean[1];
    r.extra["lsd_max_mm"] = 1e3 * max[1];
    r.extra["lsd_over_wrp_mean"] = mean[1] / mean[0];
    r.extra["lsd_ms"] = lsd_ms;
    r.extra["ref_ms"] = ref_ms;
    return r;
  });
  sweep.write_csv(csv);
  return 0;
}
