#include "tessera/fluid/stable_fluids.hpp"

#include <omp.h>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "tessera/common/error.hpp"

namespace tessera::fluid {

namespace {

constexpr std::uint8_t kFluid = 0, kWall = 1, kSlipWall = 2;
// Face classes: both cells fluid (unknown), one fluid (normal velocity = wall's), none fluid.
constexpr std::uint8_t kActive = 0, kBoundary = 1, kSolidNoSlip = 2, kSolidSlip = 3;
// Damping of pressure Jacobi: undamped Jacobi leaves the checkerboard mode of the Neumann Laplacian
// (iteration eigenvalue −1) undamped; ω = 6/7 maps the spectrum into [−5/7, 1).
constexpr double kPressureJacobiOmega = 6.0 / 7.0;
constexpr double kPi = 3.14159265358979323846;

void require(bool ok, const std::string& field, const std::string& message, long element = -1) {
  if (!ok) throw Error(message, {"", 0, field, element});
}

using Field3 = std::array<std::vector<double>, 3>;
// Lower: CG multiplies by the self-adjoint view of the lower triangle, a serial product (Lower|Upper
// would run Eigen's own OpenMP loop over all cores, outside the slab scheme and its thread count).
using PressureCG = Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::IncompleteCholesky<double>>;
using DiffusionCG = Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower>;

}  // namespace

void validate(const StableFluidsModel& m) {
  require(m.grid.cells.minCoeff() >= 1, "grid.cells", "every axis needs at least one cell");
  require(static_cast<double>(m.grid.padded_size()) < 2e8, "grid.cells", "grid too large");
  require(m.grid.spacing_m > 0 && std::isfinite(m.grid.spacing_m), "spacing_m", "must be positive");
  require(m.grid.origin_m.allFinite(), "domain_min_m", "must be finite");
  require(m.density_kg_m3 > 0 && std::isfinite(m.density_kg_m3), "density_kg_m3", "must be positive");
  require(m.viscosity_Pa_s >= 0 && std::isfinite(m.viscosity_Pa_s), "viscosity_Pa_s", "must be >= 0");
  require(m.diffusion.iterations >= 1, "diffusion_iterations", "must be >= 1");
  require(m.pressure.iterations >= 1, "pressure_iterations", "must be >= 1");
  require(m.diffusion.tolerance > 0 && m.pressure.tolerance > 0, "pressure_tolerance", "must be positive");
  require(m.diffusion.relaxation > 0 && m.diffusion.relaxation < 2, "diffusion_relaxation", "must be in (0, 2)");
  require(m.pressure.relaxation > 0 && m.pressure.relaxation < 2, "pressure_relaxation", "must be in (0, 2)");
  require(m.threads >= 1 && m.threads <= 256, "threads", "must be in [1, 256]");
  require(m.inflow_radius_m >= 0 && m.outflow_radius_m >= 0 && m.outflow_offset_m >= 0, "inflow_radius_m",
          "port sizes must be >= 0");
  require(m.blood_diffusivity_m2_s >= 0, "blood_diffusivity_m2_s", "must be >= 0");
  require(m.particle_relaxation_s > 0, "particle_relaxation_time_s", "must be positive");
  require(m.particle_density_kg_m3 > 0, "particle_density_kg_m3", "must be positive");
  require(m.gravity_m_s2.allFinite(), "gravity_m_s2", "must be finite");
  validate(m.hydraulics);
}

// Topology (rebuilt when the mask changes), scratch buffers and solver caches.
struct StableFluids::Work {
  std::array<std::vector<std::uint8_t>, 3> face;  // face class per component
  std::array<std::vector<int>, 3> active;         // active faces, sorted (hence by z-layer)
  std::array<std::vector<int>, 3> active_layer;   // active[a][active_layer[a][k] .. [k+1]) lie in layer k
  std::array<std::vector<Eigen::Vector3d>, 3> face_X;  // grid coordinates of the active faces
  std::array<std::vector<std::uint8_t>, 3> face_colour;  // (i + j + k) & 1 of the active faces
  std::array<std::vector<double>, 3> face_const;  // per active face: Σ 2 u_wall over no-slip solid neighbours
  std::array<std::vector<double>, 3> face_diag;   // … and 6 + #no-slip − #free-slip solid neighbours
  std::array<std::vector<std::uint8_t>, 3> face_known;  // bit d: neighbour d is active or boundary
  std::vector<int> fluid, fluid_layer;            // fluid cells, sorted, and per-layer offsets
  std::vector<double> inv_neighbours;             // 1 / fluid 6-neighbour count (0 if none)
  std::vector<std::uint8_t> fluid_colour;
  std::vector<double> hydrostatic_Pa;             // ρ g·(x − x̄) per fluid cell
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();  // x̄: centroid of the fluid cells
  std::vector<int> ordinal;                       // padded cell -> position in `fluid`, −1 if solid
  std::vector<int> neighbours;                    // fluid 6-neighbour count per fluid cell
  std::vector<int> region;                        // connected fluid region of each fluid cell
  int regions = 0;
  std::vector<int> slab;                          // z-layer bounds of the slabs (threads + 1)
  std::vector<int> halo, halo_start, halo_cells;  // solid cells next to fluid and their fluid neighbours (CSR)
  std::vector<int> inflow, outflow;               // port cells
  bool topology_dirty = true, walls_dirty = true, ports_dirty = true;

  Field3 a, b, c;                  // face scratch (double buffers, MacCormack)
  std::vector<double> r, t0, t1;   // cell scratch

  std::unique_ptr<PressureCG> pcg;
  Eigen::SparseMatrix<double> pressure_matrix;
  std::vector<int> pinned;                        // one cell per region, q = 0 (PCG only)
  std::array<std::unique_ptr<DiffusionCG>, 3> dcg;
  std::array<Eigen::SparseMatrix<double>, 3> diffusion_matrix;
  std::array<std::vector<int>, 3> face_row;       // padded face -> row, −1 if not active
  double diffusion_alpha = -1.0;

