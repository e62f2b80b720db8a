#include "tessera/render/laparoscopy.hpp"

#include <cmath>
#include <random>

#include "tessera/common/error.hpp"

namespace tessera::render {

mesh::TriMesh make_instrument(const InstrumentSpec& spec) {
  if (!(spec.diameter_m > 0 && spec.length_m > spec.diameter_m && spec.segments >= 8))
    throw Error("instrument needs diameter > 0, length > diameter and >= 8 segments",
                ErrorContext{"", 0, "instrument", -1});
  const double r = 0.5 * spec.diameter_m;
  const int n = spec.segments, cap_rings = n / 4;
  mesh::TriMesh m;
  // Rings from the proximal end (z = −length) through z = 0 and up the cap; then the apex and the
  // proximal centre.
  const int rings = 2 + cap_rings - 1;  // proximal, z = 0, cap rings at polar angles below the apex
  m.positions_m.resize(3, rings * n + 2);
  auto ring = [&](int k, double z, double radius) {
    for (int i = 0; i < n; ++i) {
      const double phi = 2 * M_PI * i / n;
      m.positions_m.col(k * n + i) << radius * std::cos(phi), radius * std::sin(phi), z;
    }
  };
  ring(0, -spec.length_m, r);
  ring(1, 0.0, r);
  for (int k = 1; k < cap_rings; ++k) {
    const double a = 0.5 * M_PI * k / cap_rings;  // elevation of the cap ring
    ring(1 + k, r * std::sin(a), r * std::cos(a));
  }
  const int apex = rings * n, base = rings * n + 1;
  m.positions_m.col(apex) << 0, 0, r;
  m.positions_m.col(base) << 0, 0, -spec.length_m;
  std::vector<Eigen::Vector3i> tris;
  for (int k = 0; k + 1 < rings; ++k)
    for (int i = 0; i < n; ++i) {
      const int a = k * n + i, b = k * n + (i + 1) % n, c = (k + 1) * n + i, d = (k + 1) * n + (i + 1) % n;
      tris.push_back({a, b, d});
      tris.push_back({a, d, c});
    }
  for (int i = 0; i < n; ++i) {
    tris.push_back({(rings - 1) * n + i, (rings - 1) * n + (i + 1) % n, apex});
    tris.push_back({(i + 1) % n, i, base});
  }
  m.triangles.resize(3, static_cast<int>(tris.size()));
  for (std::size_t t = 0; t < tris.size(); ++t) m.triangles.col(static_cast<int>(t)) = tris[t];
  return m;
}

Eigen::Isometry3d tool_pose(const Eigen::Isometry3d& T_world_trocar, const TrocarState& s) {
  if (!(std::isfinite(s.pitch_rad) && std::isfinite(s.yaw_rad) && std::isfinite(s.roll_rad) &&
        std::isfinite(s.insertion_m)))
    throw Error("trocar state must be finite", ErrorContext{"", 0, "trocar_state", -1});
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(s.yaw_rad, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(s.pitch_rad, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(s.roll_rad, Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  Eigen::Isometry3d T_trocar_tool = Eigen::Isometry3d::Identity();
  T_trocar_tool.linear() = R;
  T_trocar_tool.translation() = s.insertion_m * R.col(2);
  return T_world_trocar * T_trocar_tool;
}

TrocarState trocar_state_for_tip(const Eigen::Isometry3d& T_world_trocar, const Eigen::Vector3d& tip_world_m,
                                 double roll_rad) {
  const Eigen::Vector3d p = T_world_trocar.inverse() * tip_world_m;
  const double len = p.norm();
  if (!(len > 1e-9) || p.z() <= 0)
    throw Error("tip must lie in front of the trocar", ErrorContext{"", 0, "tip_world_m", -1});
  const Eigen::Vector3d d = p / len;  // = (cos p · sin y, −sin p, cos p · cos y)
  TrocarState s;
  s.pitch_rad = std::asin(-d.y());
  s.yaw_rad = std::atan2(d.x(), d.z());
  s.insertion_m = len;
  s.roll_rad = roll_rad;
  return s;
}

TrocarState trocar_state_for_tool_pose(const Eigen::Isometry3d& T_world_trocar, const Eigen::Isometry3d& T_world_tool) {
  if (!T_world_tool.matrix().allFinite()) throw Error("tool pose must be finite", ErrorContext{"", 0, "tool_pose", -1});
  TrocarState s = trocar_state_for_tip(T_world_trocar, T_world_tool.translation(), 0.0);
  const Eigen::Matrix3d R0 = tool_pose(T_world_trocar, s).linear();
  // Pose x axis in the roll-0 tool frame; its angle in that frame's x–y plane is the roll.
  const Eigen::Vector3d x = R0.transpose() * T_world_tool.linear().col(0);
  s.roll_rad = std::atan2(x.y(), x.x());
  return s;
}

TexturedSurface make_board(const Eigen::Vector3d& centre_m, const Eigen::Vector3d& normal, double size_m, int cells,
                           double uv_repeat) {
  if (!(normal.norm() > 0 && size_m > 0 && cells >= 1))
    throw Error("board needs a nonzero normal, positive size and >= 1 cell", ErrorContext{"", 0, "board", -1});
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d a = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = (a - a.dot(n) * n).normalized();
  const Eigen::Vector3d e2 = n.cross(e1);
  TexturedSurface s;
  const int k = cells + 1;
  s.mesh.positions_m.resize(3, k * k);
  s.uv.resize(2, k * k);
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) {
      const double a = static_cast<double>(i) / cells - 0.5, b = static_cast<double>(j) / cells - 0.5;
      s.mesh.positions_m.col(j * k + i) = centre_m + size_m * (a * e1 + b * e2);
      s.uv.col(j * k + i) << (a + 0.5) * uv_repeat, (b + 0.5) * uv_repeat;
    }
  s.mesh.triangles.resize(3, 2 * cells * cells);
  int t = 0;
  for (int j = 0; j < cells; ++j)
    for (int i = 0; i < cells; ++i) {
      const int a = j * k + i;
      s.mesh.triangles.col(t++) << a, a + 1, a + k + 1;
      s.mesh.triangles.col(t++) << a, a + k + 1, a + k;
    }
  return s;
}

Texture make_tissue_texture(int size_px, std::uint32_t seed) {
  if (size_px < 8 || size_px > 4096) throw Error("texture size must be in [8, 4096]", ErrorContext{"", 0, "texture", -1});
  // Sum of random periodic waves (tileable by construction: integer wave numbers) for the mottling,
  // and thin dark ridges |sin| for vessels.
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> phase(0, 2 * M_PI);
  std::uniform_int_distribution<int> wave(1, 9);
  struct Wave { int kx, ky; double ph, amp; };
  std::vector<Wave> mottle, vessels;
  for (int i = 0; i < 12; ++i) mottle.push_back({wave(rng), wave(rng), phase(rng), 0.5 / (1 + i % 4)});
  for (int i = 0; i < 4; ++i) vessels.push_back({wave(rng) - 5, wave(rng), phase(rng), 1.0});
  Texture t;
  t.width_px = t.height_px = size_px;
  t.rgb.resize(static_cast<std::size_t>(size_px) * size_px * 3);
  for (int y = 0; y < size_px; ++y)
    for (int x = 0; x < size_px; ++x) {
      const double u = 2 * M_PI * x / size_px, v = 2 * M_PI * y / size_px;
      double m = 0;
      for (const Wave& w : mottle) m += w.amp * std::sin(w.kx * u + w.ky * v + w.ph);
      double vessel = 0;
      for (const Wave& w : vessels) vessel = std::max(vessel, std::pow(std::abs(std::cos(w.kx * u + w.ky * v + w.ph)), 60.0));
      const double shade = 0.85 + 0.08 * m;
      const double r = shade * (0.92 - 0.35 * vessel), g = shade * (0.45 - 0.25 * vessel), b = shade * (0.42 - 0.15 * vessel);
      const std::size_t o = 3 * (static_cast<std::size_t>(y) * size_px + x);
      t.rgb[o] = static_cast<std::uint8_t>(std::lround(255 * std::clamp(r, 0.0, 1.0)));
      t.rgb[o + 1] = static_cast<std::uint8_t>(std::lround(255 * std::clamp(g, 0.0, 1.0)));
      t.rgb[o + 2] = static_cast<std::uint8_t>(std::lround(255 * std::clamp(b, 0.0, 1.0)));
    }
  return t;
}

LapSceneSpec default_lap_scene(double tool_diameter_m) {
  LapSceneSpec s;
  s.instrument.diameter_m = tool_diameter_m;
  const Eigen::Vector3d pivot(0.08, -0.06, 0.02), aim(0.0, 0.0, 0.12);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d z = (aim - pivot).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
  T.linear() << x, z.cross(x), z;
  T.translation() = pivot;
  s.T_world_trocar = T;
  return s;
}

LapScene::LapScene(const LapSceneSpec& spec) : spec_(spec), renderer_(spec.camera) {
  renderer_.set_camera_pose(spec.T_world_camera);
  renderer_.set_clip_range(0.002, 2.0);
  Material metal;
  metal.albedo_rgb = {0.62f, 0.62f, 0.64f};
  metal.specular = 0.35f;
  metal.shininess = 30.0f;
  tool_id_ = renderer_.add_mesh(make_instrument(spec.instrument), metal);
  const TexturedSurface board = make_board(spec.board_centre_m, spec.board_normal, spec.board_size_m, 4, 4.0);
  Material tissue;
  tissue.albedo_rgb = {1.0f, 1.0f, 1.0f};
  tissue.specular = 0.08f;
  tissue.shininess = 12.0f;
  tissue.texture = make_tissue_texture(256, spec.texture_seed);
  board_id_ = renderer_.add_mesh(board.mesh, tissue, board.uv);
  set_tool(state_);
}

void LapScene::set_tool(const TrocarState& state) {
  renderer_.set_mesh_pose(tool_id_, tool_pose(spec_.T_world_trocar, state));
  state_ = state;
}

Eigen::Vector3d LapScene::tip_camera_m() const {
  return spec_.T_world_camera.inverse() * tool_pose(spec_.T_world_trocar, state_).translation();
}

Eigen::Vector3d LapScene::axis_camera() const {
  return spec_.T_world_camera.linear().transpose() * tool_pose(spec_.T_world_trocar, state_).linear().col(2);
}

Eigen::Vector3d LapScene::trocar_camera_m() const {
  return spec_.T_world_camera.inverse() * spec_.T_world_trocar.translation();
}

TrocarState LapScene::state_touching_board(const Eigen::Vector3d& board_point_world_m, double roll_rad) const {
  // The cap (radius r) rests on the board: its centre is r above the board along the normal that
  // faces the trocar.
  Eigen::Vector3d n = spec_.board_normal.normalized();
  if (n.dot(spec_.T_world_trocar.translation() - board_point_world_m) < 0) n = -n;
  return trocar_state_for_tip(spec_.T_world_trocar, board_point_world_m + 0.5 * spec_.instrument.diameter_m * n,
                              roll_rad);
}

}  // namespace tessera::render
