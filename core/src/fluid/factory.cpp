#include "tessera/fluid/factory.hpp"

#include <cmath>

#include "tessera/common/error.hpp"
#include "tessera/fluid/voxelize.hpp"

namespace tessera::fluid {

namespace {

using scene::Params;
using scene::Range;

SolverSettings read_solver(const Params& p, const std::string& prefix, const SolverSettings& fallback) {
  SolverSettings s;
  const std::string name = p.choice(prefix + "_solver", {"jacobi", "red_black_gs", "pcg"},
                                    fallback.solver == LinearSolver::kJacobi       ? "jacobi"
                                    : fallback.solver == LinearSolver::kRedBlackGS ? "red_black_gs"
                                                                                   : "pcg");
  s.solver = name == "jacobi" ? LinearSolver::kJacobi : name == "red_black_gs" ? LinearSolver::kRedBlackGS : LinearSolver::kPCG;
  s.iterations = p.integer(prefix + "_iterations", fallback.iterations, Range::closed(1, 100000));
  s.tolerance = p.number(prefix + "_tolerance", fallback.tolerance, Range::half_open(1e-16, 1.0));
  s.relaxation = p.number(prefix + "_relaxation", fallback.relaxation, {0.0, 2.0, true, true});
  return s;
}

// Cavity of the domain box until the tissue hands over its wall: the box itself or its inscribed ellipsoid.
CellMask initial_mask(const Grid& g, const std::string& shape, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const Eigen::Vector3d c = 0.5 * (lo + hi), r = 0.5 * (hi - lo);
  if (shape == "box")
    return voxelize_implicit(g, [&](const Eigen::Vector3d& x) {
      return ((x - c).cwiseAbs() - r).maxCoeff() < 0.0;
    });
  return voxelize_implicit(g, [&](const Eigen::Vector3d& x) { return (x - c).cwiseQuotient(r).squaredNorm() < 1.0; });
}

}  // namespace

StableFluidsModel read_stable_fluids_model(const Params& p) {
  StableFluidsModel m;
  const Eigen::Vector3d lo = p.vec3("domain_min_m");
  const Eigen::Vector3d hi = p.vec3("domain_max_m");
  for (int a = 0; a < 3; ++a)
    if (!(hi[a] > lo[a])) p.fail("domain_max_m", "must exceed domain_min_m on every axis");
  const double h = p.number("spacing_m", Range::positive());
  if ((hi - lo).maxCoeff() / h > 1024) p.fail("spacing_m", "more than 1024 cells along one axis");
  m.grid = grid_around(lo, hi, h, 1);
  m.density_kg_m3 = p.number("density_kg_m3", m.density_kg_m3, Range::positive());
  m.viscosity_Pa_s = p.number("viscosity_Pa_s", m.viscosity_Pa_s, Range::non_negative());
  m.diffusion = read_solver(p, "diffusion", m.diffusion);
  m.pressure = read_solver(p, "pressure", m.pressure);
  m.advection = p.choice("advection", {"semi_lagrangian", "maccormack"}, "semi_lagrangian") == "maccormack"
                    ? Advection::kMacCormack
                    : Advection::kSemiLagrangian;
  m.backtrace = p.choice("backtrace", {"euler", "rk2"}, "euler") == "rk2" ? Backtrace::kRK2 : Backtrace::kEuler;
  m.intermediate_projection = p.boolean("intermediate_projection", false);
  m.wall = p.choice("wall", {"no_slip", "free_slip"}, "no_slip") == "free_slip" ? WallSlip::kFreeSlip : WallSlip::kNoSlip;
  m.threads = p.integer("threads", 1, Range::closed(1, 256));
  m.inflow_radius_m = p.number("inflow_radius_m", m.inflow_radius_m, Range::non_negative());
  m.outflow_radius_m = p.number("outflow_radius_m", m.outflow_radius_m, Range::non_negative());
  m.outflow_offset_m = p.number("outflow_offset_m", m.outflow_offset_m, Range::non_negative());
  HydraulicsModel& hy = m.hydraulics;
  hy.inflow_resistance_Pa_s_m3 = p.number("inflow_resistance_Pa_s_m3", hy.inflow_resistance_Pa_s_m3, Range::positive());
  hy.outflow_resistance_Pa_s_m3 = p.number("outflow_resistance_Pa_s_m3", hy.outflow_resistance_Pa_s_m3, Range::positive());
  hy.compliance_m3_Pa = p.number("compliance_m3_Pa", hy.compliance_m3_Pa, Range::positive());
  hy.outflow_pressure_Pa = p.number("outflow_pressure_Pa", hy.outflow_pressure_Pa, Range::closed(-1e5, 1e5));
  hy.leak_conductance_m3_Pa_s = p.number("leak_conductance_m3_Pa_s", 0.0, Range::non_negative());
  hy.venous_pressure_Pa = p.number("venous_pressure_Pa", 0.0, Range::closed(-1e5, 1e5));
  hy.max_cavity_pressure_Pa = p.number("max_cavity_pressure_Pa", hy.max_cavity_pressure_Pa, Range::positive());
  m.blood_diffusivity_m2_s = p.number("blood_diffusivity_m2_s", m.blood_diffusivity_m2_s, Range::non_negative());
  m.particle_relaxation_s = p.number("particle_relaxation_time_s", m.particle_relaxation_s, Range::positive());
  m.particle_density_kg_m3 = p.number("particle_density_kg_m3", m.particle_density_kg_m3, Range::positive());
  m.gravity_m_s2 = p.vec3("gravity_m_s2", m.gravity_m_s2);
  m.cfl_warning = p.number("cfl_warning", m.cfl_warning, Range::positive());
  m.min_fluid_cells = p.integer("min_fluid_cells", m.min_fluid_cells, Range::closed(1, 1e9));
  m.initial_cavity_pressure_Pa = p.number("initial_cavity_pressure_Pa", 0.0, Range::closed(-1e5, 1e5));
  m.initial_commands.inflow_open = p.number("inflow_open", 1.0, Range::closed(0, 1));
  m.initial_commands.outflow_open = p.number("outflow_open", 1.0, Range::closed(0, 1));
  m.initial_commands.pump_pressure_Pa = p.number("pump_pressure_Pa", 13332.0, Range::closed(0, 1e6));
  const Eigen::Vector3d tip = p.vec3("scope_tip_m", 0.5 * (lo + hi));
  Eigen::Vector3d axis = p.vec3("scope_axis", Eigen::Vector3d::UnitX());
  if (!(axis.norm() > 0)) p.fail("scope_axis", "must be a non-zero direction");
  axis.normalize();
  m.initial_T_world_tip.setIdentity();
  m.initial_T_world_tip.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis).toRotationMatrix();
  m.initial_T_world_tip.translation() = tip;
  return m;
}