  // Runs f(k) for every z-layer, one slab per OpenMP thread (the paper's horizontal layers).
  template <class F>
  void for_layers(F&& f) const {
    const int slabs = static_cast<int>(slab.size()) - 1;
    if (slabs <= 1) {
      for (int k = slab.front(); k < slab.back(); ++k) f(k);
      return;
    }
#pragma omp parallel num_threads(slabs)
    {
      const int nt = omp_get_num_threads();
      for (int s = omp_get_thread_num(); s < slabs; s += nt)
        for (int k = slab[s]; k < slab[s + 1]; ++k) f(k);
    }
  }
};

namespace {

// Trilinear sample of a padded field at continuous grid coordinates X (cell units). comp 0..2: the
// MAC face component, 3: a cell-centred scalar. X is clamped to the grid box. lo/hi receive the
// extremes of the 8 stencil values (MacCormack limiter).
double sample(const Grid& g, const std::vector<double>& f, int comp, Eigen::Vector3d X, double* lo = nullptr,
              double* hi = nullptr) {
  int i0[3];
  double t[3];
  for (int d = 0; d < 3; ++d) {
    const int n = g.cells[d];
    const double x = std::clamp(X[d], 0.0, static_cast<double>(n));
    const double off = (comp == d) ? 0.0 : 0.5;
    const double fd = x - off;
    int i = static_cast<int>(std::floor(fd));
    if (i > n - 1) i = n - 1;
    i0[d] = i;
    t[d] = fd - i;
  }
  const int sy = g.stride(1), sz = g.stride(2);
  const int base = g.index(i0[0], i0[1], i0[2]);
  const double v000 = f[base], v100 = f[base + 1], v010 = f[base + sy], v110 = f[base + 1 + sy];
  const double v001 = f[base + sz], v101 = f[base + 1 + sz], v011 = f[base + sy + sz], v111 = f[base + 1 + sy + sz];
  if (lo) {
    *lo = std::min({v000, v100, v010, v110, v001, v101, v011, v111});
    *hi = std::max({v000, v100, v010, v110, v001, v101, v011, v111});
  }
  const double x00 = v000 + t[0] * (v100 - v000), x10 = v010 + t[0] * (v110 - v010);
  const double x01 = v001 + t[0] * (v101 - v001), x11 = v011 + t[0] * (v111 - v011);
  const double y0 = x00 + t[1] * (x10 - x00), y1 = x01 + t[1] * (x11 - x01);
  return y0 + t[2] * (y1 - y0);
}

Eigen::Vector3d sample_velocity(const Grid& g, const Field3& u, const Eigen::Vector3d& X) {
  return {sample(g, u[0], 0, X), sample(g, u[1], 1, X), sample(g, u[2], 2, X)};
}

// Grid coordinates of the lower a-face of padded cell n.
Eigen::Vector3d face_point(const Grid& g, int a, int n) {
  const Eigen::Vector3i c = g.cell_of_index(n);
  Eigen::Vector3d X(c.x() + 0.5, c.y() + 0.5, c.z() + 0.5);
  X[a] -= 0.5;
  return X;
}

// Velocity at the lower a-face of cell n: its own component, and the other two as the mean of the
// four surrounding faces (what trilinear interpolation gives at that point, at a quarter of the cost).
Eigen::Vector3d face_velocity(const Grid& g, const Field3& u, int a, int n) {
  Eigen::Vector3d v;
  const int sa = g.stride(a);
  for (int b = 0; b < 3; ++b) {
    if (b == a) {
      v[b] = u[a][n];
    } else {
      const int sb = g.stride(b);
      const auto& f = u[b];
      v[b] = 0.25 * (f[n] + f[n + sb] + f[n - sa] + f[n - sa + sb]);
    }
  }
  return v;
}

// Velocity at the centre of cell n: mean of the two faces per component.
Eigen::Vector3d cell_velocity(const Grid& g, const Field3& u, int n) {
  return {0.5 * (u[0][n] + u[0][n + 1]), 0.5 * (u[1][n] + u[1][n + g.stride(1)]), 0.5 * (u[2][n] + u[2][n + g.stride(2)])};
}

// Departure point of the characteristic through X (grid units) with velocity v there: X − Δt v/h
// (Euler) or through the RK2 midpoint; sign = −1 traces forward.
Eigen::Vector3d backtrace(const Grid& g, const Field3& u, const Eigen::Vector3d& X, const Eigen::Vector3d& v,
                          double dt_over_h, Backtrace bt, double sign = 1.0) {
  if (bt == Backtrace::kEuler) return X - sign * dt_over_h * v;
  const Eigen::Vector3d mid = X - 0.5 * sign * dt_over_h * v;
  return X - sign * dt_over_h * sample_velocity(g, u, mid);
}

}  // namespace

// Keeps the derived topology, the wall values in every face buffer and the port cells current.
static void ensure_current(const StableFluidsModel& m, StableFluidsState& s, StableFluids::Work& w);

StableFluids::StableFluids(StableFluidsModel model, const CellMask& mask)
    : model_(std::move(model)), work_(std::make_unique<Work>()) {
  validate(model_);
  const int size = model_.grid.padded_size();
  for (int a = 0; a < 3; ++a) {
    state_.wall_velocity_m_s[a].assign(size, 0.0);
    state_.velocity_m_s[a].assign(size, 0.0);
    work_->a[a].assign(size, 0.0);
    work_->b[a].assign(size, 0.0);
    work_->c[a].assign(size, 0.0);
  }
  state_.q_m2_s.assign(size, 0.0);
  state_.pressure_Pa.assign(size, 0.0);
  state_.blood.assign(size, 0.0);
  state_.source_1_s.assign(size, 0.0);
  work_->r.assign(size, 0.0);
  work_->t0.assign(size, 0.0);
  work_->t1.assign(size, 0.0);
  state_.particle_positions_m.resize(3, 0);
  state_.particle_velocities_m_s.resize(3, 0);
  state_.particle_seeds_m.resize(3, 0);
  state_.commands = model_.initial_commands;
  state_.T_world_tip = model_.initial_T_world_tip;
  set_mask(mask);
  reset();
}

StableFluids::~StableFluids() = default;

void StableFluids::set_mask(const CellMask& mask) {
  const Grid& g = model_.grid;
  require(static_cast<int>(mask.size()) == g.num_cells(), "mask", "mask size does not match the grid");
  const std::uint8_t wall = model_.wall == WallSlip::kNoSlip ? kWall : kSlipWall;
  std::vector<std::uint8_t> cell(g.padded_size(), wall);
  for (int k = -1; k <= g.nz(); ++k)
    for (int j = -1; j <= g.ny(); ++j)
      for (int i = -1; i <= g.nx(); ++i) {
        const int n = g.index(i, j, k);
        if (g.contains_cell(i, j, k)) {
          cell[n] = mask[g.dense_index(i, j, k)] ? kFluid : wall;
        } else {
          const bool out[3] = {i < 0 || i >= g.nx(), j < 0 || j >= g.ny(), k < 0 || k >= g.nz()};
          for (int a = 0; a < 3; ++a)
            if (out[a] && model_.slip_box_faces[a]) cell[n] = kSlipWall;
        }
      }
  if (cell != state_.cell) {
    state_.cell = std::move(cell);
    work_->topology_dirty = work_->walls_dirty = work_->ports_dirty = true;
  }
  ensure_current(model_, state_, *work_);
}

namespace {

void rebuild_topology(const StableFluidsModel& m, const StableFluidsState& s, StableFluids::Work& w);

}  // namespace


void StableFluids::set_wall_velocity(int i, int j, int k, const Eigen::Vector3d& v) {
  const Grid& g = model_.grid;
  require(i >= -1 && j >= -1 && k >= -1 && i <= g.nx() && j <= g.ny() && k <= g.nz(), "cell",
          "cell index outside the padded grid");
  require(v.allFinite(), "wall_velocity_m_s", "must be finite");
  const int n = g.index(i, j, k);
  for (int a = 0; a < 3; ++a) state_.wall_velocity_m_s[a][n] = v[a];
  work_->walls_dirty = true;
  ensure_current(model_, state_, *work_);
}

void StableFluids::set_velocity(const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& field) {
  ensure_current(model_, state_, *work_);
  const Grid& g = model_.grid;
  for (int a = 0; a < 3; ++a)
    for (int n : work_->active[a]) {
      const Eigen::Vector3d x = g.origin_m + g.spacing_m * face_point(g, a, n);
      const double v = field(x)[a];
      require(std::isfinite(v), "velocity_m_s", "non-finite initial velocity", n);
      state_.velocity_m_s[a][n] = v;
    }
}

void StableFluids::set_blood(const std::function<double(const Eigen::Vector3d&)>& concentration) {
  const Grid& g = model_.grid;
  for (int n : work_->fluid) {
    const Eigen::Vector3i c = g.cell_of_index(n);
    const double v = concentration(g.cell_centre_m(c.x(), c.y(), c.z()));
    require(std::isfinite(v) && v >= 0.0, "blood", "concentration must be finite and >= 0", n);
    state_.blood[n] = v;
  }
}

double StableFluids::blood_volume_m3() const {
  double sum = 0.0;
  for (int n : work_->fluid) sum += state_.blood[n];
  return sum * std::pow(model_.grid.spacing_m, 3);
}

namespace {

void rebuild_topology(const StableFluidsModel& m, const StableFluidsState& s, StableFluids::Work& w) {
  const Grid& g = m.grid;
  const int size = g.padded_size(), nz = g.nz();
  const auto& cell = s.cell;
  auto layer_of = [&](int n) { return n / g.stride(2) - 1; };
  for (int a = 0; a < 3; ++a) {
    const int st = g.stride(a);
    auto& face = w.face[a];
    face.assign(size, kSolidNoSlip);
    w.active[a].clear();
    for (int n = st; n < size; ++n) {
      const bool fa = cell[n - st] == kFluid, fb = cell[n] == kFluid;
      if (fa && fb) {
        face[n] = kActive;
        w.active[a].push_back(n);
      } else if (fa || fb) {
        face[n] = kBoundary;
      } else {
        face[n] = (cell[n - st] == kSlipWall || cell[n] == kSlipWall) ? kSolidSlip : kSolidNoSlip;
      }
    }
    w.active_layer[a].assign(nz + 1, 0);
    size_t p = 0;
    for (int k = 0; k <= nz; ++k) {
      while (p < w.active[a].size() && layer_of(w.active[a][p]) < k) ++p;
      w.active_layer[a][k] = static_cast<int>(p);
    }
    w.active_layer[a][nz] = static_cast<int>(w.active[a].size());
    w.face_X[a].resize(w.active[a].size());
    w.face_colour[a].resize(w.active[a].size());
    for (size_t q = 0; q < w.active[a].size(); ++q) {
      const Eigen::Vector3i c = g.cell_of_index(w.active[a][q]);
      w.face_X[a][q] = face_point(g, a, w.active[a][q]);
      w.face_colour[a][q] = static_cast<std::uint8_t>((c.x() + c.y() + c.z()) & 1);
    }
  }
  w.fluid.clear();
  w.ordinal.assign(size, -1);
  for (int n = 0; n < size; ++n)
    if (cell[n] == kFluid) {
      w.ordinal[n] = static_cast<int>(w.fluid.size());
      w.fluid.push_back(n);
    }
  w.fluid_layer.assign(nz + 1, 0);
  {
    size_t p = 0;
    for (int k = 0; k <= nz; ++k) {
      while (p < w.fluid.size() && layer_of(w.fluid[p]) < k) ++p;
      w.fluid_layer[k] = static_cast<int>(p);
    }
    w.fluid_layer[nz] = static_cast<int>(w.fluid.size());
  }
  const int nf = static_cast<int>(w.fluid.size());
  const int strides[6] = {1, -1, g.stride(1), -g.stride(1), g.stride(2), -g.stride(2)};
  w.neighbours.assign(nf, 0);
  w.inv_neighbours.assign(nf, 0.0);
  w.fluid_colour.resize(nf);
  for (int f = 0; f < nf; ++f) {
    for (int d = 0; d < 6; ++d) w.neighbours[f] += cell[w.fluid[f] + strides[d]] == kFluid;
    if (w.neighbours[f] > 0) w.inv_neighbours[f] = 1.0 / w.neighbours[f];
    const Eigen::Vector3i c = g.cell_of_index(w.fluid[f]);
    w.fluid_colour[f] = static_cast<std::uint8_t>((c.x() + c.y() + c.z()) & 1);
  }
  // Hydrostatic pressure about the fluid centroid.
  {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3d> x(nf);
    for (int f = 0; f < nf; ++f) {
      const Eigen::Vector3i c = g.cell_of_index(w.fluid[f]);
      x[f] = g.cell_centre_m(c.x(), c.y(), c.z());
      centroid += x[f];
    }
    if (nf > 0) centroid /= nf;
    w.centroid_m = centroid;
    w.hydrostatic_Pa.resize(nf);
    for (int f = 0; f < nf; ++f) w.hydrostatic_Pa[f] = m.density_kg_m3 * m.gravity_m_s2.dot(x[f] - centroid);
  }
  // Cell scratch is zero outside the fluid (the pressure sweeps rely on it).
  std::fill(w.r.begin(), w.r.end(), 0.0);
  std::fill(w.t0.begin(), w.t0.end(), 0.0);
  std::fill(w.t1.begin(), w.t1.end(), 0.0);
  // Connected regions (flood fill): each is its own Neumann problem.
  w.region.assign(nf, -1);
  w.regions = 0;
  std::vector<int> stack;
  for (int f0 = 0; f0 < nf; ++f0) {
    if (w.region[f0] >= 0) continue;
    const int id = w.regions++;
    w.region[f0] = id;
    stack.assign(1, f0);
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      for (int d = 0; d < 6; ++d) {
        const int o = w.ordinal[w.fluid[f] + strides[d]];
        if (o >= 0 && w.region[o] < 0) {
          w.region[o] = id;
          stack.push_back(o);
        }
      }
    }
  }
  // Slabs of near equal fluid-cell count (spec §3.6).
  const int slabs = std::max(1, std::min(m.threads, nz));
  w.slab.assign(slabs + 1, nz);
  w.slab[0] = 0;
  for (int t = 1; t < slabs; ++t) {
    const double target = static_cast<double>(nf) * t / slabs;
    int k = w.slab[t - 1];
    while (k < nz && w.fluid_layer[k + 1] <= target) ++k;
    w.slab[t] = std::max(k, w.slab[t - 1]);
  }
  if (nf == 0) {  // no fluid: plain equal split
    for (int t = 1; t < slabs; ++t) w.slab[t] = nz * t / slabs;
  }
  // Solid cells in the 26-neighbourhood of fluid: blood is extrapolated into them before advection.
  w.halo.clear();
  w.halo_start.assign(1, 0);
  w.halo_cells.clear();
  for (int k = -1; k <= g.nz(); ++k)
    for (int j = -1; j <= g.ny(); ++j)
      for (int i = -1; i <= g.nx(); ++i) {
        const int n = g.index(i, j, k);
        if (cell[n] == kFluid) continue;
        const size_t before = w.halo_cells.size();
        for (int dk = -1; dk <= 1; ++dk)
          for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di) {
              const int ii = i + di, jj = j + dj, kk = k + dk;
              if (!g.contains_cell(ii, jj, kk)) continue;
              const int o = g.index(ii, jj, kk);
              if (cell[o] == kFluid) w.halo_cells.push_back(o);
            }
        if (w.halo_cells.size() > before) {
          w.halo.push_back(n);
          w.halo_start.push_back(static_cast<int>(w.halo_cells.size()));
        }
      }
  // Solver caches are invalid.
  w.pcg.reset();
  for (auto& d : w.dcg) d.reset();
  w.diffusion_alpha = -1.0;
}

