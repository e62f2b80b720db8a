// Speed/accuracy sweep of the tissue FEM on the cantilever (E = 1e5 Pa, ν = 0.45, ρ = 1000,
// 0.1 × 0.02 × 0.02 m, clamped, full gravity, Rayleigh α = 20 1/s so it settles), plus the stability
// table (largest stable dt per stiffness) and, in the full sweep, the tongue Table 1 tasks A–E.
//   knobs: material (linear | corotational | neo_hookean), element_order (1 | 2), cells (n: mesh of
//          5n × n × n hexahedra, 6 tets each), dt_s, solver, tolerance.
//   cost:  CPU ms per step (one thread); error: |tip deflection − reference| / reference at t = 0.4 s,
//          reference = static Neo-Hookean T10 solution on the finest mesh of the sweep.
// Usage: bench_tissue_sweep [--full] [--out DIR]   (quick < 2 min; writes DIR/tissue_sweep.csv,
//        DIR/tissue_stability.csv, DIR/tissue_tongue.csv (full); plot with bench/plot_sweep.py)
#include <omp.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "harness/sweep.hpp"
#include "tessera/common/error.hpp"
#include "tessera/mesh/generate.hpp"
#include "tessera/tissue/fem_body.hpp"
#include "tessera/tissue/tongue.hpp"

using namespace tessera;
using namespace tessera::tissue;

namespace {

constexpr double kL = 0.1, kH = 0.02;

struct Beam {
  mesh::TetMesh mesh;
  int tip;
};

Beam beam(int n) {
  Beam b{mesh::make_box(Eigen::Vector3d(0, -kH / 2, -kH / 2), Eigen::Vector3d(kL, kH, kH), 5 * n, n, n), -1};
  double best = 1e9;
  for (int i = 0; i < b.mesh.num_nodes(); ++i) {
    const double d = (b.mesh.positions_m.col(i) - Eigen::Vector3d(kL, 0, 0)).norm();
    if (d < best) best = d, b.tip = i;
  }
  return b;
}

FemSpec beam_spec(const Beam& b, MaterialLaw law, int order, double E) {
  FemSpec s;
  s.material.law = law;
  s.material.young_modulus_Pa = E;
  s.material.poisson_ratio = 0.45;
  s.element_order = order;
  s.density_kg_m3 = 1000;
  s.rayleigh_alpha_1_s = 20.0;
  s.gravity_m_s2 = Eigen::Vector3d(0, 0, -9.81);
  for (int i = 0; i < b.mesh.num_nodes(); ++i)
    if (b.mesh.positions_m(0, i) < 1e-12) s.fixed_nodes.push_back(i);
  return s;
}

MaterialLaw law_of(const std::string& name) {
  if (name == "linear") return MaterialLaw::kLinear;
  if (name == "corotational") return MaterialLaw::kCorotational;
  return MaterialLaw::kNeoHookean;
}

}  // namespace

