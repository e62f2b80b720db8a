// Spatial-hashing collision update rate on the hysteroscopy framework paper's Table 2 scenes
// ("A Flexible Framework for Highly-Modular Surgical Simulation Systems", ISBMS 2006, §6.2:
// 3,589 / 5,598 / 10,398 tets at R = 300 / 170 / 40 Hz on one 2.2 GHz Opteron 275 thread).
//
// One update is what the paper's R counts: SpatialHash::detect on every object of the scene — every
// vertex of every object (uterus and pathologies, self-collision on) hashed into the table, and tested
// against every tet whose box overlaps its cell, each contact with its barycentrics and penetration
// estimate. Scenes: a procedural uterine wall with a myoma (a 12 mm wide, 9 mm tall sessile mass) or
// 1 or 3 polyps (7 × 6 mm, 192 tets, the size of the paper's 206-tet pathology) whose bases sit 1 mm
// inside the wall, so there are real inter-object contacts. The wall's resolution is the one whose
// total tet count comes closest to the paper's. Before every update every node moves to
//     x = x_rest + A (sin(ω u + κ y), sin(ω u + κ z), sin(ω u + κ x)),  A = 0.2 mm, κ = 200 /m, ω = 0.1,
// u the update number, so positions, boxes and cells change between updates and nothing is reused
// but the table's memory (the deformation is outside the timed call).
//
// Per scene and thread count: wall ms per update and its rate; process CPU ms per update (all
// threads; on one thread this is what load on the shared machine does not distort); the critical
// path ms — Σ over the phases of the busiest thread's CPU time, i.e. an update on idle cores without
// wake-up latency — and the rates and speed-ups of both. Then the phases (SpatialHashStats).
//
// Usage: bench_collide_spatial_hash [--seconds S = 1] [--repeat R = 1] [--threads N = 2]
//                                   [--cell-scale F = 1] [--table-scale G = 1] [--scene 0|1|2]
// --cell-scale: cell size = F x the mean edge length; --table-scale: table size = the prime >= G x
// 2 (vertices + tets).
// Each case runs R times for S seconds; the run with the smallest wall time is printed.
#include <omp.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "tessera/collide/spatial_hash.hpp"
#include "tessera/common/error.hpp"
#include "tessera/mesh/generate.hpp"

using namespace tessera;