// Normal face velocity of a boundary face = the solid cell's; solid faces carry the mean wall
// velocity of their two cells (used as the no-slip wall value and by interpolation).
void apply_walls(const StableFluidsModel& m, const StableFluidsState& s, const StableFluids::Work& w, Field3& u) {
  const Grid& g = m.grid;
  const int size = g.padded_size();
  for (int a = 0; a < 3; ++a) {
    const int st = g.stride(a);
    const auto& wv = s.wall_velocity_m_s[a];
    const auto& face = w.face[a];
    auto& f = u[a];
    for (int n = 0; n < size; ++n) {
      if (face[n] == kActive) continue;
      if (n < st) {
        f[n] = wv[n];
      } else if (face[n] == kBoundary) {
        f[n] = s.cell[n] == kFluid ? wv[n - st] : wv[n];
      } else {
        f[n] = 0.5 * (wv[n - st] + wv[n]);
      }
    }
  }
}

void select_ports(const StableFluidsModel& m, const StableFluidsState& s, StableFluids::Work& w) {
  const Grid& g = m.grid;
  auto in_sphere = [&](const Eigen::Vector3d& c, double radius, std::vector<int>& out) {
    out.clear();
    double best = 1e300;
    int nearest = -1;
    for (int n : w.fluid) {
      const Eigen::Vector3i ijk = g.cell_of_index(n);
      const double d = (g.cell_centre_m(ijk.x(), ijk.y(), ijk.z()) - c).norm();
      if (d <= radius) out.push_back(n);
      if (d < best) best = d, nearest = n;
    }
    if (out.empty() && nearest >= 0) out.push_back(nearest);
  };
  const Eigen::Vector3d tip = s.T_world_tip.translation();
  const Eigen::Vector3d axis = s.T_world_tip.linear().col(2).normalized();
  in_sphere(tip, m.inflow_radius_m, w.inflow);
  in_sphere(tip - m.outflow_offset_m * axis, m.outflow_radius_m, w.outflow);
}

}  // namespace

