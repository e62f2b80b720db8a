// Spatial-hashing collision update rate on the hysteroscopy framework paper's Table 2 scene sizes
// ("A Flexible Framework for Highly-Modular Surgical Simulation Systems", ISBMS 2006, §6.2: 3,589,
// 5,598 and 10,398 tets at 300 / 170 / 40 Hz on one 2.2 GHz Opteron thread), for 1 and 2 threads.
//
// Scenes: a procedural uterine wall with polyps whose bases sit 1 mm inside it (so there are real
// inter-object contacts), sized to within 4 % of the paper's tet counts; every object is tested
// against every other and itself (self-collision on). Each update moves every node by a small
// random amount first (the tissue deforms between steps), then runs SpatialHash::detect.
//
// Usage: bench_collide_spatial_hash [seconds_per_case = 1.0]
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <vector>

#include "tessera/collide/spatial_hash.hpp"
#include "tessera/mesh/generate.hpp"

using namespace tessera;

namespace {

struct Scene {
  const char* label;
  int paper_tets;
  double paper_rate_Hz;
  mesh::UterusSpec uterus;
  std::vector<int> polyp_cells;
};

double cpu_seconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 1.0;
  std::vector<Scene> scenes(3);
  scenes[0] = {"1 myoma / 1 uterus", 3589, 300.0, {}, {4, 4}};
  scenes[1] = {"1 polyp / 1 uterus", 5598, 170.0, {}, {6, 4}};
  scenes[1].uterus.layers = 3;
  scenes[2] = {"3 polyps / 1 uterus", 10398, 40.0, {}, {8, 8, 8}};
  scenes[2].uterus.layers = 3;
  scenes[2].uterus.cells_along = 10;

  std::printf("# spatial hash update rate (hash + intersection), %.1f s per case, OpenMP max threads %d\n", seconds,
              omp_get_max_threads());
  std::printf("%-22s %7s %7s %7s %8s %10s %10s %8s %9s %9s\n", "scene", "tets", "paper", "threads", "contacts",
              "rate_Hz", "cpu_ms", "speedup", "vs_paper", "paper_Hz");
  for (const Scene& s : scenes) {
    std::vector<mesh::TetMesh> meshes{mesh::make_uterus(s.uterus)};
    const mesh::UterusProfile profile(s.uterus);
    for (std::size_t p = 0; p < s.polyp_cells.size(); ++p) {
      const mesh::WallPoint at = profile.inner_wall(0.55 + 0.12 * p, 1.7 * p);
      mesh::PolypSpec ps;
      ps.cells = s.polyp_cells[p];
      ps.base_center_m = at.position_m - 0.001 * at.normal;
      ps.axis = at.normal;
      meshes.push_back(mesh::make_polyp(ps));
    }
    int tets = 0;
    std::vector<collide::CollisionTopology> topo;
    for (const mesh::TetMesh& m : meshes) {
      topo.push_back(collide::make_collision_topology(m.tets, m.num_nodes()));
      tets += m.num_tets();
    }
    std::vector<const collide::CollisionTopology*> objects;
    std::vector<Eigen::Matrix3Xd> positions;
    for (std::size_t i = 0; i < meshes.size(); ++i) objects.push_back(&topo[i]), positions.push_back(meshes[i].positions_m);
    std::vector<const Eigen::Matrix3Xd*> position_ptrs;
    for (const Eigen::Matrix3Xd& x : positions) position_ptrs.push_back(&x);

    double rate1 = 0.0;
    for (const int threads : {1, 2}) {
      collide::SpatialHashModel model;
      model.num_threads = threads;
      collide::SpatialHash hash(model);
      std::vector<collide::VertexTetContact> contacts;
      std::mt19937 rng(7);
      std::normal_distribution<double> jitter(0.0, 1e-5);   // 10 µm per step
      hash.detect(objects, position_ptrs, &contacts);        // warm-up: table and buffers allocated
      long steps = 0;
      double busy_s = 0.0;
      const double cpu0 = cpu_seconds();
      while (busy_s < seconds) {
        for (std::size_t i = 0; i < positions.size(); ++i)
          for (int c = 0; c < positions[i].cols(); ++c) {
            const Eigen::Vector3d d(jitter(rng), jitter(rng), jitter(rng));
            positions[i].col(c) = meshes[i].positions_m.col(c) + d;
          }
        const auto t0 = std::chrono::steady_clock::now();
        hash.detect(objects, position_ptrs, &contacts);
        busy_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ++steps;
      }
      const double cpu_ms = 1e3 * (cpu_seconds() - cpu0) / steps;
      const double rate = steps / busy_s;
      if (threads == 1) rate1 = rate;
      std::printf("%-22s %7d %7d %7d %8zu %10.0f %10.3f %8.2f %9.1f %9.0f\n", s.label, tets, s.paper_tets, threads,
                  contacts.size(), rate, cpu_ms, rate / rate1, rate / s.paper_rate_Hz,
                  s.paper_rate_Hz);
    }
  }
  std::printf("# vs_paper: rate / the paper's single-thread rate (goal >= 10); speedup: rate / this run's 1-thread rate\n");
  std::printf("# cpu_ms: process CPU time per update including the jitter loop (all threads)\n");
  return 0;
}
