#include "tessera/render/renderer.hpp"

#define GL_GLEXT_PROTOTYPES
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <png.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "tessera/common/error.hpp"

namespace tessera::render {
namespace {

const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position_mesh;
layout(location = 1) in vec3 normal_mesh;
layout(location = 2) in vec2 uv_in;
uniform mat4 T_camera_mesh;   // OpenCV camera frame
uniform mat4 projection;      // camera frame -> clip, from K (see projection_matrix)
out vec3 position_camera;
out vec3 normal_camera;
out vec2 uv;
void main() {
  vec4 p = T_camera_mesh * vec4(position_mesh, 1.0);
  position_camera = p.xyz;
  normal_camera = mat3(T_camera_mesh) * normal_mesh;
  uv = uv_in;
  gl_Position = projection * p;
}
)";

const char* kFragmentShader = R"(#version 330 core
in vec3 position_camera;
in vec3 normal_camera;
in vec2 uv;
uniform vec3 albedo;
uniform float specular;
uniform float shininess;
uniform bool has_texture;
uniform sampler2D albedo_map;
uniform float ambient;
uniform float reference_distance_m;
uniform float cos_spot_cutoff;
uniform float spot_exponent;
uniform uint instance_id;
layout(location = 0) out vec4 color;
layout(location = 1) out float depth_m;
layout(location = 2) out uint instance;
void main() {
  vec3 a = albedo;
  if (has_texture) a *= texture(albedo_map, uv).rgb;
  float d = length(position_camera);
  vec3 l = -position_camera / d;            // towards the light (at the scope tip) = towards the eye
  vec3 n = normalize(normal_camera);
  if (dot(n, l) < 0.0) n = -n;              // two-sided surfaces
  float cos_theta = position_camera.z / d;  // angle off the optical axis
  float spot = cos_theta > cos_spot_cutoff ? pow(cos_theta, spot_exponent) : 0.0;
  float attenuation = (reference_distance_m / d) * (reference_distance_m / d);
  vec3 r = reflect(-l, n);
  vec3 lit = a * max(dot(n, l), 0.0) + vec3(specular * pow(max(dot(r, l), 0.0), shininess));
  color = vec4(max(a * ambient + spot * attenuation * lit, 0.0), 1.0);  // radiance, exposed on the CPU
  depth_m = position_camera.z;
  instance = instance_id;
}
)";

[[noreturn]] void fail(const std::string& message, const std::string& field = "render") {
  throw Error(message, ErrorContext{"", 0, field, -1});
}

GLuint compile(GLenum type, const char* source) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &source, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    fail(std::string("shader compilation failed: ") + log);
  }
  return s;
}

// Camera frame (x right, y down, z forward) -> GL clip space for the pixel convention of
// CameraModel (pixel centres at integers, row 0 on top; see below):
//   x_ndc = 2 (u + ½)/W − 1,  y_ndc = 2 (v + ½)/H − 1,  w_clip = z,
// so image row v is GL row v and the read-back buffer is already top row first (the y flip mirrors
// the winding, which does not matter: faces are not culled).
//   z_ndc = (f + n)/(f − n) − 2 f n / ((f − n) z).
Eigen::Matrix4f projection_matrix(double fx, double fy, double cx, double cy, int w, int h, double n,
                                  double f) {
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  p(0, 0) = 2 * fx / w;
  p(0, 2) = 2 * (cx + 0.5) / w - 1;
  p(1, 1) = 2 * fy / h;
  p(1, 2) = 2 * (cy + 0.5) / h - 1;
  p(2, 2) = (f + n) / (f - n);
  p(2, 3) = -2 * f * n / (f - n);
  p(3, 2) = 1;
  return p.cast<float>();
}

struct GpuMesh {
  mesh::TriMesh mesh;
  Eigen::Matrix2Xd uv;
  Material material;
  Eigen::Isometry3d T_world_mesh = Eigen::Isometry3d::Identity();
  bool visible = true;
  GLuint vao = 0, vbo = 0, ebo = 0, texture = 0;
};

}  // namespace