static void ensure_current(const StableFluidsModel& m, StableFluidsState& s, StableFluids::Work& w) {
  if (w.topology_dirty) {
    rebuild_topology(m, s, w);
    w.topology_dirty = false;
    w.walls_dirty = w.ports_dirty = true;
    // Fields live only in fluid cells.
    for (int n = 0; n < m.grid.padded_size(); ++n)
      if (s.cell[n] != kFluid) s.blood[n] = s.q_m2_s[n] = s.pressure_Pa[n] = s.source_1_s[n] = 0.0;
  }
  if (w.walls_dirty) {
    apply_walls(m, s, w, s.velocity_m_s);
    apply_walls(m, s, w, w.a);
    apply_walls(m, s, w, w.b);
    apply_walls(m, s, w, w.c);
    w.walls_dirty = false;
  }
  if (w.ports_dirty) {
    select_ports(m, s, w);
    w.ports_dirty = false;
  }
}

int StableFluids::fluid_cell_count() const {
  return static_cast<int>(work_->fluid.size());
}

// ---------------------------------------------------------------------------------------------------
// Diffusion: (I − νΔt ∇²_h) u² = u¹ per component on the active faces. Neighbour faces: active or
// boundary faces enter with their value; a solid face across a no-slip wall is the ghost 2u_w − u
// (wall half-way), across a free-slip wall the mirror u (spec §3.3.2, §3.4).
void StableFluids::diffuse(double dt_s) {
  require(dt_s > 0.0 && std::isfinite(dt_s), "dt_s", "time step must be positive and finite");
  ensure_current(model_, state_, *work_);
  Work& w = *work_;
  const Grid& g = model_.grid;
  const double alpha = model_.kinematic_viscosity_m2_s() * dt_s / (g.spacing_m * g.spacing_m);
  if (!(alpha > 0.0)) return;
  const int st[3] = {g.stride(0), g.stride(1), g.stride(2)};
  for (int a = 0; a < 3; ++a) {
    const auto& face = w.face[a];
    const std::vector<double>& b = state_.velocity_m_s[a];
    const auto& act = w.active[a];
    const auto& lay = w.active_layer[a];
    if (model_.diffusion.solver == LinearSolver::kPCG) {
      if (w.diffusion_alpha != alpha || !w.dcg[a]) {
        w.face_row[a].assign(g.padded_size(), -1);
        for (size_t r = 0; r < act.size(); ++r) w.face_row[a][act[r]] = static_cast<int>(r);
        std::vector<Eigen::Triplet<double>> trip;
        trip.reserve(act.size() * 7);
        for (size_t r = 0; r < act.size(); ++r) {
          const int n = act[r];
          double dg = 1.0 + 6.0 * alpha;
          for (int d = 0; d < 3; ++d)
            for (int sgn = -1; sgn <= 1; sgn += 2) {
              const int m = n + sgn * st[d];
              if (face[m] == kActive) trip.emplace_back(static_cast<int>(r), w.face_row[a][m], -alpha);
              else if (face[m] == kSolidNoSlip) dg += alpha;
              else if (face[m] == kSolidSlip) dg -= alpha;
            }
          trip.emplace_back(static_cast<int>(r), static_cast<int>(r), dg);
        }
        w.diffusion_matrix[a].resize(static_cast<int>(act.size()), static_cast<int>(act.size()));
        w.diffusion_matrix[a].setFromTriplets(trip.begin(), trip.end());
        w.dcg[a] = std::make_unique<DiffusionCG>();
        w.dcg[a]->setTolerance(model_.diffusion.tolerance);
        w.dcg[a]->setMaxIterations(model_.diffusion.iterations);
        w.dcg[a]->compute(w.diffusion_matrix[a]);
      }
      Eigen::VectorXd rhs(act.size()), x0(act.size());
      for (size_t r = 0; r < act.size(); ++r) {
        const int n = act[r];
        double known = 0.0;
        for (int d = 0; d < 3; ++d)
          for (int sgn = -1; sgn <= 1; sgn += 2) {
            const int m = n + sgn * st[d];
            if (face[m] == kBoundary) known += b[m];
            else if (face[m] == kSolidNoSlip) known += 2.0 * b[m];
          }
        rhs[r] = b[n] + alpha * known;
        x0[r] = b[n];
      }
      const Eigen::VectorXd x = w.dcg[a]->solveWithGuess(rhs, x0);
      for (size_t r = 0; r < act.size(); ++r) state_.velocity_m_s[a][act[r]] = x[r];
      continue;
    }
    // Per active face: which neighbours enter with their value, the no-slip wall constant and
    // 1/(1 + α (6 + #no-slip − #free-slip)).
    auto& known = w.face_known[a];
    auto& cst = w.face_const[a];
    auto& inv_diag = w.face_diag[a];
    known.resize(act.size());
    cst.resize(act.size());
    inv_diag.resize(act.size());
    const int off[6] = {st[0], -st[0], st[1], -st[1], st[2], -st[2]};
    for (size_t p = 0; p < act.size(); ++p) {
      std::uint8_t mask = 0;
      double c = 0.0, k = 6.0;
      for (int d = 0; d < 6; ++d) {
        const int m = act[p] + off[d];
        if (face[m] <= kBoundary) mask |= static_cast<std::uint8_t>(1u << d);
        else if (face[m] == kSolidNoSlip) c += 2.0 * b[m], k += 1.0;
        else k -= 1.0;
      }
      known[p] = mask;
      cst[p] = alpha * c;
      inv_diag[p] = 1.0 / (1.0 + alpha * k);
    }
    auto relax = [&](const std::vector<double>& x, int p) {
      const int n = act[p];
      const std::uint8_t mask = known[p];
      double sum = 0.0;
      for (int d = 0; d < 6; ++d) sum += (mask >> d & 1u) ? x[n + off[d]] : 0.0;
      return (b[n] + alpha * sum + cst[p]) * inv_diag[p];
    };
    std::vector<double>& x = w.a[a];
    std::vector<double>& y = w.b[a];
    for (int n : act) x[n] = b[n];
    const int iters = model_.diffusion.iterations;
    if (model_.diffusion.solver == LinearSolver::kJacobi) {
      for (int it = 0; it < iters; ++it) {
        w.for_layers([&](int k) {
          for (int p = lay[k]; p < lay[k + 1]; ++p) y[act[p]] = relax(x, p);
        });
        std::swap(x, y);
      }
    } else {
      const auto& colours = w.face_colour[a];
      const double omega = model_.diffusion.relaxation;
      for (int it = 0; it < iters; ++it)
        for (int colour = 0; colour < 2; ++colour)
          w.for_layers([&](int k) {
            for (int p = lay[k]; p < lay[k + 1]; ++p)
              if (colours[p] == colour) x[act[p]] = (1.0 - omega) * x[act[p]] + omega * relax(x, p);
          });
    }
    std::swap(state_.velocity_m_s[a], x);
  }
  w.diffusion_alpha = alpha;
}

