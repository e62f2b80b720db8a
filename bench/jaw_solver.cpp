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
//     molars) contact on the close task;
//  5. PGS accuracy knob: the molar split of the symmetric close task (exact solvers: equal shares) against
//     PGS iterations and constraint force mixing;
//  6. contact scaling (spec §3.3, §12.13): N = 1…500 points of a dense dental patch on the occlusal plane,
//     jaw held shut at 20 % closers: ms per step per solver, and total bite force and incisor position
//     against Dantzig with the same N.
// Prints figures; asserts nothing. Usage: bench_jaw_solver [task.yaml] [--section N]… (default: all sections;
// sections 1 and 2 use the task, wide_gape.yaml by default)
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <cstdlib>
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

// The model with its dental rows (bite, bite_molar_*) replaced by n points along the lower dental arch,
// y = y_i − (y_i − 40 mm)(x/26 mm)², |x| ≤ 26 mm (n = 1: the mid-incisor), each on the occlusal plane in the
// reference posture, so that the closed jaw touches all of them at once (a dense, redundant contact patch).
JawModel dental_patch(const JawModel& base, int n) {
  JawModel m = base;
  PlaneConstraint bite;
  for (const PlaneConstraint& p : m.planes)
    if (p.name == "bite") bite = p;
  m.planes.erase(std::remove_if(m.planes.begin(), m.planes.end(),
                                [](const PlaneConstraint& p) { return p.name.rfind("bite", 0) == 0; }),
                 m.planes.end());
  const int mandible = m.body("mandible");
  const Eigen::Vector3d o = m.upper_incisor_skull_m, nb = bite.normal_skull;
  for (int i = 0; i < n; ++i) {
    const double x = n == 1 ? 0.0 : -0.026 + 0.052 * i / (n - 1);
    const double y = o.y() - (o.y() - 0.040) * (x / 0.026) * (x / 0.026);
    const Eigen::Vector3d p(x, y, o.z() - nb.y() * (y - o.y()) / nb.z());  // n̂ᵀ(p − o) = 0
    m.planes.push_back({"bite_patch_" + std::to_string(i), {mandible, m.bodies[mandible].T_skull_body.inverse() * p}, p, nb, true});
  }
  return m;
}

