// tessera::fluid::DistensionFluid — what the distension-fluid engine offers to the rest of the toolkit.
//
// The scheduler steps it at its own rate with step(dt_s); between steps the main loop hands it the
// device commands (valves, pump, scope tip pose) and the deformed cavity wall, and reads back the
// cavity pressure, the wall pressure forces, the debris particles and 2-D slices for the renderer.
// All quantities SI, world frame; pressures are gauge (0 = atmosphere).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <string_view>
#include <vector>

#include "tessera/fluid/grid.hpp"
#include "tessera/fluid/hydraulics.hpp"
#include "tessera/mesh/tet_mesh.hpp"

namespace tessera::fluid {

// Per-step diagnostics.
struct FluidStepReport {
  int pressure_iterations = 0;
  double pressure_residual = 0.0;     // ‖continuity residual after‖₂ / ‖before‖₂ (0 when nothing to remove)
  double max_divergence_1_s = 0.0;    // max over fluid cells of |∇_h·u − s| after the projection
  double max_speed_m_s = 0.0;
  double cfl = 0.0;                   // max speed · Δt / h
  double kinetic_energy_J = 0.0;
  double blood_defect = 0.0;          // relative blood-volume error of this step's transport, removed by
                                      // the global mass fixer (0 when there is no blood)
  int fluid_cells = 0;
  std::vector<std::string> warnings;  // the model left its valid range (empty when all is well)
};

// A bleeding vessel: blood concentration source S_c [1/s] in the cells within radius_m of position_m.
struct BleedingSource {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double radius_m = 1e-3;
  double rate_1_s = 1.0;
};

enum class SliceField { kSpeed, kPressure, kBlood };

// A 2-D cut through the grid at cell centres, image-like: value(row, col) = values[row·width + col].
// The slice is normal to `axis`; columns run along the first remaining axis (x for axis z), rows
// along the second. Solid cells have fluid = 0 and value 0.
struct SliceImage {
  int axis = 2;
  int width = 0, height = 0;
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();  // centre of pixel (0, 0)
  double pixel_m = 0.0;
  std::vector<float> values;         // speed [m/s], pressure [Pa] or concentration [-]
  std::vector<std::uint8_t> fluid;
};

class DistensionFluid {
 public:
  virtual ~DistensionFluid() = default;

  virtual std::string_view model_name() const = 0;

  // One fluid step: hydraulics, force, diffuse, advect, project, then blood and debris transport.
  // Throws tessera::Error for a non-positive or non-finite dt_s, or if a field became non-finite.
  virtual FluidStepReport step(double dt_s) = 0;
  // Fluid at rest, initial pressure, no blood, particles at their seeds, time 0.
  virtual void reset() = 0;
  virtual double time_s() const = 0;
  virtual const Grid& grid() const = 0;

  // --- commands --------------------------------------------------------------------------------
  // Valve openings in [0, 1] and pump pressure ≥ 0 [Pa]; out-of-range values throw tessera::Error.
  virtual void set_valves(double inflow_open, double outflow_open) = 0;
  virtual void set_pump_pressure_Pa(double pressure_Pa) = 0;
  // Hysteroscope tip pose: the inflow jet leaves along the tip's +z axis.
  virtual void set_scope_tip(const Eigen::Isometry3d& T_world_tip) = 0;
  // The cavity wall: a closed surface (node positions 3×V, triangles 3×T) and its node velocities
  // (3×V, or empty for a static wall). Re-voxelises the fluid mask; solid cells at the wall move
  // with the interpolated tissue velocity (moving no-slip boundary).
  virtual void set_wall(const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xi& triangles,
                        const Eigen::Matrix3Xd& velocities_m_s) = 0;
  void set_wall(const mesh::TriMesh& surface) { set_wall(surface.positions_m, surface.triangles, Eigen::Matrix3Xd()); }
  virtual void add_bleeding_source(const BleedingSource& source) = 0;
  // Floating tissue fragments: replaces the particle set (positions 3×N) with particles at rest.
  virtual void seed_particles(const Eigen::Matrix3Xd& positions_m) = 0;

  // --- outputs ---------------------------------------------------------------------------------
  virtual const HydraulicsInput& commands() const = 0;        // current valve openings and pump
  virtual const HydraulicsState& hydraulics() const = 0;      // cavity pressure and flows
  virtual double cavity_volume_m3() const = 0;                // lumped distension volume V_cav
  virtual const Eigen::Matrix3Xd& particle_positions_m() const = 0;
  virtual Eigen::Vector3d velocity_m_s(const Eigen::Vector3d& x_m) const = 0;
  virtual double blood_concentration(const Eigen::Vector3d& x_m) const = 0;
  virtual SliceImage slice(SliceField field, int axis, int cell_index) const = 0;
  // The fluid pressure [Pa] on each triangle of a closed wall surface with outward normals
  // (counter-clockwise seen from outside the cavity): P_cav + δp, δp the local dynamic and
  // hydrostatic pressure of the fluid cell next to the triangle (0 where there is none).
  virtual Eigen::VectorXd wall_pressures_Pa(const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xi& triangles) const = 0;
  // Nodal forces [N] (3×V) of those pressures on that surface (pressure_forces_N).
  Eigen::Matrix3Xd wall_forces_N(const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xi& triangles) const;
  Eigen::Matrix3Xd wall_forces_N(const mesh::TriMesh& surface) const { return wall_forces_N(surface.positions_m, surface.triangles); }
};

// Nodal forces [N] (3×V) of per-triangle pressures [Pa] on a surface (positions 3×V, triangles 3×T,
// outward normals): triangle t carries F_t = p_t A_t n̂_t = p_t (b − a) × (c − a) / 2, split equally
// over its three nodes. The load follows the surface: the area vectors are those of `positions_m`.
// Error for a triangle node out of range or a pressure count that is not T.
Eigen::Matrix3Xd pressure_forces_N(const Eigen::VectorXd& pressure_Pa, const Eigen::Matrix3Xd& positions_m,
                                   const Eigen::Matrix3Xi& triangles);

}  // namespace tessera::fluid