// ---------------------------------------------------------------------------------------------------
// Self-advection u³(x) = u²(x − Δt u²(x)) on the active faces; MacCormack adds the error estimate
// ½(φ − φ̃) of a forward-then-backward trace, limited to the stencil's extremes (Selle et al. 2008,
// "An Unconditionally Stable MacCormack Method", eqs. 6–8), which keeps it bounded at any CFL.
void StableFluids::advect(double dt_s) {
  require(dt_s > 0.0 && std::isfinite(dt_s), "dt_s", "time step must be positive and finite");
  ensure_current(model_, state_, *work_);
  Work& w = *work_;
  const Grid& g = model_.grid;
  const double s = dt_s / g.spacing_m;
  const Field3& u = state_.velocity_m_s;
  const bool mac = model_.advection == Advection::kMacCormack;
  Field3& hat = w.a;   // φ̂ (semi-Lagrangian)
  for (int a = 0; a < 3; ++a) {
    const auto& act = w.active[a];
    const auto& lay = w.active_layer[a];
    w.for_layers([&](int k) {
      for (int p = lay[k]; p < lay[k + 1]; ++p) {
        const Eigen::Vector3d X0 = backtrace(g, u, w.face_X[a][p], face_velocity(g, u, a, act[p]), s, model_.backtrace);
        hat[a][act[p]] = sample(g, u[a], a, X0);
      }
    });
  }
  if (mac) {
    Field3& out = w.b;
    for (int a = 0; a < 3; ++a) {
      const auto& act = w.active[a];
      const auto& lay = w.active_layer[a];
      w.for_layers([&](int k) {
        for (int p = lay[k]; p < lay[k + 1]; ++p) {
          const int n = act[p];
          const Eigen::Vector3d& X = w.face_X[a][p];
          const Eigen::Vector3d v = face_velocity(g, u, a, n);
          const Eigen::Vector3d X0 = backtrace(g, u, X, v, s, model_.backtrace);
          double lo, hi;
          sample(g, u[a], a, X0, &lo, &hi);
          const Eigen::Vector3d X1 = backtrace(g, u, X, v, s, model_.backtrace, -1.0);  // forward trace
          const double tilde = sample(g, hat[a], a, X1);
          out[a][n] = std::clamp(hat[a][n] + 0.5 * (u[a][n] - tilde), lo, hi);
        }
      });
    }
    std::swap(state_.velocity_m_s, out);
  } else {
    std::swap(state_.velocity_m_s, hat);
  }
}

// ---------------------------------------------------------------------------------------------------
// Projection: ∇²_h q = ∇_h·u − s with ∂q/∂n = 0 at walls, u ← u − ∇_h q (spec §3.3.4). The mean of
// the right-hand side is removed per connected region (the distension share, spec §3.4).
FluidStepReport StableFluids::project(double dt_s) {
  require(dt_s > 0.0 && std::isfinite(dt_s), "dt_s", "time step must be positive and finite");
  ensure_current(model_, state_, *work_);
  Work& w = *work_;
  const Grid& g = model_.grid;
  const double h = g.spacing_m, h2 = h * h;
  const int st[3] = {g.stride(0), g.stride(1), g.stride(2)};
  const int strides[6] = {1, -1, st[1], -st[1], st[2], -st[2]};
  Field3& u = state_.velocity_m_s;
  std::vector<double>& r = w.r;
  std::vector<double>& q = state_.q_m2_s;
  std::vector<double>& src = state_.source_1_s;
  const int nf = static_cast<int>(w.fluid.size());
  FluidStepReport rep;
  rep.fluid_cells = nf;
  if (nf == 0) return rep;
  auto divergence = [&](int n) {
    return (u[0][n + st[0]] - u[0][n] + u[1][n + st[1]] - u[1][n] + u[2][n + st[2]] - u[2][n]) / h;
  };
  w.for_layers([&](int k) {
    for (int p = w.fluid_layer[k]; p < w.fluid_layer[k + 1]; ++p) {
      const int n = w.fluid[p];
      r[n] = divergence(n) - src[n];
    }
  });
  // Per-region means, summed in cell order (deterministic for any thread count).
  std::vector<double> sum(w.regions, 0.0), count(w.regions, 0.0);
  for (int f = 0; f < nf; ++f) {
    sum[w.region[f]] += r[w.fluid[f]];
    count[w.region[f]] += 1.0;
  }
  double norm_before = 0.0;
  for (int f = 0; f < nf; ++f) {
    const int n = w.fluid[f];
    const double mean = sum[w.region[f]] / count[w.region[f]];
    r[n] -= mean;
    src[n] += mean;  // effective source, so that max_divergence_1_s() measures the same residual
    norm_before += r[n] * r[n];
  }
  const auto& nb = w.neighbours;
  // Unknown: the increment δq (incremental scheme, initial guess 0) or q itself (warm start).
  const bool incremental = model_.incremental_pressure;
  std::vector<double>& dq = w.t0;
  for (int n : w.fluid) dq[n] = incremental ? 0.0 : q[n];
  if (model_.pressure.solver == LinearSolver::kPCG) {
    if (!w.pcg) {
      w.pinned.assign(w.regions, -1);
      for (int f = 0; f < nf; ++f)
        if (w.pinned[w.region[f]] < 0) w.pinned[w.region[f]] = f;
      std::vector<char> is_pinned(nf, 0);
      for (int f : w.pinned) is_pinned[f] = 1;
      std::vector<Eigen::Triplet<double>> trip;
      trip.reserve(static_cast<size_t>(nf) * 7);
      for (int f = 0; f < nf; ++f) {
        if (is_pinned[f]) {
          trip.emplace_back(f, f, 1.0);
          continue;
        }
        trip.emplace_back(f, f, static_cast<double>(nb[f]));
        for (int d = 0; d < 6; ++d) {
          const int o = w.ordinal[w.fluid[f] + strides[d]];
          if (o >= 0 && !is_pinned[o]) trip.emplace_back(f, o, -1.0);
        }
      }
      w.pressure_matrix.resize(nf, nf);
      w.pressure_matrix.setFromTriplets(trip.begin(), trip.end());
      w.pcg = std::make_unique<PressureCG>();
      w.pcg->setTolerance(model_.pressure.tolerance);
      w.pcg->setMaxIterations(model_.pressure.iterations);
      w.pcg->compute(w.pressure_matrix);
      if (w.pcg->info() != Eigen::Success) throw Error("pressure preconditioner failed", {"", 0, "pressure_solver", -1});
    }
    Eigen::VectorXd rhs(nf), x0(nf);
    for (int f = 0; f < nf; ++f) {
      rhs[f] = -h2 * r[w.fluid[f]];
      x0[f] = incremental ? 0.0 : q[w.fluid[f]];
    }
    for (int f : w.pinned) {
      rhs[f] = 0.0;
      x0[f] = 0.0;
    }
    const Eigen::VectorXd x = w.pcg->solveWithGuess(rhs, x0);
    for (int f = 0; f < nf; ++f) dq[w.fluid[f]] = x[f];
    rep.pressure_iterations = static_cast<int>(w.pcg->iterations());
  } else {
    const int iters = model_.pressure.iterations;
    // Solid entries of the iterate are zero, so the sum over all six neighbours is the sum over the
    // fluid ones (Neumann walls drop out of the stencil).
    auto update = [&](const std::vector<double>& x, int f) {
      const int n = w.fluid[f];
      const double s = x[n + strides[0]] + x[n + strides[1]] + x[n + strides[2]] + x[n + strides[3]] +
                       x[n + strides[4]] + x[n + strides[5]];
      return (s - h2 * r[n]) * w.inv_neighbours[f];
    };
    if (model_.pressure.solver == LinearSolver::kJacobi) {
      std::vector<double>& y = w.t1;
      for (int it = 0; it < iters; ++it) {
        w.for_layers([&](int k) {
          for (int f = w.fluid_layer[k]; f < w.fluid_layer[k + 1]; ++f) {
            const int n = w.fluid[f];
            y[n] = (1.0 - kPressureJacobiOmega) * dq[n] + kPressureJacobiOmega * update(dq, f);
          }
        });
        std::swap(dq, y);
      }
    } else {
      const double omega = model_.pressure.relaxation;
      for (int it = 0; it < iters; ++it)
        for (int colour = 0; colour < 2; ++colour)
          w.for_layers([&](int k) {
            for (int f = w.fluid_layer[k]; f < w.fluid_layer[k + 1]; ++f)
              if (w.fluid_colour[f] == colour) {
                const int n = w.fluid[f];
                dq[n] = (1.0 - omega) * dq[n] + omega * update(dq, f);
              }
          });
    }
    rep.pressure_iterations = iters;
  }
  for (int a = 0; a < 3; ++a) {
    const auto& act = w.active[a];
    const auto& lay = w.active_layer[a];
    const int sa = st[a];
    w.for_layers([&](int k) {
      for (int p = lay[k]; p < lay[k + 1]; ++p) {
        const int n = act[p];
        u[a][n] -= (dq[n] - dq[n - sa]) / h;
      }
    });
  }
  for (int n : w.fluid) q[n] = incremental ? q[n] + dq[n] : dq[n];
  double norm_after = 0.0, max_div = 0.0;
  for (int f = 0; f < nf; ++f) {
    const int n = w.fluid[f];
    const double e = divergence(n) - src[n];
    norm_after += e * e;
    max_div = std::max(max_div, std::abs(e));
  }
  rep.max_divergence_1_s = max_div;
  rep.pressure_residual = norm_before > 0.0 ? std::sqrt(norm_after / norm_before) : 0.0;
  // Pressure field: P_cav + ρ (q − q̄)/Δt.
  double qmean = 0.0;
  for (int n : w.fluid) qmean += q[n];
  qmean /= nf;
  const double scale = model_.density_kg_m3 / dt_s;
  for (int f = 0; f < nf; ++f) {
    const int n = w.fluid[f];
    state_.pressure_Pa[n] = state_.hydraulics.cavity_pressure_Pa + scale * (q[n] - qmean) + w.hydrostatic_Pa[f];
  }
  return rep;
}

