// Rigid tool vs deforming tissue surface query rate (FCL, collide::SurfaceBvh) for surfaces of about
// 10k and 100k triangles: per step the surface deforms (a travelling wave, 1 mm amplitude), the
// contact hierarchy is refitted, and a capsule tool (2.5 mm radius, 30 mm shaft) moving over it is
// queried for its contacts and then twice for the closest distance (the first after the move pays the
// distance hierarchy's refit, the second does not). Figures: contact refit time, contact query rate,
// contact step rate (refit + contacts), distance rate after a move and on a still surface.
//
// Usage: bench_collide_tool_query [seconds_per_case = 1.0]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "tessera/collide/surface_bvh.hpp"

using namespace tessera;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 1.0;
  std::printf("%10s %8s %10s %12s %16s %18s %18s %9s\n", "triangles", "steps", "refit_ms", "contacts_Hz",
              "contact_step_Hz", "dist_moved_Hz", "dist_still_Hz", "contacts");
  for (const int n : {71, 224}) {   // n × n quads on a 0.1 m square: 2 n² ≈ 10k and 100k triangles
    Eigen::Matrix3Xd x(3, (n + 1) * (n + 1));
    Eigen::Matrix3Xi tri(3, 2 * n * n);
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) x.col(i + (n + 1) * j) << 0.1 * i / n, 0.1 * j / n, 0.0;
    for (int j = 0, t = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int a = i + (n + 1) * j, b = a + 1, c = a + n + 1, d = c + 1;
        tri.col(t++) << a, b, d;
        tri.col(t++) << a, d, c;
      }
    collide::SurfaceBvh bvh(x, tri);
    const collide::ToolModel tool{"probe", 0.0025, 0.03};
    std::vector<collide::SurfaceContact> contacts;
    double refit_s = 0, distance_s = 0, still_s = 0, contact_s = 0, sink = 0;
    long steps = 0;
    std::size_t num_contacts = 0;
    while (refit_s + distance_s + still_s + contact_s < seconds) {
      const double phase = 0.01 * steps;
      for (int k = 0; k < x.cols(); ++k) x(2, k) = 0.001 * std::sin(60.0 * x(0, k) + phase) * std::cos(40.0 * x(1, k));
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()).toRotationMatrix();
      T.translation() << 0.05 + 0.03 * std::sin(0.003 * steps), 0.05, 0.0015;   // tip 1.5 mm above z = 0
      const auto t0 = Clock::now();
      bvh.refit(x);
      const auto t1 = Clock::now();
      bvh.contacts(tool, T, 1000, &contacts);
      const auto t2 = Clock::now();
      sink += bvh.distance(tool, T).distance_m;
      const auto t3 = Clock::now();
      sink += bvh.distance(tool, T).distance_m;
      const auto t4 = Clock::now();
      refit_s += std::chrono::duration<double>(t1 - t0).count();
      contact_s += std::chrono::duration<double>(t2 - t1).count();
      distance_s += std::chrono::duration<double>(t3 - t2).count();
      still_s += std::chrono::duration<double>(t4 - t3).count();
      num_contacts += contacts.size();
      ++steps;
    }
    std::printf("%10d %8ld %10.3f %12.0f %16.0f %18.0f %18.0f %9.1f\n", bvh.num_triangles(), steps,
                1e3 * refit_s / steps, steps / contact_s, steps / (refit_s + contact_s), steps / distance_s,
                steps / still_s, static_cast<double>(num_contacts) / steps);
    if (sink < 0) std::printf("unexpected negative distance\n");
  }
  std::printf("# contacts: mean number of triangles the tool overlaps per step\n");
  return 0;
}
