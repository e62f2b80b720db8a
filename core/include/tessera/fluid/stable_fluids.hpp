// tessera::fluid::StableFluids — grid Navier–Stokes for the distension liquid in the uterine cavity.
//
// The paper's four steps per fluid step (Harders et al., "A Flexible Framework for Highly-Modular
// Surgical Simulation Systems", ISBMS 2006, §3) realised as Stam's Stable Fluids (SIGGRAPH 1999):
//   1. force      u¹ = uⁿ + Δt f            (inflow jet: Dirichlet velocity (Q_in/A_in) n̂ in the port)
//   2. diffuse    (I − νΔt ∇²_h) u² = u¹     (backward Euler, spec eq. §3.3.2)
//   3. advect     u³(x) = u²(x − Δt u²(x))   (semi-Lagrangian, Euler or RK2 back-trace; optional
//                                             MacCormack correction, Selle et al. 2008)
//   4. project    ∇²_h q = ∇_h·u³ − s,  uⁿ⁺¹ = u³ − ∇_h q,  q = Δt p/ρ   (spec §3.3.4)
// on a MAC grid (grid.hpp) with no-slip (or free-slip) walls at solid cells, which carry the wall
// velocity (moving boundary). s is the volumetric source of the ports, s = Q_in/V_in in the inflow
// cells and −Q_out/V_out in the outflow cells, with the lumped hydraulics (hydraulics.hpp) giving
// Q_in, Q_out; the mismatch Q_in − Q_out is the wall's distension and is spread uniformly over each
// connected fluid region (mean of the right-hand side removed, spec §3.4), which also makes the
// Neumann problem solvable. Blood concentration c obeys ∂c/∂t + u·∇c = κ∇²c + S_c; debris particles
// follow dv/dt = (u − v)/τ_p + g (1 − ρ/ρ_p).
//
// Parallel scheme (spec §3.6): the z-range is cut into one horizontal slab per thread with near equal
// fluid-cell counts; every stage reads level-t arrays and writes only its slab of the level-t+Δt
// arrays (double buffers), with a join (the Meeting Point) after each stage and each Jacobi sweep.
// Jacobi and red-black Gauss–Seidel are bitwise independent of the thread count, and so is PCG
// (Eigen's, serial); sums (region means, energy, blood volume) run serially in cell order, so every
// field and diagnostic is identical for any number of threads. On a machine whose cores are shared
// with other busy threads, OpenMP's spinning joins make threads > 1 slower than 1 (see the bench);
// OMP_WAIT_POLICY=PASSIVE avoids the spinning.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <functional>
#include <memory>
#include <vector>

#include "tessera/fluid/distension_fluid.hpp"
#include "tessera/fluid/grid.hpp"
#include "tessera/fluid/hydraulics.hpp"
#include "tessera/fluid/voxelize.hpp"

namespace tessera::fluid {

// Linear solver of the diffusion and the pressure systems: the speed/accuracy knob.
enum class LinearSolver {
  kJacobi,      // fixed number of (damped, ω = 6/7 for pressure) Jacobi sweeps; cheap, deterministic
  kRedBlackGS,  // fixed number of red-black Gauss–Seidel/SOR sweeps (two half-sweeps with a join)
  kPCG,         // Eigen conjugate gradient to a relative tolerance (IC(0) for pressure, Jacobi for diffusion)
};

struct SolverSettings {
  LinearSolver solver = LinearSolver::kJacobi;
  int iterations = 20;       // sweeps (Jacobi/GS) or the iteration cap (PCG)
  double tolerance = 1e-6;   // PCG relative residual
  double relaxation = 1.0;   // red-black sweeps: SOR factor ω ∈ (0, 2), 1 = Gauss–Seidel
};

enum class Advection { kSemiLagrangian, kMacCormack };
enum class Backtrace { kEuler, kRK2 };
enum class WallSlip { kNoSlip, kFreeSlip };

// Immutable parameters (like mjModel).
struct StableFluidsModel {
  Grid grid;
  double density_kg_m3 = 1000.0;      // saline
  double viscosity_Pa_s = 1.0e-3;     // μ
  SolverSettings diffusion{LinearSolver::kJacobi, 10, 1e-6};
  SolverSettings pressure{LinearSolver::kJacobi, 40, 1e-6};
  Advection advection = Advection::kSemiLagrangian;
  Backtrace backtrace = Backtrace::kEuler;
  bool intermediate_projection = false;  // Stam 2003: also project between diffusion and advection
  // Incremental pressure correction (Goda 1979; Guermond, Minev & Shen 2006, "An overview of
  // projection methods for incompressible flows", eq. 3.8): the force step also applies the last
  // pressure gradient, −Δt∇pⁿ/ρ, and the projection solves for the increment. Without it the split
  // scheme's steady state carries a wall slip of order (1 + H²/(12νΔt))⁻¹ U (≈ 10 % in a channel at
  // νΔt/h² = 2.5, < 0.5 % for saline in a 1 cm cavity at 30 ms); with it a steady flow is a fixed
  // point of the step for any Δt. Off by default: advecting the old pressure gradient at CFL ≫ 1 can
  // feed energy into the flow, while plain projection never increases the kinetic energy.
  bool incremental_pressure = false;
  WallSlip wall = WallSlip::kNoSlip;
  // Grid-box faces normal to axis a are free-slip instead of `wall` (2-D cases: nz = 1, slip z).
  std::array<bool, 3> slip_box_faces{false, false, false};
  int threads = 1;                    // slabs / OpenMP threads
  // Ports at the hysteroscope tip (tip frame: jet along +z). Cells within the radius are port cells.
  double inflow_radius_m = 1.0e-3;    // inner sheath channel
  double outflow_radius_m = 1.5e-3;   // outer sheath holes
  double outflow_offset_m = 3.0e-3;   // outflow holes behind the tip along −z_tip
  HydraulicsModel hydraulics;
  double blood_diffusivity_m2_s = 1.0e-9;  // κ
  double particle_relaxation_s = 0.02;     // τ_p
  double particle_density_kg_m3 = 1050.0;  // ρ_p (tissue)
  // Gravity: buoyancy of the particles and the hydrostatic pressure ρ g·(x − x̄) about the cavity's
  // centroid x̄ (in pressure_Pa and the wall forces). The fluid step does not add it as a force: a
  // uniform body force is a pure gradient that the projection absorbs exactly.
  Eigen::Vector3d gravity_m_s2{0.0, 0.0, -9.81};
  double cfl_warning = 10.0;               // warn when u_max Δt/h exceeds this
  int min_fluid_cells = 8;                 // warn when the cavity has collapsed below this
  double initial_cavity_pressure_Pa = 0.0; // P_cav after reset()
  HydraulicsInput initial_commands;        // valves and pump after construction
  Eigen::Isometry3d initial_T_world_tip = Eigen::Isometry3d::Identity();