double StableFluids::max_divergence_1_s() const {
  const Grid& g = model_.grid;
  const auto& u = state_.velocity_m_s;
  double m = 0.0;
  for (int n : work_->fluid) {
    const double d = (u[0][n + 1] - u[0][n] + u[1][n + g.stride(1)] - u[1][n] + u[2][n + g.stride(2)] - u[2][n]) /
                     g.spacing_m;
    m = std::max(m, std::abs(d - state_.source_1_s[n]));
  }
  return m;
}

// ---------------------------------------------------------------------------------------------------
FluidStepReport StableFluids::step(double dt_s) {
  require(dt_s > 0.0 && std::isfinite(dt_s), "dt_s", "time step must be positive and finite");
  ensure_current(model_, state_, *work_);
  Work& w = *work_;
  const Grid& g = model_.grid;
  const double h = g.spacing_m, cell_volume = h * h * h;
  std::vector<std::string> warnings;

  // 0. Lumped hydraulics: cavity pressure and the port flows of this step.
  state_.hydraulics = step_hydraulics(model_.hydraulics, state_.hydraulics, state_.commands, dt_s, &warnings);
  const double q_in = state_.hydraulics.inflow_m3_s, q_out = state_.hydraulics.outflow_m3_s;

  // 1. External force: the inflow jet, Dirichlet face velocity (Q_in/A_in) n̂ in the inflow cells;
  //    port sources s for the projection.
  std::fill(state_.source_1_s.begin(), state_.source_1_s.end(), 0.0);
  if (!w.fluid.empty()) {
    const Eigen::Vector3d axis = state_.T_world_tip.linear().col(2).normalized();
    const double area = std::max(kPi * model_.inflow_radius_m * model_.inflow_radius_m, h * h);
    const Eigen::Vector3d jet = (q_in / area) * axis;
    for (int n : w.inflow) {
      if (q_in != 0.0)
        for (int a = 0; a < 3; ++a)
          for (int m : {n, n + g.stride(a)})
            if (w.face[a][m] == kActive) state_.velocity_m_s[a][m] = jet[a];
      state_.source_1_s[n] += q_in / (cell_volume * w.inflow.size());
    }
    for (int n : w.outflow) state_.source_1_s[n] -= q_out / (cell_volume * w.outflow.size());
  }

  // Incremental pressure: −Δt∇pⁿ/ρ = −(Δt/Δt_prev) ∇qⁿ on the active faces; q rescaled to this Δt.
  if (model_.incremental_pressure && state_.last_dt_s > 0.0) {
    const double ratio = dt_s / state_.last_dt_s;
    std::vector<double>& q = state_.q_m2_s;
    for (int n : w.fluid) q[n] *= ratio;
    for (int a = 0; a < 3; ++a) {
      const int sa = g.stride(a);
      const auto& act = w.active[a];
      const auto& lay = w.active_layer[a];
      w.for_layers([&](int k) {
        for (int p = lay[k]; p < lay[k + 1]; ++p) state_.velocity_m_s[a][act[p]] -= (q[act[p]] - q[act[p] - sa]) / h;
      });
    }
  }

  // 2.–4. Diffuse, (optionally project), advect, project.
  diffuse(dt_s);
  if (model_.intermediate_projection) {
    const std::vector<double> s = state_.source_1_s;
    project(dt_s);
    state_.source_1_s = s;
  }
  advect(dt_s);
  FluidStepReport rep = project(dt_s);

  // Blood: saturating source c ← 1 − (1 − c) e^(−S Δt), advection with uⁿ⁺¹, implicit diffusion.
  {
    std::vector<double>& c = state_.blood;
    bool any = std::any_of(c.begin(), c.end(), [](double v) { return v != 0.0; });
    for (const BleedingSource& b : state_.bleeding) {
      const double keep = std::exp(-b.rate_1_s * dt_s);
      int nearest = -1, inside = 0;
      double best = 1e300;
      for (int n : w.fluid) {
        const Eigen::Vector3i ijk = g.cell_of_index(n);
        const double d = (g.cell_centre_m(ijk.x(), ijk.y(), ijk.z()) - b.position_m).norm();
        if (d <= b.radius_m) c[n] = 1.0 - (1.0 - c[n]) * keep, ++inside;
        if (d < best) best = d, nearest = n;
      }
      if (inside == 0 && nearest >= 0) c[nearest] = 1.0 - (1.0 - c[nearest]) * keep;
      any = any || nearest >= 0;
    }
    if (any) {
      // Blood volume before transport, less what the outflow port carries away this step.
      double before = 0.0, carried = 0.0;
      for (int n : w.fluid) before += c[n];
      for (int n : w.outflow) carried += c[n];
      const double expected = std::max(0.0, before - carried * q_out * dt_s / (cell_volume * w.outflow.size()));
      for (size_t p = 0; p + 1 < w.halo_start.size(); ++p) {
        double s = 0.0;
        for (int o = w.halo_start[p]; o < w.halo_start[p + 1]; ++o) s += c[w.halo_cells[o]];
        c[w.halo[p]] = s / (w.halo_start[p + 1] - w.halo_start[p]);
      }
      std::vector<double>& out = w.t1;
      const double sh = dt_s / h;
      w.for_layers([&](int k) {
        for (int f = w.fluid_layer[k]; f < w.fluid_layer[k + 1]; ++f) {
          const int n = w.fluid[f];
          const Eigen::Vector3i ijk = g.cell_of_index(n);
          const Eigen::Vector3d X(ijk.x() + 0.5, ijk.y() + 0.5, ijk.z() + 0.5);
          const Eigen::Vector3d v = cell_velocity(g, state_.velocity_m_s, n);
          out[n] = sample(g, c, 3, backtrace(g, state_.velocity_m_s, X, v, sh, model_.backtrace));
        }
      });
      for (int n : w.fluid) c[n] = out[n];
      for (int n : w.halo) c[n] = 0.0;
      const double alpha = model_.blood_diffusivity_m2_s * dt_s / (h * h);
      if (alpha > 0.0) {
        const int strides[6] = {1, -1, g.stride(1), -g.stride(1), g.stride(2), -g.stride(2)};
        std::vector<double>& y = w.t1;
        std::vector<double> b0(w.fluid.size());
        for (size_t f = 0; f < w.fluid.size(); ++f) b0[f] = c[w.fluid[f]];
        for (int it = 0; it < model_.diffusion.iterations; ++it) {
          w.for_layers([&](int k) {
            for (int f = w.fluid_layer[k]; f < w.fluid_layer[k + 1]; ++f) {
              const int n = w.fluid[f];
              double s = 0.0;
              for (int d = 0; d < 6; ++d) s += c[n + strides[d]];  // solid cells hold 0 …
              y[n] = (b0[f] + alpha * s) / (1.0 + alpha * w.neighbours[f]);  // … and are not counted
            }
          });
          for (int n : w.fluid) c[n] = y[n];
        }
      }
      // Global mass fixer (semi-Lagrangian transport is not conservative; Priestley 1993, "A
      // quasi-conservative version of the semi-Lagrangian advection scheme", Mon. Weather Rev.
      // 121): rescale to the expected blood volume, c ≤ 1 kept by handing what the cap removes to
      // the cells with head-room, in proportion to 1 − c; the relative defect is reported.
      double after = 0.0;
      for (int n : w.fluid) after += c[n];
      if (after > 0.0) {
        rep.blood_defect = after / expected - 1.0;
        const double scale = expected / after;
        double capped = 0.0, room = 0.0;
        for (int n : w.fluid) {
          const double v = c[n] * scale;
          c[n] = std::min(1.0, v);
          capped += v - c[n];
          room += 1.0 - c[n];
        }
        if (capped > 0.0 && room > 0.0) {
          const double share = std::min(1.0, capped / room);
          for (int n : w.fluid) c[n] += share * (1.0 - c[n]);
        }
      }
    }
  }

  // Debris: exact drag relaxation for a frozen fluid velocity, v ← u + a τ + (v − u − a τ) e^(−Δt/τ),
  // a = g (1 − ρ/ρ_p) buoyancy; a particle whose step would enter a wall stops at the farthest of
  // the step fractions 1/2, 1/4, …, 1/256 that stays in fluid, at rest.
  {
    const double tau = model_.particle_relaxation_s, decay = std::exp(-dt_s / tau);
    const Eigen::Vector3d buoy = model_.gravity_m_s2 * (1.0 - model_.density_kg_m3 / model_.particle_density_kg_m3);
    Eigen::Matrix3Xd& x = state_.particle_positions_m;
    Eigen::Matrix3Xd& v = state_.particle_velocities_m_s;
    const int np = static_cast<int>(x.cols());
#pragma omp parallel for schedule(static) num_threads(model_.threads) if (np > 256)
    for (int p = 0; p < np; ++p) {
      const Eigen::Vector3d uf = sample_velocity(g, state_.velocity_m_s, g.to_grid(x.col(p)));
      const Eigen::Vector3d vn = uf + buoy * tau + (v.col(p) - uf - buoy * tau) * decay;
      auto in_fluid = [&](const Eigen::Vector3d& xq) {
        const Eigen::Vector3d X = g.to_grid(xq);
        const int i = static_cast<int>(std::floor(X.x())), j = static_cast<int>(std::floor(X.y())),
                  k = static_cast<int>(std::floor(X.z()));
        return g.contains_cell(i, j, k) && state_.cell[g.index(i, j, k)] == kFluid;
      };
      const Eigen::Vector3d xn = x.col(p) + dt_s * vn;
      if (in_fluid(xn)) {
        x.col(p) = xn;
        v.col(p) = vn;
      } else {
        double frac = 0.5;
        for (int level = 0; level < 8 && !in_fluid(x.col(p) + frac * dt_s * vn); ++level) frac *= 0.5;
        if (in_fluid(x.col(p) + frac * dt_s * vn)) x.col(p) += frac * dt_s * vn;
        v.col(p).setZero();
      }
    }
  }

  // Diagnostics (serial sums in face order: identical for any thread count).
  double ke = 0.0, vmax = 0.0;
  for (int a = 0; a < 3; ++a)
    for (int n : w.active[a]) {
      const double v = state_.velocity_m_s[a][n];
      ke += v * v;
      vmax = std::max(vmax, std::abs(v));
    }
  rep.kinetic_energy_J = 0.5 * model_.density_kg_m3 * cell_volume * ke;
  rep.max_speed_m_s = vmax;
  rep.cfl = vmax * dt_s / h;
  if (!std::isfinite(rep.kinetic_energy_J) || !std::isfinite(rep.max_divergence_1_s))
    throw Error("fluid velocity became non-finite", {"", 0, "velocity_m_s", -1});
  if (rep.cfl > model_.cfl_warning) {
    std::ostringstream s;
    s << "CFL " << rep.cfl << " > " << model_.cfl_warning << ": advection stays bounded but is strongly diffusive";
    warnings.push_back(s.str());
  }
  if (rep.fluid_cells < model_.min_fluid_cells) {
    std::ostringstream s;
    s << "cavity collapsed to " << rep.fluid_cells << " fluid cells (< " << model_.min_fluid_cells
      << "): grid flow is not resolved";
    warnings.push_back(s.str());
  }
  if (model_.pressure.solver == LinearSolver::kPCG && rep.pressure_residual > 10 * model_.pressure.tolerance &&
      rep.pressure_iterations >= model_.pressure.iterations) {
    warnings.push_back("pressure solve stopped at its iteration cap before the tolerance");
  }
  rep.warnings = std::move(warnings);
  state_.time_s += dt_s;
  state_.last_dt_s = dt_s;
  return rep;
}