struct Renderer::Impl {
  CameraModel camera;
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  Lighting lighting;
  SensorModel sensor;
  cv::RNG rng{1};
  Exposure exposure;
  double gain = 1;  // the exposure of the last frame
  double near_m = 0.002, far_m = 5.0;
  OSMesaContext context = nullptr;
  std::vector<std::uint8_t> dummy_buffer = std::vector<std::uint8_t>(4 * 4 * 4);
  GLuint program = 0;
  GLuint fbo = 0, color_rb = 0, depth_rb = 0, zbuf_rb = 0, id_rb = 0;
  int canvas_w = 0, canvas_h = 0;
  double canvas_u0 = 0, canvas_v0 = 0;  // ideal pixel of canvas pixel (0, 0)
  std::vector<float> map_u, map_v;       // per output pixel: ideal canvas coordinates (distortion)
  std::vector<GpuMesh> meshes;

  // An OSMesa context is current on one thread at a time, and a Renderer may be used from another
  // thread than the one that built it (world::Simulation renders on its view thread). So each call
  // that issues GL makes the context current on its own thread for its duration and releases it at
  // the end (OSMesaMakeCurrent(NULL, NULL, ...) is OSMesa's release); a nested call finds it current.
  class Current {
   public:
    explicit Current(Impl& s) : owner_(OSMesaGetCurrentContext() != s.context) {
      if (owner_ && !OSMesaMakeCurrent(s.context, s.dummy_buffer.data(), GL_UNSIGNED_BYTE, 4, 4))
        fail("OSMesaMakeCurrent failed");
    }
    ~Current() {
      if (owner_) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    }
    Current(const Current&) = delete;
    Current& operator=(const Current&) = delete;

   private:
    bool owner_;
  };

  void setup_canvas() {
    camera.validate();
    canvas_u0 = canvas_v0 = 0;
    canvas_w = camera.width_px;
    canvas_h = camera.height_px;
    map_u.clear();
    map_v.clear();
    if (!camera.distortion.is_zero()) {
      const int w = camera.width_px, h = camera.height_px;
      map_u.resize(static_cast<std::size_t>(w) * h);
      map_v.resize(map_u.size());
      double u_lo = 1e300, u_hi = -1e300, v_lo = 1e300, v_hi = -1e300;
      for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u) {
          const Eigen::Vector2d ideal = camera.undistort_pixel({u, v});
          map_u[v * w + u] = static_cast<float>(ideal.x());
          map_v[v * w + u] = static_cast<float>(ideal.y());
          u_lo = std::min(u_lo, ideal.x()), u_hi = std::max(u_hi, ideal.x());
          v_lo = std::min(v_lo, ideal.y()), v_hi = std::max(v_hi, ideal.y());
        }
      canvas_u0 = std::floor(u_lo) - 2;
      canvas_v0 = std::floor(v_lo) - 2;
      canvas_w = static_cast<int>(std::ceil(u_hi) - canvas_u0) + 3;
      canvas_h = static_cast<int>(std::ceil(v_hi) - canvas_v0) + 3;
      if (canvas_w > 4 * w || canvas_h > 4 * h)
        fail("lens distortion needs a pinhole canvas over 4x the image size", "camera.distortion");
      for (std::size_t i = 0; i < map_u.size(); ++i) map_u[i] -= canvas_u0, map_v[i] -= canvas_v0;
    }
    const Current current(*this);
    if (fbo) {
      glDeleteFramebuffers(1, &fbo);
      GLuint rbs[] = {color_rb, depth_rb, zbuf_rb, id_rb};
      glDeleteRenderbuffers(4, rbs);
    }
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    auto attach = [&](GLuint& rb, GLenum format, GLenum point) {
      glGenRenderbuffers(1, &rb);
      glBindRenderbuffer(GL_RENDERBUFFER, rb);
      glRenderbufferStorage(GL_RENDERBUFFER, format, canvas_w, canvas_h);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, point, GL_RENDERBUFFER, rb);
    };
    attach(color_rb, GL_RGBA32F, GL_COLOR_ATTACHMENT0);
    attach(zbuf_rb, GL_R32F, GL_COLOR_ATTACHMENT1);
    attach(id_rb, GL_R32UI, GL_COLOR_ATTACHMENT2);
    attach(depth_rb, GL_DEPTH_COMPONENT24, GL_DEPTH_ATTACHMENT);
    const GLenum buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
    glDrawBuffers(3, buffers);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) fail("framebuffer incomplete");
  }

  GpuMesh& at(int id) {
    if (id < 1 || id > static_cast<int>(meshes.size()))
      throw Error("no mesh with this id", ErrorContext{"", 0, "render.mesh", id});
    return meshes[id - 1];
  }

  void upload(GpuMesh& m) {
    const int n = m.mesh.num_vertices();
    Eigen::Matrix3Xd normals = Eigen::Matrix3Xd::Zero(3, n);
    for (int t = 0; t < m.mesh.num_triangles(); ++t) {
      const Eigen::Vector3i tri = m.mesh.triangles.col(t);
      // Area-weighted vertex normals: the cross product has length 2 × area.
      const Eigen::Vector3d c = (m.mesh.positions_m.col(tri[1]) - m.mesh.positions_m.col(tri[0]))
                                    .cross(m.mesh.positions_m.col(tri[2]) - m.mesh.positions_m.col(tri[0]));
      for (int k = 0; k < 3; ++k) normals.col(tri[k]) += c;
    }
    std::vector<float> data(static_cast<std::size_t>(n) * 8);
    for (int i = 0; i < n; ++i) {
      const double len = normals.col(i).norm();
      const Eigen::Vector3d nn = len > 0 ? Eigen::Vector3d(normals.col(i) / len) : Eigen::Vector3d::UnitZ();
      for (int k = 0; k < 3; ++k) {
        data[8 * i + k] = static_cast<float>(m.mesh.positions_m(k, i));
        data[8 * i + 3 + k] = static_cast<float>(nn[k]);
      }
      data[8 * i + 6] = m.uv.cols() ? static_cast<float>(m.uv(0, i)) : 0.f;
      data[8 * i + 7] = m.uv.cols() ? static_cast<float>(m.uv(1, i)) : 0.f;
    }
    const Current current(*this);
    glBindVertexArray(m.vao);
    glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
    glBufferData(GL_ARRAY_BUFFER, data.size() * sizeof(float), data.data(), GL_DYNAMIC_DRAW);
  }
};