std::unique_ptr<DistensionFluid> make_fluid(const std::string& type, const scene::Params& p) {
  if (type != "stable_fluids") p.fail("type", "unknown fluid type '" + type + "' (known: stable_fluids)");
  StableFluidsModel m = read_stable_fluids_model(p);
  const std::string shape = p.choice("cavity_shape", {"ellipsoid", "box"}, "ellipsoid");
  const Eigen::Vector3d lo = p.vec3("domain_min_m"), hi = p.vec3("domain_max_m");
  const CellMask mask = initial_mask(m.grid, shape, lo, hi);
  double fluid = 0;
  for (auto v : mask) fluid += v;
  const double cell_volume = std::pow(m.grid.spacing_m, 3);
  m.hydraulics.rest_volume_m3 = p.number("rest_volume_m3", fluid * cell_volume, Range::non_negative());
  std::unique_ptr<StableFluids> f = std::make_unique<StableFluids>(std::move(m), mask);
  if (p.has("bleeding")) {
    const Params b = p.child("bleeding");
    BleedingSource s;
    s.position_m = b.vec3("position_m");
    s.radius_m = b.number("radius_m", s.radius_m, Range::non_negative());
    s.rate_1_s = b.number("rate_1_s", s.rate_1_s, Range::non_negative());
    b.finish();
    f->add_bleeding_source(s);
  }
  const int particles = p.integer("particle_count", 0, Range::closed(0, 1000000));
  p.finish();
  if (particles > 0) {
    // Debris seeded on a deterministic lattice of fluid-cell centres near the cavity centre.
    const StableFluidsState& st = f->state();
    const Grid& g = f->model().grid;
    Eigen::Matrix3Xd seeds(3, particles);
    int count = 0;
    for (int k = 0; k < g.nz() && count < particles; ++k)
      for (int j = 0; j < g.ny() && count < particles; ++j)
        for (int i = 0; i < g.nx() && count < particles; ++i)
          if (st.cell[g.index(i, j, k)] == 0 && ((i + 2 * j + 3 * k) % 7 == 0)) seeds.col(count++) = g.cell_centre_m(i, j, k);
    seeds.conservativeResize(3, count);
    f->seed_particles(seeds);
  }
  return f;
}

}  // namespace tessera::fluid