double max_violation(const Run& a) {
  double v = 0.0;
  for (const TaskSample& s : a.samples) v = std::max(v, s.constraint_violation_m);
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // each table row as soon as it is measured
  try {
    std::string file = (jaw_data_dir() / "tasks" / "wide_gape.yaml").string();
    std::vector<int> sections;
    for (int i = 1; i < argc; ++i) {
      if (std::string(argv[i]) == "--section" && i + 1 < argc)
        sections.push_back(std::atoi(argv[++i]));
      else
        file = argv[i];
    }
    auto want = [&](int k) { return sections.empty() || std::find(sections.begin(), sections.end(), k) != sections.end(); };
    const JawModel model = load_default_jaw_model();
    const JawTask base = load_jaw_task(file);
    const JawTask close = load_jaw_task(jaw_data_dir() / "tasks" / "close.yaml");
    std::printf("task %s, %.2f s simulated, samples at %.0f Hz\n", base.name.c_str(), base.duration_s, base.sample_rate_Hz);

    JawTask ref_task = base;
    ref_task.dt_s = 1e-4;
    ref_task.options.solver = Solver::kReferenceRK4;
    ref_task.options.max_substep_s = 1e-4;
    Run ref;
    if (want(1) || want(2)) {
      ref = run(model, ref_task);
      std::printf("reference RK4 h = 0.1 ms: %.2f s wall (%.2f s CPU), final gap %.3f mm\n\n", ref.wall_s, ref.cpu_s,
                  ref.samples.back().gap_m * 1e3);
    }

    if (want(1)) {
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

    }

    if (want(2)) {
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

    }

    if (want(3)) {
    std::printf("\n3. Largest stable single step (0.5 s; unstable = non-finite, constraint error > 1 mm or energy > 10 J)\n");
    for (bool full : {false, true})
      for (double k : {6000.0, 60000.0}) {
        JawModel m = model;
        for (Strand& st : m.strands)
          if (!st.tension_only) st.stiffness_N_per_m = std::max(st.stiffness_N_per_m, k);
        if (!full) {
          // The spec's explicit bound h < 2/ω (§6) per dynamic body, ω² = Σ k / m over the membrane strands
          // attached to it (lumped translation; the hinge makes thyroid + cricoid one 47 g body on their strands).
          std::printf("   2/omega estimate, membranes k >= %.0f N/m:", k);
          const int th = m.body("thyroid"), cr = m.body("cricoid");
          for (const char* name : {"hyoid", "thyroid+cricoid"}) {
            const bool larynx = std::string(name) != "hyoid";
            double sum_k = 0.0, mass = larynx ? m.bodies[th].mass_kg + m.bodies[cr].mass_kg : m.bodies[m.body("hyoid")].mass_kg;
            for (const Strand& st : m.strands) {
              if (st.tension_only) continue;
              const bool a_in = larynx ? (st.a.body == th || st.a.body == cr) : st.a.body == m.body("hyoid");
              const bool b_in = larynx ? (st.b.body == th || st.b.body == cr) : st.b.body == m.body("hyoid");
              if (a_in != b_in) sum_k += st.stiffness_N_per_m;
            }
            std::printf("  %s %.2f ms", name, 2.0 / std::sqrt(sum_k / mass) * 1e3);
          }
          std::printf("\n");
        }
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

    }

    if (want(4)) {
    std::printf("\n4. Dental contact model on the close task (dt 1 ms): single incisor row vs incisor + two molars\n");
    std::printf("%-8s %14s %14s %16s %16s\n", "solver", "1-pt ms/step", "3-pt ms/step", "1-pt bite_N", "3-pt sum_N");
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

    }

    if (want(5)) {
    std::printf("\n5. PGS accuracy knob, close task at 20 %% closers (dt 1 ms): dental reactions at the end, N\n");
    std::printf("   (Dantzig, Lemke, implicit and RK4 give the molars equal shares: 26.4 / 44.1 / 44.2 N)\n");
    std::printf("%10s %8s %10s %12s %12s %12s\n", "iterations", "cfm", "incisor_N", "r_molar_N", "l_molar_N", "(l-r)/r");
    for (double cfm : {1e-6, 1e-3, 1e-2})
      for (int it : {10, 50, 200, 1000}) {
        SimOptions o = close.options;
        o.solver = Solver::kSequentialImpulse;
        o.iterations = it;
        o.cfm = cfm;
        JawSimulator sim(model, o);
        for (long k = 0; k < std::lround(close.duration_s / close.dt_s); ++k) {
          for (const auto& [name, timeline] : close.excitation) sim.excitations().set(name, timeline.at(sim.time_s()));
          sim.step(close.dt_s);
        }
        double f[3] = {0, 0, 0};
        for (std::size_t c = 0; c < model.planes.size(); ++c) {
          const std::string& name = model.planes[c].name;
          const int slot = name == "bite" ? 0 : name == "bite_molar_right" ? 1 : name == "bite_molar_left" ? 2 : -1;
          if (slot >= 0) f[slot] = sim.constraint_reactions()[c].force_N.norm();
        }
        std::printf("%10d %8.0e %10.2f %12.2f %12.2f %12.3f\n", it, cfm, f[0], f[1], f[2], (f[2] - f[1]) / f[1]);
      }

    }

    if (want(6)) {
    std::printf("\n6. Contact scaling: N-point dental patch, jaw shut at 20 %% closers, steps of 1 ms (100 for N <= 30, 20\n"
                "   beyond) from the closed state of the close task (CPU ms per step; bite force = sum of the patch\n"
                "   reactions at the end; force and incisor differences against Dantzig with the same N). The patch is\n"
                "   redundant (all points touch at once), so the split between teeth and TMJ rows, and the total bite\n"
                "   force, is solver-dependent. Lemke runs to N = 30 only (from N = 30 its solutions fail the bound\n"
                "   check and Bullet falls back to PGS; 0.9 s per step at N = 100), RK4 and implicit to N = 100.\n");
    std::printf("%5s %-8s %12s %12s %14s %16s %14s\n", "N", "solver", "cpu_ms/step", "bite_N", "dF_vs_dantzig", "d_incisor_um", "max_viol_um");
    JawState closed;
    {
      JawSimulator sim(model, close.options);
      for (long k = 0; k < std::lround(close.duration_s / close.dt_s); ++k) {
        for (const auto& [name, timeline] : close.excitation) sim.excitations().set(name, timeline.at(sim.time_s()));
        sim.step(close.dt_s);
      }
      closed = sim.state();
    }
    for (int n : {1, 3, 10, 30, 100, 300, 500}) {
      const JawModel patch = dental_patch(model, n);
      double ref_force = 0.0;
      Eigen::Vector3d ref_incisor = Eigen::Vector3d::Zero();
      for (Solver s : {Solver::kDantzig, Solver::kSequentialImpulse, Solver::kLemke, Solver::kImplicit, Solver::kReferenceRK4}) {
        if ((s == Solver::kLemke && n > 30) || ((s == Solver::kReferenceRK4 || s == Solver::kImplicit) && n > 100)) continue;
        SimOptions o = close.options;
        o.solver = s;
        JawSimulator sim(patch, o);
        sim.set_state(closed);
        sim.excitations().set("closers", 0.2);
        double penetration = 0.0;
        const int steps = n <= 30 ? 100 : 20;
        const std::clock_t c0 = std::clock();
        bool ok = true;
        try {
          for (int k = 0; k < steps; ++k) {
            sim.step(1e-3);
            penetration = std::max(penetration, sim.constraint_violation_m());
          }
        } catch (const tessera::Error&) {
          ok = false;
        }
        const double cpu_ms = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC * 1e3 / steps;
        double force = 0.0;
        for (std::size_t c = 0; c < patch.planes.size(); ++c)
          if (patch.planes[c].name.rfind("bite_patch", 0) == 0) force += sim.constraint_reactions()[c].force_N.norm();
        const Eigen::Vector3d incisor = sim.lower_incisor_skull_m();
        if (s == Solver::kDantzig) ref_force = force, ref_incisor = incisor;
        if (!ok) {
          std::printf("%5d %-8s %12.3f %12s\n", n, solver_name(s), cpu_ms, "diverged");
          continue;
        }
        std::printf("%5d %-8s %12.3f %12.2f %14.2f %16.3f %14.3f\n", n, solver_name(s), cpu_ms, force, force - ref_force,
                    (incisor - ref_incisor).norm() * 1e6, penetration * 1e6);
      }
    }
    }
  } catch (const tessera::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