void StableFluids::reset() {
  ensure_current(model_, state_, *work_);
  for (int a = 0; a < 3; ++a)
    for (int n : work_->active[a]) state_.velocity_m_s[a][n] = 0.0;
  std::fill(state_.q_m2_s.begin(), state_.q_m2_s.end(), 0.0);
  std::fill(state_.blood.begin(), state_.blood.end(), 0.0);
  std::fill(state_.source_1_s.begin(), state_.source_1_s.end(), 0.0);
  state_.hydraulics = HydraulicsState{};
  state_.hydraulics.cavity_pressure_Pa = model_.initial_cavity_pressure_Pa;
  for (size_t f = 0; f < work_->fluid.size(); ++f)
    state_.pressure_Pa[work_->fluid[f]] = model_.initial_cavity_pressure_Pa + work_->hydrostatic_Pa[f];
  state_.particle_positions_m = state_.particle_seeds_m;
  state_.particle_velocities_m_s = Eigen::Matrix3Xd::Zero(3, state_.particle_seeds_m.cols());
  state_.time_s = 0.0;
  state_.last_dt_s = 0.0;
}

void StableFluids::set_valves(double inflow_open, double outflow_open) {
  HydraulicsInput c = state_.commands;
  c.inflow_open = inflow_open;
  c.outflow_open = outflow_open;
  validate(c);
  state_.commands = c;
}

void StableFluids::set_pump_pressure_Pa(double p) {
  HydraulicsInput c = state_.commands;
  c.pump_pressure_Pa = p;
  validate(c);
  state_.commands = c;
}