  double kinematic_viscosity_m2_s() const { return viscosity_Pa_s / density_kg_m3; }
};

// Throws tessera::Error naming the offending field.
void validate(const StableFluidsModel& model);

// What a step changes (like mjData). Arrays are padded (Grid::padded_size()).
struct StableFluidsState {
  std::vector<std::uint8_t> cell;                   // 0 fluid, 1 no-slip wall, 2 free-slip wall
  std::array<std::vector<double>, 3> wall_velocity_m_s;  // per cell, used in solid cells
  std::array<std::vector<double>, 3> velocity_m_s;  // MAC face velocities, level n
  std::vector<double> q_m2_s;                       // Δt p/ρ of the last projection
  std::vector<double> pressure_Pa;                  // P_cav + ρ (q − q̄)/Δt + ρ g·(x − x̄), fluid cells
  std::vector<double> blood;                        // concentration, fluid cells
  std::vector<double> source_1_s;                   // s of the last step incl. the distension share
  Eigen::Matrix3Xd particle_positions_m, particle_velocities_m_s, particle_seeds_m;
  std::vector<BleedingSource> bleeding;
  HydraulicsInput commands;
  HydraulicsState hydraulics;
  Eigen::Isometry3d T_world_tip = Eigen::Isometry3d::Identity();
  double time_s = 0.0;
  double last_dt_s = 0.0;                           // Δt of the last step (scales q = Δt p/ρ)
};

class StableFluids final : public DistensionFluid {
 public:
  // `mask` (dense, Grid::dense_index) marks the fluid cells.
  StableFluids(StableFluidsModel model, const CellMask& mask);
  ~StableFluids() override;

  std::string_view model_name() const override { return "stable_fluids"; }
  FluidStepReport step(double dt_s) override;
  void reset() override;
  double time_s() const override { return state_.time_s; }
  const Grid& grid() const override { return model_.grid; }

  void set_valves(double inflow_open, double outflow_open) override;
  void set_pump_pressure_Pa(double pressure_Pa) override;
  void set_scope_tip(const Eigen::Isometry3d& T_world_tip) override;
  using DistensionFluid::set_wall;
  void set_wall(const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xi& triangles,
                const Eigen::Matrix3Xd& velocities_m_s) override;
  void add_bleeding_source(const BleedingSource& source) override;
  void seed_particles(const Eigen::Matrix3Xd& positions_m) override;

  const HydraulicsInput& commands() const override { return state_.commands; }
  const HydraulicsState& hydraulics() const override { return state_.hydraulics; }
  double cavity_volume_m3() const override;
  const Eigen::Matrix3Xd& particle_positions_m() const override { return state_.particle_positions_m; }
  Eigen::Vector3d velocity_m_s(const Eigen::Vector3d& x_m) const override;
  double blood_concentration(const Eigen::Vector3d& x_m) const override;
  SliceImage slice(SliceField field, int axis, int cell_index) const override;
  Eigen::VectorXd wall_pressures_Pa(const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xi& triangles) const override;

  // --- for tests, benchmarks and custom set-ups --------------------------------------------------
  const StableFluidsModel& model() const { return model_; }
  const StableFluidsState& state() const { return state_; }
  // New fluid mask (dense); velocities in cells that become solid are dropped.
  void set_mask(const CellMask& mask);
  // Wall velocity of solid cell (i, j, k) (a moving lid, an inflow wall); takes effect at once.
  void set_wall_velocity(int i, int j, int k, const Eigen::Vector3d& velocity_m_s);
  // Sets the face velocities from a world-frame field sampled at face centres (walls re-applied).
  void set_velocity(const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& field_m_s);
  // Sets the blood concentration of the fluid cells from a field sampled at cell centres.
  void set_blood(const std::function<double(const Eigen::Vector3d&)>& concentration);
  // Σ c h³ over the fluid cells [m³ of blood-equivalent volume].
  double blood_volume_m3() const;
  // The individual stages (step() runs them in order); project() returns its report fields.
  void diffuse(double dt_s);
  void advect(double dt_s);
  FluidStepReport project(double dt_s);
  // Max |∇_h·u − s| over fluid cells for the current velocity (s of the last step).
  double max_divergence_1_s() const;
  int fluid_cell_count() const;

  struct Work;  // topology, scratch buffers and solver caches (opaque)

 private:
  StableFluidsModel model_;
  StableFluidsState state_;
  std::unique_ptr<Work> work_;
};

}  // namespace tessera::fluid
