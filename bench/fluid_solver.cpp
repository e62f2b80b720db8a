// Distension-fluid solver: speed/accuracy front and slab-parallel speed-up (issue 5, spec §9).
//
// For each grid of the paper (22³, 32×32×18, 40³, 64×64×28) and each solver setting: ms per fluid
// step, rate [Hz], the max divergence residual, and the relative L2 velocity error after K steps
// against the converged reference (same discretisation, PCG to 1e-10 for diffusion and pressure).
// The case: an ellipsoidal cavity 40 mm long filling the grid, hysteroscope jet at 100 mmHg with
// both valves open, saline, Δt = 30 ms (33 Hz fluid rate). Then the 1- vs 2-thread speed-up of the
// cheap and the default setting (wall and process CPU time: on a loaded machine the wall time of
// 2 threads includes waiting for a core), against the goals (32×32×18 at ≥ 250 Hz and
// 64×64×28 at ≥ 30 Hz with the cheap setting). Figures are printed, never asserted.
//
//   bench_fluid_solver [steps=20] [grids=all|small] [section=front|dye|threads]
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "tessera/fluid/stable_fluids.hpp"

using namespace tessera::fluid;

namespace {

struct Setting {
  const char* name;
  SolverSettings diffusion, pressure;
  Advection advection = Advection::kSemiLagrangian;
};

StableFluidsModel cavity_model(const Eigen::Vector3i& cells, const Setting& s, int threads) {
  StableFluidsModel m;
  m.grid.cells = cells;
  m.grid.spacing_m = 0.040 / cells.x();
  m.diffusion = s.diffusion;
  m.pressure = s.pressure;
  m.advection = s.advection;
  m.threads = threads;
  m.initial_commands = {1.0, 1.0, 13332.0};
  const Eigen::Vector3d size = m.grid.spacing_m * cells.cast<double>();
  Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();
  tip.linear() = Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();  // jet along +x
  tip.translation() = Eigen::Vector3d(0.2 * size.x(), 0.5 * size.y(), 0.5 * size.z());
  m.initial_T_world_tip = tip;
  m.inflow_radius_m = 1.5 * m.grid.spacing_m;
  return m;
}

CellMask cavity_mask(const Grid& g) {
  const Eigen::Vector3d size = g.spacing_m * g.cells.cast<double>();
  const Eigen::Vector3d c = 0.5 * size, r = 0.5 * size - Eigen::Vector3d::Constant(g.spacing_m);
  return voxelize_implicit(g, [&](const Eigen::Vector3d& x) { return (x - c).cwiseQuotient(r).squaredNorm() < 1.0; });
}

double cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

struct Run {
  double ms_per_step = 0.0, cpu_ms_per_step = 0.0, max_div = 0.0;
  StableFluidsState state;
};

Run run(const Eigen::Vector3i& cells, const Setting& s, int threads, int steps) {
  StableFluidsModel m = cavity_model(cells, s, threads);
  StableFluids f(m, cavity_mask(m.grid));
  const double dt = 0.03;
  f.step(dt);  // warm-up: builds solver caches
  Run r;
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpu_ms();
  for (int k = 1; k < steps; ++k) r.max_div = f.step(dt).max_divergence_1_s;
  const auto t1 = std::chrono::steady_clock::now();
  r.ms_per_step = std::chrono::duration<double, std::milli>(t1 - t0).count() / (steps - 1);
  r.cpu_ms_per_step = (cpu_ms() - c0) / (steps - 1);
  r.state = f.state();
  return r;
}

double rel_l2(const StableFluidsState& a, const StableFluidsState& ref) {
  double num = 0.0, den = 0.0;
  for (int c = 0; c < 3; ++c)
    for (size_t n = 0; n < ref.velocity_m_s[c].size(); ++n) {
      const double d = a.velocity_m_s[c][n] - ref.velocity_m_s[c][n];
      num += d * d;
      den += ref.velocity_m_s[c][n] * ref.velocity_m_s[c][n];
    }
  return den > 0 ? std::sqrt(num / den) : 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  const int steps = argc > 1 ? std::max(3, std::atoi(argv[1])) : 20;
  const bool small = argc > 2 && std::string(argv[2]) == "small";
  const std::string only = argc > 3 ? argv[3] : "";  // front | dye | threads; all when absent
  using LS = LinearSolver;
  const std::vector<Setting> settings = {
      {"cheap: Jacobi 5 / Jacobi 20", {LS::kJacobi, 5, 1e-6}, {LS::kJacobi, 20, 1e-6}},
      {"default: Jacobi 10 / Jacobi 40", {LS::kJacobi, 10, 1e-6}, {LS::kJacobi, 40, 1e-6}},
      {"Jacobi 10 / red-black GS 40", {LS::kJacobi, 10, 1e-6}, {LS::kRedBlackGS, 40, 1e-6}},
      {"Jacobi 10 / Jacobi 80", {LS::kJacobi, 10, 1e-6}, {LS::kJacobi, 80, 1e-6}},
      {"Jacobi 5 / red-black SOR 1.8, 20", {LS::kJacobi, 5, 1e-6}, {LS::kRedBlackGS, 20, 1e-6, 1.8}},
      {"Jacobi 10 / red-black SOR 1.8, 40", {LS::kJacobi, 10, 1e-6}, {LS::kRedBlackGS, 40, 1e-6, 1.8}},
      {"Jacobi 10 / PCG 1e-4", {LS::kJacobi, 10, 1e-6}, {LS::kPCG, 1000, 1e-4}},
      {"default + MacCormack", {LS::kJacobi, 10, 1e-6}, {LS::kJacobi, 40, 1e-6}, Advection::kMacCormack},
  };
  const Setting reference{"reference: PCG 1e-10 / PCG 1e-10", {LS::kPCG, 1000, 1e-10}, {LS::kPCG, 5000, 1e-10}};
  std::vector<Eigen::Vector3i> grids = {{22, 22, 22}, {32, 32, 18}, {40, 40, 40}, {64, 64, 28}};
  if (small) grids.resize(2);

  if (only.empty() || only == "front") {
  std::printf("fluid step, saline cavity with jet, dt = 30 ms, %d steps (first one excluded from timing);\n"
              "ms/step is wall time, cpu ms the process CPU time per step (equal on an idle machine)\n", steps);
  for (const Eigen::Vector3i& cells : grids) {
    const Run ref = run(cells, reference, 1, steps);
    std::printf("\ngrid %dx%dx%d\n  %-34s %9s %8s %9s %12s %12s\n", cells.x(), cells.y(), cells.z(),
                "setting (diffusion / pressure)", "ms/step", "Hz", "cpu ms", "max|div|", "L2 err vs ref");
    std::printf("  %-34s %9.2f %8.1f %9.2f %12.3g %12s\n", reference.name, ref.ms_per_step, 1000.0 / ref.ms_per_step,
                ref.cpu_ms_per_step, ref.max_div, "0");
    for (const Setting& s : settings) {
      const Run r = run(cells, s, 1, steps);
      std::printf("  %-34s %9.2f %8.1f %9.2f %12.3g %12.3g\n", s.name, r.ms_per_step, 1000.0 / r.ms_per_step,
                  r.cpu_ms_per_step, r.max_div,
                  s.advection == Advection::kMacCormack ? std::nan("") : rel_l2(r.state, ref.state));
    }
  }
  // Passive dye in a closed, swirling cavity (valves shut): semi-Lagrangian transport is not
  // conservative; the per-step defect (removed by the global fixer) and the remaining drift of
  // Σ c h³ are the figures (spec §8.2 item 7: < 1 %/s at default settings).
  }
  if (only.empty() || only == "dye") {
  std::printf("\nblood/dye volume drift, closed cavity, swirl 5 rad/s, default setting, 100 steps of 30 ms\n");
  for (const Eigen::Vector3i& cells : grids) {
    for (Backtrace bt : {Backtrace::kEuler, Backtrace::kRK2}) {
      StableFluidsModel m = cavity_model(cells, settings[1], 1);
      m.backtrace = bt;
      m.initial_commands = {0.0, 0.0, 0.0};
      StableFluids f(m, cavity_mask(m.grid));
      const Eigen::Vector3d c = 0.5 * m.grid.spacing_m * cells.cast<double>();
      f.set_velocity([&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return 5.0 * Eigen::Vector3d(-(x.y() - c.y()), x.x() - c.x(), 0.0); });
      f.project(0.03);
      f.set_blood([&](const Eigen::Vector3d& x) { return (x - c - Eigen::Vector3d(0.006, 0, 0)).norm() < 0.005 ? 1.0 : 0.0; });
      const double v0 = f.blood_volume_m3();
      double defect = 0.0;
      for (int k = 0; k < 100; ++k) defect += std::abs(f.step(0.03).blood_defect);
      std::printf("  grid %dx%dx%d, %-5s back-trace: transport defect %.3f %%/s (mean |per step|, fixed); "
                  "dye volume %.4g -> %.4g mL (%+.2g %%/s)\n", cells.x(), cells.y(), cells.z(),
                  bt == Backtrace::kRK2 ? "RK2" : "Euler", 100.0 * defect / 3.0, v0 * 1e6, f.blood_volume_m3() * 1e6,
                  100.0 * (f.blood_volume_m3() / v0 - 1.0) / 3.0);
    }
  }

  }
  if (only.empty() || only == "threads") {
  std::printf("\nslab-parallel speed-up, identical fields required; ms/step wall (cpu)\n");
  for (int s : {0, 1}) {
    std::printf("  %s\n", settings[static_cast<size_t>(s)].name);
    for (const Eigen::Vector3i& cells : grids) {
      const Run one = run(cells, settings[static_cast<size_t>(s)], 1, steps);
      const Run two = run(cells, settings[static_cast<size_t>(s)], 2, steps);
      std::printf("    grid %dx%dx%d: 1 thread %.2f (%.2f) ms = %.0f Hz, 2 threads %.2f (%.2f) ms = %.0f Hz, "
                  "speed-up %.2fx, fields %s\n",
                  cells.x(), cells.y(), cells.z(), one.ms_per_step, one.cpu_ms_per_step, 1000.0 / one.ms_per_step,
                  two.ms_per_step, two.cpu_ms_per_step, 1000.0 / two.ms_per_step, one.ms_per_step / two.ms_per_step,
                  rel_l2(one.state, two.state) == 0.0 ? "identical" : "DIFFER");
    }
  }
  std::printf("  goals (cheap setting, best of 1 and 2 threads, wall): 32x32x18 >= 250 Hz, 64x64x28 >= 30 Hz\n");
  }
  return 0;
}
