// tessera::world::Simulation — a scene's components, built from its scene file and stepped by the
// multi-rate scheduler.
//
// Only the components the scene file names are built. A fluid block with `cavity_wall: tissue` takes
// its domain from the tissue mesh's inner (cavity) surface, which it re-reads from the deformed
// tissue at every fluid step, and its wall pressure forces load the tissue; with the default
// `cavity_wall: domain` the fluid keeps its own analytic domain. The tool, when present, is the
// hysteroscope whose tip the inflow jet leaves from. Each component is stepped by the rate group
// its block names; at a tick where several groups are due, faster groups run first (a haptic-rate
// contact update sees the tissue state of the previous main step, and the main step then consumes
// the contact forces of this tick). Everything is deterministic in lock-step mode: the same scene and
// the same tool commands give bit-identical states (state_hash()).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "tessera/collide/penalty_contact.hpp"
#include "tessera/collide/tool.hpp"
#include "tessera/fluid/distension_fluid.hpp"
#include "tessera/fluid/voxelize.hpp"
#include "tessera/scene/scene_file.hpp"
#include "tessera/sim/scheduler.hpp"
#include "tessera/tissue/deformable_body.hpp"
#include "tessera/world/registry.hpp"

namespace tessera::world {

// Tool–tissue contact as a scene component.
class ContactModel {
 public:
  virtual ~ContactModel() = default;
  virtual void compute(const collide::ToolModel& tool, const collide::ToolState& state,
                       const tissue::DeformableBody& body, collide::ContactResult* out) const = 0;
};

// A tool component: its shape and where it starts.
struct ToolSetup {
  collide::ToolModel model;
  Eigen::Isometry3d T_world_tool_initial = Eigen::Isometry3d::Identity();
};

// The components built before the one being built (nullptr where the scene has none).
struct BuildContext {
  const scene::SceneFile* scene = nullptr;
  tissue::DeformableBody* tissue = nullptr;
  const ToolSetup* tool = nullptr;
};

// Force and torque the environment applies to a tool, expressed in the tool frame (REP-103).
struct ToolWrench {
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_Nm = Eigen::Vector3d::Zero();
  int num_contacts = 0;
  double max_penetration_m = 0.0;
};

class Simulation {
 public:
  Simulation(scene::SceneFile scene, const Registry& registry);
  ~Simulation();

  // Lock-step: advance exactly n main-group periods.
  void step(int n_main_steps);
  sim::TimeNs now_ns() const;
  double main_dt_s() const;
  // Back to the initial state: time 0, tissue at rest, tool at its initial pose.
  void reset();

  // Tool command (world frame). Throws Error (state untouched) if the pose is not finite or its
  // rotation is not orthonormal; the tool moves to it at the next tool update.
  void command_tool_pose(const Eigen::Isometry3d& T_world_tool);
  bool has_tool() const { return tool_ != nullptr; }
  const collide::ToolModel& tool() const;
  const collide::ToolState& tool_state() const;
  ToolWrench tool_wrench() const;

  // Distension fluid commands (forwarded; out-of-range values throw Error). No effect without fluid.
  void command_valves(double inflow_open, double outflow_open);
  void command_pump_pressure(double pressure_Pa);
  const fluid::DistensionFluid* fluid() const { return fluid_.get(); }
  const fluid::FluidStepReport& last_fluid_report() const { return fluid_report_; }

  tissue::DeformableBody* tissue() { return tissue_.get(); }
  const tissue::DeformableBody* tissue() const { return tissue_.get(); }
  const scene::SceneFile& scene() const { return scene_; }
  const sim::Scheduler& scheduler() const { return *scheduler_; }

  // 64-bit digest of every state variable (time, tissue positions/velocities, tool state, forces).
  std::uint64_t state_hash() const;

 private:
  std::unique_ptr<sim::Scheduler> make_scheduler();
  void update_tool(double dt_s);
  void update_contact();
  void update_fluid(double dt_s);
  void apply_tissue_forces();

  scene::SceneFile scene_;
  std::unique_ptr<sim::Scheduler> scheduler_;
  std::unique_ptr<tissue::DeformableBody> tissue_;
  std::unique_ptr<ToolSetup> tool_;
  std::unique_ptr<ContactModel> contact_;
  std::unique_ptr<fluid::DistensionFluid> fluid_;
  bool fluid_wall_from_tissue_ = false;
  fluid::CavitySurface cavity_;          // tissue cavity surface (nodes index the tissue mesh)
  fluid::FluidStepReport fluid_report_;
  Eigen::Matrix3Xd fluid_force_N_;       // wall pressure forces per tissue node

  Eigen::Isometry3d T_world_tool_command_ = Eigen::Isometry3d::Identity();
  collide::ToolState tool_state_;
  collide::ContactResult contact_result_;
};

}  // namespace tessera::world