void StableFluids::set_scope_tip(const Eigen::Isometry3d& T) {
  require(T.matrix().allFinite(), "T_world_tip", "pose must be finite");
  require(T.linear().col(2).norm() > 1e-9, "T_world_tip", "degenerate rotation");
  state_.T_world_tip = T;
  work_->ports_dirty = true;
  ensure_current(model_, state_, *work_);
}

void StableFluids::set_wall(const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xi& triangles,
                            const Eigen::Matrix3Xd& velocities_m_s) {
  require(velocities_m_s.cols() == 0 || velocities_m_s.cols() == positions_m.cols(), "velocities_m_s",
          "need one velocity per wall node (or none)");
  for (int v = 0; v < velocities_m_s.cols(); ++v)
    require(velocities_m_s.col(v).allFinite(), "velocities_m_s", "non-finite wall node velocity", v);
  set_mask(voxelize_surface(model_.grid, positions_m, triangles));
  // Moving wall: each solid cell takes the mean velocity of the wall nodes in its 27-neighbourhood.
  const Grid& g = model_.grid;
  for (auto& wv : state_.wall_velocity_m_s) std::fill(wv.begin(), wv.end(), 0.0);
  if (velocities_m_s.cols() > 0) {
    std::vector<double> weight(g.padded_size(), 0.0);
    for (int v = 0; v < positions_m.cols(); ++v) {
      const Eigen::Vector3d X = g.to_grid(positions_m.col(v));
      const int ci = static_cast<int>(std::floor(X.x())), cj = static_cast<int>(std::floor(X.y())),
                ck = static_cast<int>(std::floor(X.z()));
      for (int dk = -1; dk <= 1; ++dk)
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) {
            const int i = ci + di, j = cj + dj, k = ck + dk;
            if (i < -1 || j < -1 || k < -1 || i > g.nx() || j > g.ny() || k > g.nz()) continue;
            const int n = g.index(i, j, k);
            if (state_.cell[n] == kFluid) continue;
            for (int a = 0; a < 3; ++a) state_.wall_velocity_m_s[a][n] += velocities_m_s(a, v);
            weight[n] += 1.0;
          }
    }
    for (int n = 0; n < g.padded_size(); ++n)
      if (weight[n] > 0)
        for (int a = 0; a < 3; ++a) state_.wall_velocity_m_s[a][n] /= weight[n];
  }
  work_->walls_dirty = true;
  ensure_current(model_, state_, *work_);
}

void StableFluids::add_bleeding_source(const BleedingSource& s) {
  require(s.position_m.allFinite(), "bleeding.position_m", "must be finite");
  require(s.radius_m >= 0 && std::isfinite(s.radius_m), "bleeding.radius_m", "must be >= 0");
  require(s.rate_1_s >= 0 && std::isfinite(s.rate_1_s), "bleeding.rate_1_s", "must be >= 0");
  state_.bleeding.push_back(s);
}

void StableFluids::seed_particles(const Eigen::Matrix3Xd& positions_m) {
  for (int p = 0; p < positions_m.cols(); ++p)
    require(positions_m.col(p).allFinite(), "particles", "non-finite particle position", p);
  state_.particle_seeds_m = positions_m;
  state_.particle_positions_m = positions_m;
  state_.particle_velocities_m_s = Eigen::Matrix3Xd::Zero(3, positions_m.cols());
}

double StableFluids::cavity_volume_m3() const { return fluid::cavity_volume_m3(model_.hydraulics, state_.hydraulics); }

Eigen::Vector3d StableFluids::velocity_m_s(const Eigen::Vector3d& x) const {
  return sample_velocity(model_.grid, state_.velocity_m_s, model_.grid.to_grid(x));
}

double StableFluids::blood_concentration(const Eigen::Vector3d& x) const {
  return sample(model_.grid, state_.blood, 3, model_.grid.to_grid(x));
}

SliceImage StableFluids::slice(SliceField field, int axis, int cell_index) const {
  const Grid& g = model_.grid;
  require(axis >= 0 && axis <= 2, "axis", "slice axis must be 0, 1 or 2");
  require(cell_index >= 0 && cell_index < g.cells[axis], "cell_index", "slice index outside the grid");
  const int ca = axis == 0 ? 1 : 0, cb = axis == 2 ? 1 : 2;
  SliceImage img;
  img.axis = axis;
  img.width = g.cells[ca];
  img.height = g.cells[cb];
  img.pixel_m = g.spacing_m;
  img.values.assign(static_cast<size_t>(img.width) * img.height, 0.0f);
  img.fluid.assign(img.values.size(), 0);
  Eigen::Vector3i c0 = Eigen::Vector3i::Zero();
  c0[axis] = cell_index;
  img.origin_m = g.cell_centre_m(c0.x(), c0.y(), c0.z());
  const auto& u = state_.velocity_m_s;
  for (int row = 0; row < img.height; ++row)
    for (int col = 0; col < img.width; ++col) {
      Eigen::Vector3i c = c0;
      c[ca] = col;
      c[cb] = row;
      const int n = g.index(c.x(), c.y(), c.z());
      if (state_.cell[n] != kFluid) continue;
      const size_t p = static_cast<size_t>(row) * img.width + col;
      img.fluid[p] = 1;
      double v = 0.0;
      if (field == SliceField::kSpeed) {
        Eigen::Vector3d uc;
        for (int a = 0; a < 3; ++a) uc[a] = 0.5 * (u[a][n] + u[a][n + g.stride(a)]);
        v = uc.norm();
      } else if (field == SliceField::kPressure) {
        v = state_.pressure_Pa[n];
      } else {
        v = state_.blood[n];
      }
      img.values[p] = static_cast<float>(v);
    }
  return img;
}

Eigen::VectorXd StableFluids::wall_pressures_Pa(const Eigen::Matrix3Xd& positions_m, const Eigen::Matrix3Xi& triangles) const {
  const int nv = static_cast<int>(positions_m.cols());
  for (int t = 0; t < triangles.cols(); ++t)
    for (int c = 0; c < 3; ++c)
      require(triangles(c, t) >= 0 && triangles(c, t) < nv, "triangles", "triangle node index out of range", t);
  const Grid& g = model_.grid;
  const double p_cav = state_.hydraulics.cavity_pressure_Pa;
  Eigen::VectorXd p = Eigen::VectorXd::Constant(triangles.cols(), p_cav);
  for (int t = 0; t < triangles.cols(); ++t) {
    const Eigen::Vector3d a = positions_m.col(triangles(0, t)), b = positions_m.col(triangles(1, t)),
                          c = positions_m.col(triangles(2, t));
    const Eigen::Vector3d nA = 0.5 * (b - a).cross(c - a);
    const double area = nA.norm();
    if (!(area > 0.0)) continue;  // carries no force
    // Hydrostatic pressure at the triangle's centroid, plus the dynamic pressure of the fluid cell
    // half a cell inside the wall.
    const Eigen::Vector3d centre = (a + b + c) / 3.0;
    if (!work_->fluid.empty()) p[t] += model_.density_kg_m3 * model_.gravity_m_s2.dot(centre - work_->centroid_m);
    const Eigen::Vector3d X = g.to_grid(centre - 0.5 * g.spacing_m * nA / area);
    const int i = static_cast<int>(std::floor(X.x())), j = static_cast<int>(std::floor(X.y())),
              k = static_cast<int>(std::floor(X.z()));
    if (g.contains_cell(i, j, k) && state_.cell[g.index(i, j, k)] == kFluid) {
      const int n = g.index(i, j, k);
      p[t] += state_.pressure_Pa[n] - p_cav - work_->hydrostatic_Pa[work_->ordinal[n]];
    }
  }
  return p;
}

}  // namespace tessera::fluid
