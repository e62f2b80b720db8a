// render::Renderer — off-screen endoscope renderer (OSMesa, OpenGL 4.5 core, no display needed).
//
// Model/state split: the scene's meshes, materials and the camera model are set once (add_mesh,
// set_camera); what a frame changes is poses (set_camera_pose, set_mesh_pose) and, for deforming
// tissue, vertex positions (set_mesh_positions). render() returns three pixel-aligned buffers,
// top row first: RGB colour, camera-frame depth z [m] (+inf where nothing was hit) and the instance id
// of the mesh seen (0 = background), the ground truth for vision tests.
//
// Shading is Phong (Phong, "Illumination for computer generated pictures", CACM 18 (1975)) lit by a
// spotlight at the scope tip pointing along the optical axis: radiance
//   L = albedo·ambient + S(θ)·(d_ref/d)²·(albedo·max(n·l, 0) + k_s·max(r·v, 0)^shininess),
//   S(θ) = cos(θ)^spot_exponent for θ < spot_cutoff_rad, 0 beyond,
// with d the distance from the tip and θ the angle off the optical axis. Lens distortion is applied
// exactly: the pinhole image is rendered on a canvas that covers every ideal pixel the distorted
// image needs, then resampled through CameraModel::undistort_pixel (bilinear for colour, nearest for
// depth and id). The radiance stays in floating point (unclamped) until it is exposed (Exposure:
// gain, saturation at full scale, 8-bit encoding); then the sensor (SensorModel) blurs it and adds
// noise.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "tessera/mesh/tet_mesh.hpp"
#include "tessera/render/camera.hpp"

namespace tessera::render {

struct Texture {
  int width_px = 0, height_px = 0;
  std::vector<std::uint8_t> rgb;  // width × height × 3, top row first
  bool empty() const { return rgb.empty(); }
};

struct Material {
  Eigen::Vector3f albedo_rgb{0.8f, 0.8f, 0.8f};  // in [0, 1]; multiplied by the texture if any
  float specular = 0.2f;
  float shininess = 20.0f;
  Texture texture;
};

struct Lighting {
  float ambient = 0.08f;
  float reference_distance_m = 0.1f;  // distance at which the spot gives unit irradiance
  float spot_cutoff_rad = 1.2f;
  float spot_exponent = 2.0f;
};

// Exposure, the first stage of image formation after the optics: linear radiance × gain, saturated at
// 1, encoded to 8 bits as 255 · v^(1/gamma) (gamma 1: linear; 2.2: the usual camera encoding, ITU-R
// BT.709's transfer is close to it, which keeps the dim far cavity visible next to a near, bright
// wall). With `automatic`, the gain is the one that puts the `percentile` quantile of the frame's
// brightest channel max(R, G, B) (metering the channel that clips first, not the luminance, keeps a
// red tissue's red channel from saturating) at `target` of full scale, so at most 1 − percentile of
// the pixels, the brightest (specular highlights), saturate. It applies to the frame it was metered on
// when the view brightens (no saturated frames from a lagging gain); when the view darkens the log
// gain closes `rise_per_frame` of its gap to the metered one per frame (smoothed, as a camera's
// exposure loop is). Kept within [min_gain, max_gain]; a black frame keeps the gain.
struct Exposure {
  double gain = 1;  // the fixed gain, and the automatic one's start
  double gamma = 1;
  bool automatic = false;
  double percentile = 0.97;
  double target = 0.9;
  double rise_per_frame = 0.5;
  double min_gain = 1e-4, max_gain = 1e4;
};

// Image formation after exposure, applied to the colour image (depth and instance stay exact):
//  1. defocus blur: a Gaussian point-spread function of SD defocus_sigma_px, uniform over the image
//     (the circle of confusion of a thin lens, blur diameter c = A f |z − z_f| / (z (z_f − f)), is
//     taken as constant: the endoscope's working range is small against its depth of field; the
//     Gaussian is the usual PSF model, Pentland, IEEE PAMI 9 (1987) eq. 2);
//  2. sensor noise: additive zero-mean Gaussian of SD noise_sd_levels (8-bit levels) per channel,
//     rounded and saturated to [0, 255], drawn from cv::RNG seeded with `seed` when the model is set
//     (so a frame sequence is reproducible).
// 0 turns a stage off. Blur and noise come from OpenCV (imgproc GaussianBlur, core RNG).
struct SensorModel {
  double defocus_sigma_px = 0;
  double noise_sd_levels = 0;
  std::uint64_t seed = 1;
};

struct Frame {
  int width_px = 0, height_px = 0;
  std::vector<std::uint8_t> rgb;       // 3 bytes per pixel, top row first
  std::vector<float> depth_m;          // camera-frame z, +inf for background
  std::vector<std::uint32_t> instance; // mesh id, 0 for background
  double exposure = 1;                 // the gain this frame was exposed with
  std::size_t index(int u, int v) const { return static_cast<std::size_t>(v) * width_px + u; }
};

// Any one thread at a time may use a Renderer: each call makes its OSMesa context current on the
// calling thread for the call's duration.
class Renderer {
 public:
  // Creates the OSMesa context; Error if OSMesa cannot give a 3.3+ core context.
  explicit Renderer(const CameraModel& camera);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  void set_camera(const CameraModel& camera);
  void set_camera_pose(const Eigen::Isometry3d& T_world_camera);
  void set_lighting(const Lighting& lighting);
  // Error (field "sensor.<name>") on a negative or non-finite value, or a blur over 20 px. Restarts
  // the noise sequence.
  void set_sensor(const SensorModel& sensor);
  // Error (field "exposure.<name>") on a gain or gamma <= 0 or not finite, a percentile, target or
  // rise outside (0, 1], or gains not 0 < min_gain <= max_gain < inf. Restarts at `gain`.
  void set_exposure(const Exposure& exposure);
  void set_clip_range(double near_m, double far_m);

  // Adds a triangle mesh (positions in its own frame, metres) and returns its id (1, 2, ...).
  // uv: 2 × num_vertices texture coordinates, empty when the material has no texture.
  int add_mesh(const mesh::TriMesh& mesh, const Material& material, const Eigen::Matrix2Xd& uv = {});
  void set_mesh_pose(int id, const Eigen::Isometry3d& T_world_mesh);
  // New vertex positions for a deforming surface (same topology); normals are recomputed.
  void set_mesh_positions(int id, const Eigen::Matrix3Xd& positions_m);
  void set_visible(int id, bool visible);
  int num_meshes() const;

  const CameraModel& camera() const;
  Frame render();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Writes an 8-bit RGB PNG (libpng). Error naming the file on failure.
void write_png(const std::filesystem::path& file, int width_px, int height_px,
               const std::vector<std::uint8_t>& rgb);

}  // namespace tessera::render
