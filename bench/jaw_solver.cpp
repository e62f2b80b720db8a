// bench_jaw_solver — speed and accuracy of the jaw/larynx simulator (spec jaw-larynx-rigid-muscle §12):
//  1. ms per step and real-time factor at dt = 1 ms and 0.1 ms for Bullet's sequential-impulse (PGS),
//     MLCP-Dantzig and MLCP-Lemke solvers and the linearised backward Euler (implicit, Bullet's Dantzig
//     for its MLCP) (real-time factor from process CPU time, since the build
//     machine is shared), and the incisor-trajectory error of each against the RK4
//     reference at 0.1 ms, on the wide-gape task (data/jaw/tasks/wide_gape.yaml);
//  2. step-size convergence: incisor error vs the reference for one Bullet step per dt (no sub-steps);
//  3. stability: the largest stable single step per solver, at rest drive and with all muscles at full
//     activation, for membrane stiffness 6 000 and 60 000 N/m (stiff membranes);
//  4. dental contact model: cost and total bite force of the single incisor row vs the N-point (incisor +
//     molars) contact on the close task.
// Prints figures; asserts nothing. Usage: bench_jaw_solver [task.yaml]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <string>
#include <vector>

#include "tessera/common/error.hpp"
#include "tessera/rigid/jaw_model.hpp"
#include "tessera/rigid/jaw_task.hpp"

using namespace tessera::rigid;

