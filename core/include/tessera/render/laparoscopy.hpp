// render::LapScene — the laparoscopic box-trainer scene: an endoscope, a trocar (pivot point), a
// cylindrical instrument with a hemispherical tip cap, and a textured tissue board.
//
// Tool frame: origin at the tip point P, the centre of the hemispherical cap, i.e. the end of the
// cylindrical shaft; +z is the instrument axis d̂ pointing from the trocar towards the tip. The shaft
// occupies z ∈ [−length_m, 0], the cap z ∈ [0, diameter/2].
//
// Trocar kinematics (the trocar frame's origin is the pivot, its +z the neutral insertion direction):
//   d̂ = R_y(yaw) R_x(pitch) e_z,  P = pivot + insertion_m · d̂,  R_world_tool = R_world_trocar R_y R_x R_z(roll).
// Roll turns the instrument about its own axis and does not move P.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>

#include "tessera/mesh/tet_mesh.hpp"
#include "tessera/render/renderer.hpp"

namespace tessera::render {

struct InstrumentSpec {
  double diameter_m = 0.005;  // 5 mm and 10 mm shafts are standard
  double length_m = 0.35;
  int segments = 64;          // around the circumference
};

// Shaft plus hemispherical cap, closed at the proximal end, in the tool frame.
mesh::TriMesh make_instrument(const InstrumentSpec& spec);

struct TrocarState {
  double pitch_rad = 0, yaw_rad = 0;
  double insertion_m = 0.1;  // pivot to tip
  double roll_rad = 0;
};

// T_world_tool from the pivot pose and the trocar state.
Eigen::Isometry3d tool_pose(const Eigen::Isometry3d& T_world_trocar, const TrocarState& state);
// The trocar state (with the given roll) that puts the tip at tip_world_m; Error if the tip is at
// the pivot or behind the trocar's insertion half-space.
TrocarState trocar_state_for_tip(const Eigen::Isometry3d& T_world_trocar, const Eigen::Vector3d& tip_world_m,
                                 double roll_rad = 0);
// The trocar state for a commanded tool pose (e.g. from a haptic device): the tip goes to the pose's
// origin (the trocar then fixes the axis, whatever the pose's z axis says), and the roll is the angle
// about that axis from the roll-0 tool x axis to the pose's x axis projected onto the plane normal
// to the axis. Errors as trocar_state_for_tip.
TrocarState trocar_state_for_tool_pose(const Eigen::Isometry3d& T_world_trocar, const Eigen::Isometry3d& T_world_tool);

// A square of side size_m centred on centre_m with normal `normal` (cells × cells quads), uv in
// [0, uv_repeat]² for a tiling texture.
struct TexturedSurface {
  mesh::TriMesh mesh;
  Eigen::Matrix2Xd uv;
};
TexturedSurface make_board(const Eigen::Vector3d& centre_m, const Eigen::Vector3d& normal, double size_m,
                           int cells, double uv_repeat);

// Procedural tissue albedo (pink, with darker vessel-like streaks and mottling), size_px², tileable.
Texture make_tissue_texture(int size_px, std::uint32_t seed);

struct LapSceneSpec {
  CameraModel camera = CameraModel::from_horizontal_fov(640, 480, 70.0 * M_PI / 180);
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_trocar = Eigen::Isometry3d::Identity();
  InstrumentSpec instrument;
  // Tissue board (the seed's ground-truth board inclined at 30°): centre and normal in the world.
  Eigen::Vector3d board_centre_m{0, 0, 0.13};
  Eigen::Vector3d board_normal{0, 0.5, -0.8660254037844386};
  double board_size_m = 0.4;
  std::uint32_t texture_seed = 1;
};

// The seed's geometry with the camera at the world origin looking along +z: trocar 80 mm right,
// 60 mm above and 20 mm in front of the optical centre, inserting towards the board.
LapSceneSpec default_lap_scene(double tool_diameter_m = 0.005);

class LapScene {
 public:
  explicit LapScene(const LapSceneSpec& spec);
  const LapSceneSpec& spec() const { return spec_; }
  Renderer& renderer() { return renderer_; }
  int tool_id() const { return tool_id_; }
  int board_id() const { return board_id_; }

  void set_tool(const TrocarState& state);
  const TrocarState& tool() const { return state_; }
  // Ground truth in the camera frame.
  Eigen::Vector3d tip_camera_m() const;
  Eigen::Vector3d axis_camera() const;
  Eigen::Vector3d trocar_camera_m() const;
  // Where the tip touches the board at the board point b (cap resting on it), as a trocar state.
  TrocarState state_touching_board(const Eigen::Vector3d& board_point_world_m, double roll_rad = 0) const;

  Frame render() { return renderer_.render(); }

 private:
  LapSceneSpec spec_;
  Renderer renderer_;
  int tool_id_ = 0, board_id_ = 0;
  TrocarState state_;
};

}  // namespace tessera::render