Renderer::Renderer(const CameraModel& camera) : impl_(std::make_unique<Impl>()) {
  const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                         OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  impl_->context = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!impl_->context) fail("OSMesa could not create an OpenGL 3.3 core context");
  const Impl::Current current(*impl_);
  const GLuint vs = compile(GL_VERTEX_SHADER, kVertexShader);
  const GLuint fs = compile(GL_FRAGMENT_SHADER, kFragmentShader);
  impl_->program = glCreateProgram();
  glAttachShader(impl_->program, vs);
  glAttachShader(impl_->program, fs);
  glLinkProgram(impl_->program);
  GLint ok = 0;
  glGetProgramiv(impl_->program, GL_LINK_STATUS, &ok);
  if (!ok) fail("shader program failed to link");
  glDeleteShader(vs);
  glDeleteShader(fs);
  impl_->camera = camera;
  impl_->setup_canvas();
}

Renderer::~Renderer() {
  if (impl_ && impl_->context) OSMesaDestroyContext(impl_->context);
}

void Renderer::set_camera(const CameraModel& camera) {
  impl_->camera = camera;
  impl_->setup_canvas();
}

void Renderer::set_camera_pose(const Eigen::Isometry3d& T_world_camera) {
  if (!T_world_camera.matrix().allFinite()) fail("camera pose is not finite", "render.T_world_camera");
  impl_->T_world_camera = T_world_camera;
}

void Renderer::set_lighting(const Lighting& lighting) { impl_->lighting = lighting; }

void Renderer::set_sensor(const SensorModel& sensor) {
  if (!(sensor.defocus_sigma_px >= 0 && sensor.defocus_sigma_px <= 20))
    fail("defocus blur SD must be in [0, 20] px", "sensor.defocus_sigma_px");
  if (!(sensor.noise_sd_levels >= 0 && std::isfinite(sensor.noise_sd_levels)))
    fail("noise SD must be finite and >= 0", "sensor.noise_sd_levels");
  impl_->sensor = sensor;
  impl_->rng = cv::RNG(sensor.seed);
}