int main(int argc, char** argv) {
  bool full = false;
  std::string out = ".";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--full")) full = true;
    if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
  }
  std::filesystem::create_directories(out);
  omp_set_num_threads(1);

  // --- Pareto sweep on the cantilever.
  const std::vector<std::string> cells = full ? std::vector<std::string>{"1", "2", "3"} : std::vector<std::string>{"1", "2"};
  const int n_ref = full ? 4 : 3;
  double ref_tip;
  {
    const Beam b = beam(n_ref);
    FemBody ref(FemModel::build(b.mesh, beam_spec(b, MaterialLaw::kNeoHookean, 2, 1e5)), {});
    ref.solve_static(100, 1e-10);
    ref_tip = b.mesh.positions_m(2, b.tip) - ref.positions_m()(2, b.tip);
    std::printf("reference: static Neo-Hookean T10, n = %d: tip deflection %.6f m\n", n_ref, ref_tip);
  }
  std::vector<bench::Knob> knobs = {{"material", {"linear", "corotational", "neo_hookean"}},
                                    {"element_order", {"1", "2"}},
                                    {"cells", cells},
                                    {"dt_s", full ? std::vector<std::string>{"0.01", "0.02", "0.04"} : std::vector<std::string>{"0.01", "0.04"}},
                                    {"solver", full ? solve::solver_names() : std::vector<std::string>{"cholmod", "cg_jacobi", "cg_lagged"}},
                                    {"tolerance", full ? std::vector<std::string>{"1e-6", "1e-4"} : std::vector<std::string>{"1e-6"}}};
  bench::Sweep sweep("cantilever", knobs, "relative");
  sweep.run([&](const bench::Config& c) {
    bench::PointResult r;
    // The tolerance knob only matters for CG; the direct solvers are run once.
    const bool direct = c.at("solver") == "ldlt" || c.at("solver") == "cholmod";
    if (direct && c.at("tolerance") != knobs.back().values.front()) {
      r.skip = true;
      return r;
    }
    const Beam b = beam(std::stoi(c.at("cells")));
    const MaterialLaw law = law_of(c.at("material"));
    FemOptions o;
    o.newton_iterations = law == MaterialLaw::kNeoHookean ? 3 : 1;
    o.solver.kind = solve::solver_kind(c.at("solver"));
    o.solver.tolerance = bench::knob_number(c, "tolerance");
    const double dt = bench::knob_number(c, "dt_s");
    const int steps = static_cast<int>(std::lround(0.4 / dt));
    try {
      FemBody body(FemModel::build(b.mesh, beam_spec(b, law, std::stoi(c.at("element_order")), 1e5)), o);
      int iters = 0;
      const bench::Timing t = bench::time_ms([&] { iters += body.step(dt).iterations; }, steps);
      const double tip = b.mesh.positions_m(2, b.tip) - body.positions_m()(2, b.tip);
      r.cost_ms = t.cpu_ms;
      r.error = std::abs(tip / ref_tip - 1);
      r.extra["iterations"] = static_cast<double>(iters) / steps;
      r.extra["dofs"] = static_cast<double>(body.model().reduced.free_dofs.size());
      r.extra["volume_change"] = body.volume_m3() / (kL * kH * kH) - 1;
    } catch (const Error& e) {
      r.stable = false;
      r.cost_ms = r.error = std::nan("");
      std::printf("  stopped: %s\n", e.what());
    }
    return r;
  }, out + "/tissue_sweep.csv");

  // --- Stability table: largest stable dt per stiffness (bisection over dt, 200 steps of a
  // gravity-loaded cantilever n = 1 from rest; unstable = Error or energy above 10× the static one).
  bench::Sweep stab("stability", {{"young_modulus_Pa", {"1e3", "1e4", "1e5", "1e6", "1e7"}},
                                  {"integrator", {"symplectic_euler", "implicit_euler"}},
                                  {"material", {"corotational"}}},
                    "s");
  stab.run([&](const bench::Config& c) {
    const Beam b = beam(1);
    const double E = bench::knob_number(c, "young_modulus_Pa");
    FemSpec s = beam_spec(b, MaterialLaw::kCorotational, 1, E);
    s.rayleigh_alpha_1_s = 0.0;
    FemOptions o;
    o.integrator = c.at("integrator") == "implicit_euler" ? Integrator::kImplicitEuler : Integrator::kSymplecticEuler;
    FemBody stat(FemModel::build(b.mesh, s), o);
    stat.solve_static(50, 1e-10);
    const double e_static = stat.elastic_energy_J();
    auto stable = [&](double dt) {
      FemBody body(FemModel::build(b.mesh, s), o);
      try {
        for (int k = 0; k < 200; ++k) {
          body.step(dt);
          if (body.kinetic_energy_J() + body.elastic_energy_J() > 10 * e_static + 1e-12) return false;
        }
      } catch (const Error&) {
        return false;
      }
      return true;
    };
    double lo = 1e-7, hi = 0.1;
    bench::PointResult r;
    if (stable(hi)) {
      r.error = hi;  // stable over the whole range
      r.extra["at_range_limit"] = 1;
    } else {
      for (int it = 0; it < 30 && hi / lo > 1.05; ++it) {
        const double mid = std::sqrt(lo * hi);
        (stable(mid) ? lo : hi) = mid;
      }
      r.error = lo;
    }
    // Analytic estimate for symplectic Euler: dt < 2/ω_max, ω_max² ≤ max_i Σ_j |K_ij| / m_i (Gershgorin).
    const FemEvaluation ev = stat.evaluate(stat.model().rest_positions_m, true);
    double w2 = 0.0;
    const auto& K = ev.stiffness;
    Eigen::VectorXd rowsum = Eigen::VectorXd::Zero(K.rows());
    for (int col = 0; col < K.outerSize(); ++col)
      for (solve::SparseMatrix::InnerIterator it(K, col); it; ++it) rowsum(it.row()) += std::abs(it.value());
    for (int d = 0; d < K.rows(); ++d)
      if (!stat.model().fixed_dof[d]) w2 = std::max(w2, rowsum(d) / stat.model().mass_kg(d / 3));
    r.extra["gershgorin_dt_s"] = 2.0 / std::sqrt(w2);
    return r;
  }, out + "/tissue_stability.csv");

  // --- Tongue Table 1 (full sweep only): WRP and LSD at h = 10 ms vs the Yeoh reference.
  if (full) {
    const Tongue tongue = make_tongue(1);
    bench::Sweep tt("tongue", {{"task", {"A", "B", "C", "D", "E"}}, {"model", {"WRP", "LSD"}}}, "m");
    std::map<std::string, Eigen::Matrix3Xd> reference;
    tt.run([&](const bench::Config& c) {
      const TongueTask* task = nullptr;
      for (const auto& t : tongue.tasks)
        if (t.name == c.at("task")) task = &t;
      auto run = [&](MaterialLaw law, double h, int newton, double* ms) {
        FemSpec s = tongue.spec;
        s.material = tongue_material(law);
        FemOptions o;
        o.newton_iterations = newton;
        o.newton_tolerance = 1e-8;
        FemBody body(FemModel::build(tongue.mesh, s), o);
        body.set_activation(body.model().muscle_index(task->muscle), task->activation_N);
        const int steps = static_cast<int>(std::lround(1.2 / h));
        const bench::Timing t = bench::time_ms([&] { body.step(h); }, steps);
        if (ms) *ms = t.cpu_ms;
        return body.positions_m();
      };
      if (!reference.count(task->name)) reference[task->name] = run(MaterialLaw::kYeoh, 0.005, 20, nullptr);
      double ms = 0.0;
      const Eigen::Matrix3Xd x = run(c.at("model") == "WRP" ? MaterialLaw::kCorotational : MaterialLaw::kLinear, 0.01, 1, &ms);
      double mean = 0.0, max = 0.0;
      for (int node : tongue.evaluation_nodes) {
        const double e = (x.col(node) - reference[task->name].col(node)).norm();
        mean += e / 10;
        max = std::max(max, e);
      }
      bench::PointResult r;
      r.cost_ms = ms;
      r.error = mean;
      r.extra["max_error_m"] = max;
      r.extra["max_displacement_m"] = (reference[task->name] - tongue.mesh.positions_m).colwise().norm().maxCoeff();
      return r;
    }, out + "/tissue_tongue.csv");
  }
  return 0;
}
