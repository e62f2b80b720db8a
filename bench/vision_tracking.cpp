// bench_vision_tracking — the seed paper's evaluation replicated on rendered ground truth
// ("New Methods for Video-Based Tracking of Laparoscopic Tools", ISBMS 2006; spec Sect. 6 and 10.8):
// a 30°-inclined tissue board, the tip sliding on it in a constant-depth sweep (Y motion) and a
// variable-depth sweep (X–Z motion), 275 frames each, plus random trocar-constrained motion. Per
// method (vanishing point, apparent width B1 and B3, fused, fused + TipFilter over the sequence): mean
// and SD of |error| in X, Y, Z and 3D (mm), Z regression R², found rate and tracker (+ filter)
// frames/s on one thread; then the renderer's frame time at 640×480 with a 100k-triangle scene.
//
//   bench_vision_tracking [--frames N] [--noise LEVELS] [--blur PX] [--k1 K] [--diameter M]
//                         [--width W --height H] [--filter-q Q] [--csv FILE]
// noise: SD of the renderer's additive Gaussian sensor noise in 8-bit levels; blur: SD of its Gaussian
// defocus blur (render::SensorModel);
// k1: radial distortion rendered and given to the tracker (k2 = −k1/3 keeps the map monotonic);
// filter-q: the TipFilter's insertion process noise q_s [m²/s³] (q_a = q_s / (0.1 m)²), default its own.
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "tessera/render/laparoscopy.hpp"
#include "tessera/vision/tip_filter.hpp"
#include "tessera/vision/tracker.hpp"

using namespace tessera;