void Renderer::set_exposure(const Exposure& e) {
  if (!(e.gain > 0 && std::isfinite(e.gain))) fail("gain must be finite and > 0", "exposure.gain");
  if (!(e.gamma > 0 && std::isfinite(e.gamma))) fail("gamma must be finite and > 0", "exposure.gamma");
  for (const auto& [value, name] : {std::pair{e.percentile, "percentile"}, {e.target, "target"}, {e.rise_per_frame, "rise_per_frame"}})
    if (!(value > 0 && value <= 1)) fail(std::string(name) + " must be in (0, 1]", std::string("exposure.") + name);
  if (!(e.min_gain > 0 && e.max_gain >= e.min_gain && std::isfinite(e.max_gain)))
    fail("gains must satisfy 0 < min_gain <= max_gain < inf", "exposure.min_gain");
  impl_->exposure = e;
  impl_->gain = e.gain;
}

void Renderer::set_clip_range(double near_m, double far_m) {
  if (!(near_m > 0 && far_m > near_m && std::isfinite(far_m)))
    fail("clip range must satisfy 0 < near < far < inf", "render.clip_range");
  impl_->near_m = near_m;
  impl_->far_m = far_m;
}

int Renderer::add_mesh(const mesh::TriMesh& mesh, const Material& material, const Eigen::Matrix2Xd& uv) {
  const int id = static_cast<int>(impl_->meshes.size()) + 1;
  if (mesh.num_triangles() == 0 || !mesh.positions_m.allFinite())
    throw Error("mesh is empty or has non-finite positions", ErrorContext{"", 0, "render.mesh", id});
  if (mesh.triangles.size() && (mesh.triangles.minCoeff() < 0 || mesh.triangles.maxCoeff() >= mesh.num_vertices()))
    throw Error("triangle index out of range", ErrorContext{"", 0, "render.mesh", id});
  if (uv.cols() != 0 && uv.cols() != mesh.num_vertices())
    throw Error("uv must have one column per vertex", ErrorContext{"", 0, "render.mesh.uv", id});
  if (!material.texture.empty() &&
      (material.texture.width_px <= 0 || material.texture.height_px <= 0 ||
       material.texture.rgb.size() != static_cast<std::size_t>(material.texture.width_px) * material.texture.height_px * 3))
    throw Error("texture size does not match its pixel data", ErrorContext{"", 0, "render.mesh.texture", id});
  GpuMesh m;
  m.mesh = mesh;
  m.uv = uv;
  m.material = material;
  const Impl::Current current(*impl_);
  glGenVertexArrays(1, &m.vao);
  glGenBuffers(1, &m.vbo);
  glGenBuffers(1, &m.ebo);
  glBindVertexArray(m.vao);
  glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 8 * sizeof(float), reinterpret_cast<void*>(0));
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 8 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, 8 * sizeof(float), reinterpret_cast<void*>(6 * sizeof(float)));
  const Eigen::Matrix<unsigned, 3, Eigen::Dynamic> idx = mesh.triangles.cast<unsigned>();
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.ebo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, idx.size() * sizeof(unsigned), idx.data(), GL_STATIC_DRAW);
  if (!material.texture.empty()) {
    glGenTextures(1, &m.texture);
    glBindTexture(GL_TEXTURE_2D, m.texture);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, material.texture.width_px, material.texture.height_px, 0, GL_RGB,
                 GL_UNSIGNED_BYTE, material.texture.rgb.data());
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
  }
  impl_->meshes.push_back(m);
  impl_->upload(impl_->meshes.back());
  return id;
}

void Renderer::set_mesh_pose(int id, const Eigen::Isometry3d& T_world_mesh) {
  if (!T_world_mesh.matrix().allFinite())
    throw Error("mesh pose is not finite", ErrorContext{"", 0, "render.T_world_mesh", id});
  impl_->at(id).T_world_mesh = T_world_mesh;
}

void Renderer::set_mesh_positions(int id, const Eigen::Matrix3Xd& positions_m) {
  GpuMesh& m = impl_->at(id);
  if (positions_m.cols() != m.mesh.num_vertices() || !positions_m.allFinite())
    throw Error("new positions must be finite, one column per vertex", ErrorContext{"", 0, "render.mesh.positions_m", id});
  m.mesh.positions_m = positions_m;
  impl_->upload(m);
}

void Renderer::set_visible(int id, bool visible) { impl_->at(id).visible = visible; }
int Renderer::num_meshes() const { return static_cast<int>(impl_->meshes.size()); }
const CameraModel& Renderer::camera() const { return impl_->camera; }