namespace {

struct Pathology {
  mesh::PolypSpec spec;
  double height_fraction, azimuth_rad;
};

struct Scene {
  const char* label;
  int paper_tets;
  double paper_rate_Hz;
  std::vector<Pathology> pathologies;
};

struct Built {
  mesh::UterusSpec uterus;
  std::vector<mesh::TetMesh> meshes;   // uterus first
  std::vector<collide::CollisionTopology> topology;
  int tets = 0, vertices = 0;
};

double clock_s(clockid_t id) {
  timespec ts;
  clock_gettime(id, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The valid uterus resolution (cells across 4–10, along 1.4–2.2 × across, 2 or 3 layers) whose tets
// plus the pathologies' come closest to the paper's count.
Built build(const Scene& s) {
  std::vector<mesh::TetMesh> pathology_meshes;
  int pathology_tets = 0;
  for (const Pathology& p : s.pathologies) {
    mesh::PolypSpec spec = p.spec;
    pathology_meshes.push_back(mesh::make_polyp(spec));   // placed below, once the wall is known
    pathology_tets += pathology_meshes.back().num_tets();
  }
  Built best;
  int best_gap = 1 << 30;
  for (int layers = 2; layers <= 3; ++layers)
    for (int across = 4; across <= 10; ++across)
      for (int along = static_cast<int>(std::lround(1.4 * across)); along <= std::lround(2.2 * across); ++along) {
        mesh::UterusSpec u;
        u.cells_across = across;
        u.cells_along = along;
        u.layers = layers;
        int tets = 0;
        try {
          tets = mesh::make_uterus(u).num_tets() + pathology_tets;
        } catch (const Error&) {   // too coarse for the wall's curvature
          continue;
        }
        if (std::abs(tets - s.paper_tets) < best_gap) best_gap = std::abs(tets - s.paper_tets), best.uterus = u;
      }
  best.meshes.push_back(mesh::make_uterus(best.uterus));
  const mesh::UterusProfile profile(best.uterus);
  for (const Pathology& p : s.pathologies) {
    const mesh::WallPoint at = profile.inner_wall(p.height_fraction, p.azimuth_rad);
    mesh::PolypSpec spec = p.spec;
    spec.base_center_m = at.position_m - 0.001 * at.normal;   // base 1 mm inside the wall
    spec.axis = at.normal;
    best.meshes.push_back(mesh::make_polyp(spec));
  }
  for (const mesh::TetMesh& m : best.meshes) {
    best.topology.push_back(collide::make_collision_topology(m.tets, m.num_nodes()));
    best.tets += m.num_tets();
    best.vertices += m.num_nodes();
  }
  return best;
}

struct Result {
  double wall_ms = 0, process_cpu_ms = 0, path_ms = 0, contacts = 0;
  collide::SpatialHashStats phases;   // summed over the updates, then divided
  long updates = 0;
};

Result run(const Built& scene, int threads, double cell_scale, double table_scale, double seconds) {
  std::vector<Eigen::Matrix3Xd> x;
  for (const mesh::TetMesh& m : scene.meshes) x.push_back(m.positions_m);
  std::vector<const collide::CollisionTopology*> objects;
  std::vector<const Eigen::Matrix3Xd*> positions;
  for (std::size_t i = 0; i < x.size(); ++i) objects.push_back(&scene.topology[i]), positions.push_back(&x[i]);
  collide::SpatialHashModel model;
  model.num_threads = threads;
  if (table_scale != 1.0)   // the default table size (the prime ≥ 2 (vertices + tets)), scaled
    model.table_size = collide::next_prime(static_cast<int>(std::max(2.0, table_scale * 2 * (scene.vertices + scene.tets))));
  if (cell_scale != 1.0) {
    collide::SpatialHash probe;   // the default (mean edge length) cell size, scaled
    std::vector<collide::VertexTetContact> c;
    probe.detect(objects, positions, &c);
    model.cell_size_m = cell_scale * probe.cell_size_m();
  }
  collide::SpatialHash hash(model);
  std::vector<collide::VertexTetContact> contacts;
  auto deform = [&](long u) {
    constexpr double A = 2e-4, kappa = 200.0, omega = 0.1;
    for (std::size_t i = 0; i < x.size(); ++i)
      for (int c = 0; c < x[i].cols(); ++c) {
        const Eigen::Vector3d r = scene.meshes[i].positions_m.col(c);
        x[i].col(c) = r + A * Eigen::Vector3d(std::sin(omega * u + kappa * r.y()), std::sin(omega * u + kappa * r.z()),
                                              std::sin(omega * u + kappa * r.x()));
      }
  };
  for (long u = 0; u < 5; ++u) deform(u), hash.detect(objects, positions, &contacts);   // warm: buffers grown
  Result r;
  double wall_s = 0, cpu_s = 0, path_s = 0;
  for (long u = 5; wall_s < seconds; ++u) {
    deform(u);
    const double c0 = clock_s(CLOCK_PROCESS_CPUTIME_ID);
    const auto t0 = std::chrono::steady_clock::now();
    hash.detect(objects, positions, &contacts);
    wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    cpu_s += clock_s(CLOCK_PROCESS_CPUTIME_ID) - c0;
    const collide::SpatialHashStats& st = hash.last_stats();
    for (int p = 0; p < collide::SpatialHashStats::kPhases; ++p) {
      r.phases.wall_s[p] += st.wall_s[p];
      r.phases.max_thread_cpu_s[p] += st.max_thread_cpu_s[p];
      r.phases.sum_thread_cpu_s[p] += st.sum_thread_cpu_s[p];
      path_s += st.max_thread_cpu_s[p];
    }
    r.phases.threads = st.threads;
    r.phases.groups += st.groups;
    r.phases.group_cells += st.group_cells;
    r.phases.group_rows += st.group_rows;
    r.phases.bucket_vertices += st.bucket_vertices;
    r.phases.kept_vertices += st.kept_vertices;
    r.phases.box_hits += st.box_hits;
    r.phases.barycentric_tests += st.barycentric_tests;
    r.contacts += static_cast<double>(contacts.size());
    ++r.updates;
  }
  const double n = static_cast<double>(r.updates);
  r.wall_ms = 1e3 * wall_s / n;
  r.process_cpu_ms = 1e3 * cpu_s / n;
  r.path_ms = 1e3 * path_s / n;
  r.contacts /= n;
  for (int p = 0; p < collide::SpatialHashStats::kPhases; ++p) {
    r.phases.wall_s[p] /= n;
    r.phases.max_thread_cpu_s[p] /= n;
    r.phases.sum_thread_cpu_s[p] /= n;
  }
  r.phases.groups = std::lround(r.phases.groups / n);
  r.phases.group_cells = std::lround(r.phases.group_cells / n);
  r.phases.group_rows = std::lround(r.phases.group_rows / n);
  r.phases.bucket_vertices = std::lround(r.phases.bucket_vertices / n);
  r.phases.kept_vertices = std::lround(r.phases.kept_vertices / n);
  r.phases.box_hits = std::lround(r.phases.box_hits / n);
  r.phases.barycentric_tests = std::lround(r.phases.barycentric_tests / n);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 1.0, cell_scale = 1.0, table_scale = 1.0;
  int repeat = 1, max_threads = 2, only_scene = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "%s needs a value\n", a.c_str());
      return 2;
    }
    if (a == "--seconds") seconds = std::atof(argv[++i]);
    else if (a == "--repeat") repeat = std::atoi(argv[++i]);
    else if (a == "--threads") max_threads = std::atoi(argv[++i]);
    else if (a == "--cell-scale") cell_scale = std::atof(argv[++i]);
    else if (a == "--table-scale") table_scale = std::atof(argv[++i]);
    else if (a == "--scene") only_scene = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (!(seconds > 0) || repeat < 1 || max_threads < 1 || !(cell_scale > 0) || !(table_scale > 0) || only_scene > 2) {
    std::fprintf(stderr, "bad option value\n");
    return 2;
  }
  mesh::PolypSpec polyp;   // defaults: 7 mm wide, 6 mm tall, 192 tets
  mesh::PolypSpec myoma;
  myoma.base_radius_m = 0.006;
  myoma.height_m = 0.009;
  myoma.cells = 6;
  const std::vector<Scene> scenes{
      {"1 myoma / 1 uterus", 3589, 300.0, {{myoma, 0.6, 0.0}}},
      {"1 polyp / 1 uterus", 5598, 170.0, {{polyp, 0.6, 0.0}}},
      {"3 polyps / 1 uterus", 10398, 40.0, {{polyp, 0.55, 0.0}, {polyp, 0.67, 1.7}, {polyp, 0.79, 3.4}}}};

  std::printf("# spatial hash update (hash + vertex-in-tet tests + penetration), best of %d x %.1f s per case,"
              " cell %.2f x mean edge, OpenMP max threads %d\n",
              repeat, seconds, cell_scale, omp_get_max_threads());
  std::printf("%-20s %6s %6s %6s %3s %7s %8s %7s %8s %8s %7s %7s %7s %7s %7s\n", "scene", "tets", "paper", "verts",
              "thr", "contact", "wall_ms", "Hz", "cpu_ms", "path_ms", "Hz_path", "spdup", "sp_path", "vs_seed",
              "vs_s_pt");
  std::vector<std::string> phase_lines;
  for (int si = 0; si < 3; ++si) {
    if (only_scene >= 0 && si != only_scene) continue;
    const Scene& s = scenes[si];
    const Built b = build(s);
    Result one;
    for (int threads = 1; threads <= max_threads; ++threads) {
      Result best;
      for (int k = 0; k < repeat; ++k) {
        const Result r = run(b, threads, cell_scale, table_scale, seconds);
        if (k == 0 || r.wall_ms < best.wall_ms) best = r;
      }
      if (threads == 1) one = best;
      std::printf("%-20s %6d %6d %6d %3d %7.0f %8.3f %7.0f %8.3f %8.3f %7.0f %7.2f %7.2f %7.2f %7.2f\n", s.label,
                  b.tets, s.paper_tets, b.vertices, best.phases.threads, best.contacts, best.wall_ms,
                  1e3 / best.wall_ms, best.process_cpu_ms, best.path_ms, 1e3 / best.path_ms,
                  one.wall_ms / best.wall_ms, one.path_ms / best.path_ms, 1e3 / best.wall_ms / s.paper_rate_Hz,
                  1e3 / best.path_ms / s.paper_rate_Hz);
      char line[512];
      const collide::SpatialHashStats& p = best.phases;
      std::snprintf(line, sizeof line,
                    "%-20s %3d  wall %6.3f %6.3f %6.3f %6.3f %6.3f  busiest-cpu %6.3f %6.3f %6.3f %6.3f %6.3f"
                    "  groups %5ld  cells %6ld  rows %6ld  found %6ld  kept %6ld  box %6ld  bary %6ld",
                    s.label, p.threads, 1e3 * p.wall_s[0], 1e3 * p.wall_s[1], 1e3 * p.wall_s[2], 1e3 * p.wall_s[3],
                    1e3 * p.wall_s[4], 1e3 * p.max_thread_cpu_s[0], 1e3 * p.max_thread_cpu_s[1],
                    1e3 * p.max_thread_cpu_s[2], 1e3 * p.max_thread_cpu_s[3], 1e3 * p.max_thread_cpu_s[4],
                    p.groups, p.group_cells, p.group_rows, p.bucket_vertices, p.kept_vertices, p.box_hits,
                    p.barycentric_tests);
      phase_lines.push_back(line);
    }
    std::printf("%-20s uterus %d x %d cells, %d layers; %zu objects\n", "", b.uterus.cells_across,
                b.uterus.cells_along, b.uterus.layers, b.meshes.size());
  }
  std::printf("# cpu_ms: process CPU per update (all threads); path_ms: sum over phases of the busiest thread's CPU\n");
  std::printf("# spdup, sp_path: 1-thread wall_ms / wall_ms and path_ms / path_ms; vs_seed, vs_s_pt: Hz and Hz_path"
              " / the paper's 1-thread R (goal >= 10)\n");
  std::printf("# phases (ms per update): check, vertex hashing, table, tet pass, merge; groups: tet groups passed;"
              " cells, rows: (group, cell) and (group, row) pairs; found: vertices in the rows' bucket runs; kept: the"
              " groups' nodes and the other found vertices inside the group's box; box: (tet, kept vertex) pairs"
              " inside the tet's box, not its nodes; bary: of those, tested\n");
  for (const std::string& l : phase_lines) std::printf("%s\n", l.c_str());
  return 0;
}