namespace {

// CPU time of the calling thread: on a shared build machine wall time counts other processes too.
double thread_cpu_s() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct Stats {
  std::vector<Eigen::Vector3d> err;
  std::vector<double> z_true, z_est;
  void add(const Eigen::Vector3d& est, const Eigen::Vector3d& truth) {
    err.push_back((est - truth).cwiseAbs());
    z_true.push_back(truth.z());
    z_est.push_back(est.z());
  }
  void print(const char* name, int frames) const {
    if (err.empty()) {
      std::printf("  %-18s found 0/%d\n", name, frames);
      return;
    }
    double m[4] = {0, 0, 0, 0}, s[4] = {0, 0, 0, 0};
    for (const Eigen::Vector3d& e : err)
      for (int k = 0; k < 4; ++k) m[k] += k < 3 ? e[k] : e.norm();
    for (double& v : m) v /= err.size();
    for (const Eigen::Vector3d& e : err)
      for (int k = 0; k < 4; ++k) s[k] += std::pow((k < 3 ? e[k] : e.norm()) - m[k], 2);
    for (double& v : s) v = std::sqrt(v / err.size());
    // R² of the linear regression of estimated on true Z.
    const double n = z_true.size();
    double mx = 0, my = 0;
    for (std::size_t i = 0; i < z_true.size(); ++i) mx += z_true[i] / n, my += z_est[i] / n;
    double sxy = 0, sxx = 0, syy = 0;
    for (std::size_t i = 0; i < z_true.size(); ++i)
      sxy += (z_true[i] - mx) * (z_est[i] - my), sxx += std::pow(z_true[i] - mx, 2), syy += std::pow(z_est[i] - my, 2);
    const double r2 = sxx > 0 && syy > 0 ? sxy * sxy / (sxx * syy) : NAN;
    std::printf("  %-18s X %6.2f ± %5.2f  Y %6.2f ± %5.2f  Z %6.2f ± %5.2f  3D %6.2f ± %5.2f mm  R²(Z) %.3f  found %zu/%d\n",
                name, 1e3 * m[0], 1e3 * s[0], 1e3 * m[1], 1e3 * s[1], 1e3 * m[2], 1e3 * s[2], 1e3 * m[3], 1e3 * s[3], r2,
                err.size(), frames);
  }
};

double arg(int argc, char** argv, const char* name, double fallback) {
  for (int i = 1; i + 1 < argc; ++i)
    if (!std::strcmp(argv[i], name)) return std::atof(argv[i + 1]);
  return fallback;
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = static_cast<int>(arg(argc, argv, "--frames", 275));
  const double noise = arg(argc, argv, "--noise", 2.0), blur = arg(argc, argv, "--blur", 0.7);
  const double k1 = arg(argc, argv, "--k1", 0.0), diameter = arg(argc, argv, "--diameter", 0.005);
  const int width = static_cast<int>(arg(argc, argv, "--width", 640)), height = static_cast<int>(arg(argc, argv, "--height", 480));
  std::string csv_path = "vision_tracking.csv";
  for (int i = 1; i + 1 < argc; ++i)
    if (!std::strcmp(argv[i], "--csv")) csv_path = argv[i + 1];
  cv::setNumThreads(1);
  vision::TipFilterParams filter_params;
  filter_params.q_insertion_m2_per_s3 = arg(argc, argv, "--filter-q", filter_params.q_insertion_m2_per_s3);
  filter_params.q_angle_per_s3 = filter_params.q_insertion_m2_per_s3 / (0.1 * 0.1);

  render::LapSceneSpec spec = render::default_lap_scene(diameter);
  spec.camera = render::CameraModel::from_horizontal_fov(width, height, 70.0 * M_PI / 180);
  spec.camera.distortion.k1 = k1;
  spec.camera.distortion.k2 = -k1 / 3;
  // Board inclined 30° about the camera's y axis, so that Y motion keeps the depth and X motion
  // changes it (the seed's two sequences).
  spec.board_normal = Eigen::Vector3d(std::sin(M_PI / 6), 0, -std::cos(M_PI / 6));
  spec.board_centre_m = Eigen::Vector3d(0, 0, 0.12);
  render::LapScene scene(spec);
  scene.renderer().set_sensor({blur, noise, 11});  // the renderer's defocus blur and sensor noise
  vision::TrackerParams tp;
  tp.camera = spec.camera;
  tp.trocar_camera_m = scene.trocar_camera_m();
  tp.tool_diameter_m = diameter;
  tp.noise = {0, 0};  // weights from each frame's edge fits
  const vision::Tracker tracker(tp);

  std::printf("bench_vision_tracking: %dx%d, 70° hfov, D = %.0f mm, noise %.1f levels, blur %.2f px, k1 %.2f, %d frames per sequence, filter q_s %.1e m²/s³\n",
              width, height, diameter * 1e3, noise, blur, k1, frames, filter_params.q_insertion_m2_per_s3);
  std::ofstream csv(csv_path);
  csv << "sequence,frame,found,confidence,true_x_m,true_y_m,true_z_m,vp_x_m,vp_y_m,vp_z_m,width_x_m,width_y_m,width_z_m,"
         "b1_x_m,b1_y_m,b1_z_m,fused_x_m,fused_y_m,fused_z_m,filtered_x_m,filtered_y_m,filtered_z_m\n";
  const Eigen::Vector3d n = spec.board_normal.normalized();
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitY().cross(n).normalized() * -1.0;  // board's X–Z line
  const Eigen::Vector3d ey = Eigen::Vector3d::UnitY();
  std::mt19937 rng(11);
  std::normal_distribution<double> gauss(0, 1);
  double track_seconds = 0;
  int tracked = 0;
  const char* names[3] = {"constant-depth", "variable-depth", "random-trocar"};
  for (int seq = 0; seq < 3; ++seq) {
    Stats a, b, b1, f, kf;
    int found = 0;
    // Each sequence lasts 10 s, as the seed's 275 frames (27.5 frames/s). A fresh filter per sequence.
    const double frame_dt_s = 10.0 / frames;
    vision::TipFilter filter(tp.trocar_camera_m, tp.camera.fx_px, filter_params);
    Eigen::Vector3d walk = Eigen::Vector3d::Zero(), vel = Eigen::Vector3d::Zero();
    for (int i = 0; i < frames; ++i) {
      const double phase = std::sin(2 * M_PI * i / frames);
      if (seq == 0) {
        scene.set_tool(scene.state_touching_board(spec.board_centre_m + 0.03 * phase * ey - 0.01 * ex));
      } else if (seq == 1) {
        scene.set_tool(scene.state_touching_board(spec.board_centre_m + 0.035 * phase * ex));
      } else {
        // Smooth random tip motion: a bouncing random walk in (u, v, depth) that keeps the tip pixel
        // 60 px inside the image and the tip 10 to 40 mm in front of the board along its ray; the
        // trocar kinematics follow it, with a random roll.
        vel = 0.9 * vel + 0.02 * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
        walk += vel;
        for (int k = 0; k < 3; ++k)
          if (std::abs(walk[k]) > 1) vel[k] = -vel[k], walk[k] = std::clamp(walk[k], -1.0, 1.0);
        const double u = 0.5 * (width - 1) + walk.x() * (0.5 * width - 60), v = 0.5 * (height - 1) + walk.y() * (0.5 * height - 60);
        const Eigen::Vector3d ray = spec.camera.ray({u, v});
        const double board_t = n.dot(spec.board_centre_m) / n.dot(ray);  // ray-board intersection
        const double t = board_t - (0.025 + 0.015 * walk.z()) / std::abs(n.dot(ray));
        scene.set_tool(render::trocar_state_for_tip(spec.T_world_trocar, t * ray, 6.0 * gauss(rng)));
      }
      render::Frame frame = scene.render();
      const cv::Mat img(frame.height_px, frame.width_px, CV_8UC3, frame.rgb.data());
      const double t0 = thread_cpu_s();
      const vision::TrackResult r = tracker.track(img);
      const vision::FilteredTip filtered = filter.update(i * frame_dt_s, &r);
      track_seconds += thread_cpu_s() - t0;
      ++tracked;
      const Eigen::Vector3d truth = scene.tip_camera_m();
      csv << names[seq] << ',' << i << ',' << r.found << ',' << r.confidence;
      for (const Eigen::Vector3d& p : {truth, r.vanishing_point.tip_m, r.apparent_width.tip_m, r.apparent_width.tip_angle_m, r.fused.tip_m,
                                     filtered.tip_m})
        csv << ',' << p.x() << ',' << p.y() << ',' << p.z();
      csv << '\n';
      if (!r.found) continue;
      ++found;
      if (r.vanishing_point.valid) a.add(r.vanishing_point.tip_m, truth);
      b.add(r.apparent_width.tip_m, truth);
      b1.add(r.apparent_width.tip_angle_m, truth);
      f.add(r.fused.tip_m, truth);
      if (filtered.valid) kf.add(filtered.tip_m, truth);
    }
    std::printf("%s (%d/%d found):\n", names[seq], found, frames);
    a.print("vanishing point A3", frames);
    b1.print("width B1", frames);
    b.print("width B3", frames);
    f.print("fused", frames);
    kf.print("fused + filter", frames);
  }
  std::printf("tracker: %.2f ms/frame thread CPU time, %.0f frames/s on one core (%d frames)\n", 1e3 * track_seconds / tracked,
              tracked / track_seconds, tracked);

  // Renderer frame time: 640×480, the instrument plus a 224×224-cell board (100,352 triangles).
  render::Renderer renderer(render::CameraModel::from_horizontal_fov(640, 480, 70.0 * M_PI / 180));
  const render::TexturedSurface board = render::make_board(spec.board_centre_m, spec.board_normal, 0.4, 224, 4.0);
  render::Material tissue;
  tissue.texture = render::make_tissue_texture(256, 1);
  renderer.add_mesh(board.mesh, tissue, board.uv);
  const int tool = renderer.add_mesh(render::make_instrument({}), render::Material{});
  renderer.set_mesh_pose(tool, render::tool_pose(spec.T_world_trocar, render::TrocarState{}));
  renderer.render();
  const int reps = 20;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < reps; ++i) renderer.render();
  // Wall time: llvmpipe rasterises on its own threads (LP_NUM_THREADS).
  const double ms = 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
  std::printf("renderer: 640x480, %d triangles: %.1f ms/frame (%.1f frames/s, llvmpipe, incl. readback)\n",
              board.mesh.num_triangles() + render::make_instrument({}).num_triangles(), ms, 1e3 / ms);
  std::printf("csv: %s\n", csv_path.c_str());
  return 0;
}