Frame Renderer::render() {
  Impl& s = *impl_;
  const Impl::Current current(s);
  glBindFramebuffer(GL_FRAMEBUFFER, s.fbo);
  glViewport(0, 0, s.canvas_w, s.canvas_h);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  const float black[] = {0, 0, 0, 1}, inf[] = {std::numeric_limits<float>::infinity(), 0, 0, 0};
  const GLuint zero[] = {0, 0, 0, 0};
  const float one = 1.0f;
  glClearBufferfv(GL_COLOR, 0, black);
  glClearBufferfv(GL_COLOR, 1, inf);
  glClearBufferuiv(GL_COLOR, 2, zero);
  glClearBufferfv(GL_DEPTH, 0, &one);
  glUseProgram(s.program);
  const CameraModel& c = s.camera;
  const Eigen::Matrix4f proj = projection_matrix(c.fx_px, c.fy_px, c.cx_px - s.canvas_u0, c.cy_px - s.canvas_v0,
                                                 s.canvas_w, s.canvas_h, s.near_m, s.far_m);
  auto loc = [&](const char* name) { return glGetUniformLocation(s.program, name); };
  glUniformMatrix4fv(loc("projection"), 1, GL_FALSE, proj.data());
  glUniform1f(loc("ambient"), s.lighting.ambient);
  glUniform1f(loc("reference_distance_m"), s.lighting.reference_distance_m);
  glUniform1f(loc("cos_spot_cutoff"), std::cos(s.lighting.spot_cutoff_rad));
  glUniform1f(loc("spot_exponent"), s.lighting.spot_exponent);
  glUniform1i(loc("albedo_map"), 0);
  const Eigen::Isometry3d T_camera_world = s.T_world_camera.inverse();
  for (std::size_t i = 0; i < s.meshes.size(); ++i) {
    const GpuMesh& m = s.meshes[i];
    if (!m.visible) continue;
    const Eigen::Matrix4f T = (T_camera_world * m.T_world_mesh).matrix().cast<float>();
    glUniformMatrix4fv(loc("T_camera_mesh"), 1, GL_FALSE, T.data());
    glUniform3fv(loc("albedo"), 1, m.material.albedo_rgb.data());
    glUniform1f(loc("specular"), m.material.specular);
    glUniform1f(loc("shininess"), m.material.shininess);
    glUniform1i(loc("has_texture"), m.texture != 0);
    glUniform1ui(loc("instance_id"), static_cast<GLuint>(i + 1));
    if (m.texture) {
      glActiveTexture(GL_TEXTURE0);
      glBindTexture(GL_TEXTURE_2D, m.texture);
    }
    glBindVertexArray(m.vao);
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(m.mesh.triangles.size()), GL_UNSIGNED_INT, nullptr);
  }
  const std::size_t n = static_cast<std::size_t>(s.canvas_w) * s.canvas_h;
  std::vector<float> rgba(4 * n);
  std::vector<float> z(n);
  std::vector<std::uint32_t> id(n);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, s.canvas_w, s.canvas_h, GL_RGBA, GL_FLOAT, rgba.data());
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  glReadPixels(0, 0, s.canvas_w, s.canvas_h, GL_RED, GL_FLOAT, z.data());
  glReadBuffer(GL_COLOR_ATTACHMENT2);
  glReadPixels(0, 0, s.canvas_w, s.canvas_h, GL_RED_INTEGER, GL_UNSIGNED_INT, id.data());
  if (glGetError() != GL_NO_ERROR) fail("OpenGL error during rendering");

  Frame f;
  f.width_px = c.width_px;
  f.height_px = c.height_px;
  const std::size_t pixels = static_cast<std::size_t>(f.width_px) * f.height_px;
  std::vector<float> radiance(3 * pixels);  // linear, unclamped
  f.depth_m.resize(pixels);
  f.instance.resize(pixels);
  auto gl_index = [&](int x, int y) { return static_cast<std::size_t>(y) * s.canvas_w + x; };
  for (int v = 0; v < f.height_px; ++v)
    for (int u = 0; u < f.width_px; ++u) {
      const std::size_t o = f.index(u, v);
      if (s.map_u.empty()) {
        const std::size_t g = gl_index(u, v);
        for (int k = 0; k < 3; ++k) radiance[3 * o + k] = rgba[4 * g + k];
        f.depth_m[o] = z[g];
        f.instance[o] = id[g];
        continue;
      }
      const double x = s.map_u[o], y = s.map_v[o];
      const int x0 = std::clamp(static_cast<int>(std::floor(x)), 0, s.canvas_w - 2);
      const int y0 = std::clamp(static_cast<int>(std::floor(y)), 0, s.canvas_h - 2);
      const double ax = x - x0, ay = y - y0;
      for (int k = 0; k < 3; ++k)
        radiance[3 * o + k] = static_cast<float>(
            (1 - ax) * (1 - ay) * rgba[4 * gl_index(x0, y0) + k] + ax * (1 - ay) * rgba[4 * gl_index(x0 + 1, y0) + k] +
            (1 - ax) * ay * rgba[4 * gl_index(x0, y0 + 1) + k] + ax * ay * rgba[4 * gl_index(x0 + 1, y0 + 1) + k]);
      const std::size_t g = gl_index(std::clamp(static_cast<int>(std::lround(x)), 0, s.canvas_w - 1),
                                     std::clamp(static_cast<int>(std::lround(y)), 0, s.canvas_h - 1));
      f.depth_m[o] = z[g];
      f.instance[o] = id[g];
    }
  const Exposure& ae = s.exposure;
  if (ae.automatic) {
    std::vector<float> brightest(pixels);
    for (std::size_t o = 0; o < pixels; ++o)
      brightest[o] = std::max({radiance[3 * o], radiance[3 * o + 1], radiance[3 * o + 2]});
    const std::size_t q = std::min(pixels - 1, static_cast<std::size_t>(ae.percentile * static_cast<double>(pixels)));
    std::nth_element(brightest.begin(), brightest.begin() + static_cast<std::ptrdiff_t>(q), brightest.end());
    if (brightest[q] > 0) {
      const double metered = std::clamp(ae.target / brightest[q], ae.min_gain, ae.max_gain);
      s.gain = metered <= s.gain ? metered : s.gain * std::pow(metered / s.gain, ae.rise_per_frame);
    }
  }
  f.exposure = s.gain;
  f.rgb.resize(3 * pixels);
  for (std::size_t i = 0; i < f.rgb.size(); ++i) {
    const double exposed = std::min(1.0, s.gain * radiance[i]);
    f.rgb[i] = static_cast<std::uint8_t>(std::lround(255 * (ae.gamma == 1 ? exposed : std::pow(exposed, 1 / ae.gamma))));
  }
  cv::Mat img(f.height_px, f.width_px, CV_8UC3, f.rgb.data());  // wraps f.rgb, edited in place
  if (s.sensor.defocus_sigma_px > 0) cv::GaussianBlur(img, img, {0, 0}, s.sensor.defocus_sigma_px);
  if (s.sensor.noise_sd_levels > 0) {
    cv::Mat noisy(img.size(), CV_32FC3);
    s.rng.fill(noisy, cv::RNG::NORMAL, 0.0, s.sensor.noise_sd_levels);
    cv::Mat sum;
    img.convertTo(sum, CV_32FC3);
    sum += noisy;
    sum.convertTo(img, CV_8UC3);  // rounds and saturates to [0, 255]
  }
  return f;
}

void write_png(const std::filesystem::path& file, int width_px, int height_px, const std::vector<std::uint8_t>& rgb) {
  if (width_px <= 0 || height_px <= 0 || rgb.size() != static_cast<std::size_t>(width_px) * height_px * 3)
    throw Error("image size does not match its pixel data", ErrorContext{file.string(), 0, "rgb", -1});
  std::FILE* out = std::fopen(file.c_str(), "wb");
  if (!out) throw Error("cannot open for writing", ErrorContext{file.string(), 0, "", -1});
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(out);
    throw Error("libpng failed to write the image", ErrorContext{file.string(), 0, "", -1});
  }
  png_init_io(png, out);
  png_set_IHDR(png, info, width_px, height_px, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < height_px; ++y)
    png_write_row(png, const_cast<png_bytep>(rgb.data() + static_cast<std::size_t>(y) * width_px * 3));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fclose(out) != 0) throw Error("error closing the written image", ErrorContext{file.string(), 0, "", -1});
}

}  // namespace tessera::render