namespace {

struct Run {
  std::vector<TaskSample> samples;
  double wall_s = 0.0;
  double cpu_s = 0.0;  // process CPU time: the cost on a machine shared with other jobs
  bool ok = true;
};

Run run(const JawModel& model, JawTask task) {
  Run r;
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  try {
    r.samples = run_jaw_task(model, task);
  } catch (const tessera::Error&) {
    r.ok = false;
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  return r;
}

// Largest incisor distance between two runs sampled at the same rate (m).
double incisor_error(const Run& a, const Run& ref) {
  if (!a.ok) return INFINITY;
  double e = 0.0;
  const std::size_t n = std::min(a.samples.size(), ref.samples.size());
  for (std::size_t i = 0; i < n; ++i)
    e = std::max(e, (a.samples[i].incisor_skull_m - ref.samples[i].incisor_skull_m).norm());
  return e;
}

double max_violation(const Run& a) {
  double v = 0.0;
  for (const TaskSample& s : a.samples) v = std::max(v, s.constraint_violation_m);
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const JawModel model = load_default_jaw_model();
    const std::string file = argc > 1 ? argv[1] : (jaw_data_dir() / "tasks" / "wide_gape.yaml").string();
    const JawTask base = load_jaw_task(file);
    std::printf("task %s, %.2f s simulated, samples at %.0f Hz\n", base.name.c_str(), base.duration_s, base.sample_rate_Hz);

    JawTask ref_task = base;
    ref_task.dt_s = 1e-4;
    ref_task.options.solver = Solver::kReferenceRK4;
    ref_task.options.max_substep_s = 1e-4;
    const Run ref = run(model, ref_task);
    std::printf("reference RK4 h = 0.1 ms: %.2f s wall (%.2f s CPU), final gap %.3f mm\n\n", ref.wall_s, ref.cpu_s,
                ref.samples.back().gap_m * 1e3);

    std::printf("1. Solver settings (Bullet sub-step <= 0.5 ms)\n");
    std::printf("%-8s %8s %10s %10s %10s %12s %14s %12s\n", "solver", "dt_ms", "ms/step", "cpu_ms/st", "x realtime",
                "gap_mm", "incisor_err_mm", "max_viol_m");
    for (Solver s : {Solver::kSequentialImpulse, Solver::kDantzig, Solver::kLemke, Solver::kImplicit})
      for (double dt : {1e-3, 1e-4}) {
        JawTask t = base;
        t.dt_s = dt;
        t.options.solver = s;
        const Run r = run(model, t);
        const double steps = base.duration_s / dt;
        std::printf("%-8s %8.2f %10.4f %10.4f %10.1f %12.3f %14.4f %12.2e\n", solver_name(s), dt * 1e3,
                    r.wall_s / steps * 1e3, r.cpu_s / steps * 1e3, base.duration_s / r.cpu_s,
                    r.ok ? r.samples.back().gap_m * 1e3 : NAN, incisor_error(r, ref) * 1e3, max_violation(r));
      }
    {
      JawTask t = base;
      t.options.projection = false;
      const Run r = run(model, t);
      std::printf("%-8s %8.2f %10.4f %10.4f %10.1f %12.3f %14.4f %12.2e   (Baumgarte only, no projection)\n", "dantzig",
                  1.0, r.wall_s / (base.duration_s / 1e-3) * 1e3, r.cpu_s / (base.duration_s / 1e-3) * 1e3,
                  base.duration_s / r.cpu_s,
                  r.ok ? r.samples.back().gap_m * 1e3 : NAN, incisor_error(r, ref) * 1e3, max_violation(r));
    }

    std::printf("\n2. Step-size convergence, one step per dt (incisor error vs reference, mm; 'unstable' = diverged or > 50 mm)\n");
    std::printf("%-8s", "dt_ms");
    const double dts[] = {10e-3, 5e-3, 2e-3, 1e-3, 0.5e-3, 0.2e-3};
    JawTask ref100_task = ref_task;
    ref100_task.sample_rate_Hz = 100.0;
    const Run ref100 = run(model, ref100_task);
    for (double dt : dts) std::printf(" %9.1f", dt * 1e3);
    std::printf("\n");
    for (Solver s : {Solver::kSequentialImpulse, Solver::kDantzig, Solver::kReferenceRK4, Solver::kImplicit}) {
      std::printf("%-8s", solver_name(s));
      for (double dt : dts) {
        JawTask t = base;
        t.dt_s = dt;
        t.sample_rate_Hz = 100.0;
        t.options.solver = s;
        t.options.max_substep_s = dt;
        const Run r = run(model, t);
        const double e = incisor_error(r, ref100);
        if (std::isfinite(e) && e < 0.05)
          std::printf(" %9.4f", e * 1e3);
        else
          std::printf(" %9s", "unstable");
      }
      std::printf("\n");
    }

    std::printf("\n3. Largest stable single step (0.5 s; unstable = non-finite, constraint error > 1 mm or energy > 10 J)\n");
    for (bool full : {false, true})
      for (double k : {6000.0, 60000.0}) {
        JawModel m = model;
        for (Strand& st : m.strands)
          if (!st.tension_only) st.stiffness_N_per_m = std::max(st.stiffness_N_per_m, k);
        std::printf("%-22s membranes k >= %5.0f N/m:", full ? "all muscles at 100 %," : "rest drive (0.04 %),", k);
        for (Solver s : {Solver::kSequentialImpulse, Solver::kDantzig, Solver::kLemke, Solver::kReferenceRK4, Solver::kImplicit}) {
          double stable = 0.0;
          for (double dt : {0.05e-3, 0.1e-3, 0.2e-3, 0.3e-3, 0.5e-3, 0.7e-3, 1e-3, 1.5e-3, 2e-3, 3e-3, 5e-3, 10e-3, 20e-3}) {
            SimOptions o;
            o.solver = s;
            o.max_substep_s = dt;
            bool ok = true;
            try {
              JawSimulator sim(m, o);
              if (full)
                sim.excitations().set_all(1.0);
              else
                sim.excitations().set("closers", 0.0004);
              const int n = static_cast<int>(std::lround(0.5 / dt));
              for (int i = 0; i < n && ok; ++i) {
                sim.step(dt);
                ok = sim.constraint_violation_m() < 1e-3 && sim.mechanical_energy_J() < 10.0;
              }
            } catch (const tessera::Error&) {
              ok = false;
            }
            if (!ok) break;
            stable = dt;
          }
          std::printf("  %s %.2f ms", solver_name(s), stable * 1e3);
        }
        std::printf("\n");
      }

    std::printf("\n4. Dental contact model on the close task (dt 1 ms): single incisor row vs incisor + two molars\n");
    std::printf("%-8s %14s %14s %16s %16s\n", "solver", "1-pt ms/step", "3-pt ms/step", "1-pt bite_N", "3-pt sum_N");
    const JawTask close = load_jaw_task(jaw_data_dir() / "tasks" / "close.yaml");
    JawModel single = model;
    single.planes.erase(std::remove_if(single.planes.begin(), single.planes.end(),
                                       [](const PlaneConstraint& p) { return p.name.rfind("bite_molar", 0) == 0; }),
                        single.planes.end());
    for (Solver s : {Solver::kSequentialImpulse, Solver::kDantzig, Solver::kLemke, Solver::kImplicit}) {
      JawTask t = close;
      t.options.solver = s;
      double ms[2], force[2];
      int i = 0;
      for (const JawModel* m : std::initializer_list<const JawModel*>{&single, &model}) {
        const Run r = run(*m, t);
        ms[i] = r.cpu_s / (close.duration_s / close.dt_s) * 1e3;
        JawSimulator sim(*m, t.options);
        for (long k = 0; k < std::lround(close.duration_s / close.dt_s); ++k) {
          for (const auto& [name, timeline] : close.excitation) sim.excitations().set(name, timeline.at(sim.time_s()));
          sim.step(close.dt_s);
        }
        force[i] = 0.0;
        for (std::size_t c = 0; c < m->planes.size(); ++c)
          if (m->planes[c].name.rfind("bite", 0) == 0) force[i] += sim.constraint_reactions()[c].force_N.norm();
        ++i;
      }
      std::printf("%-8s %14.4f %14.4f %16.2f %16.2f\n", solver_name(s), ms[0], ms[1], force[0], force[1]);
    }
  } catch (const tessera::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
