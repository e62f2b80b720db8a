#include "tessera/mesh/generate.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "tessera/common/error.hpp"
#include "tessera/mesh/quality.hpp"

namespace tessera::mesh {
namespace {

// Corner c (bits: x = c&1, y = c&2, z = c&4) of cell (i, j, k) as a node index.
int corner(int i, int j, int k, int c, int nx, int ny) {
  return (i + (c & 1)) + (nx + 1) * ((j + ((c >> 1) & 1)) + (ny + 1) * (k + ((c >> 2) & 1)));
}

double signed_volume6(const Eigen::Matrix3Xd& x, const std::array<int, 4>& t) {
  return (x.col(t[1]) - x.col(t[0])).dot((x.col(t[2]) - x.col(t[0])).cross(x.col(t[3]) - x.col(t[0])));
}

constexpr double kPi = 3.14159265358979323846;
// Height fraction where the smoothstep from canal to fundus width ends (UterusSpec: u_f).
constexpr double kUFundus = 0.75;

// Kuhn split: the 6 monotone paths from corner 0 to corner 7 along the three axes.
constexpr std::array<std::array<int, 4>, 6> kKuhn = {{{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                                                      {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}}};

[[noreturn]] void bad(const std::string& generator, const std::string& field, const std::string& message) {
  throw Error(message, {generator, 0, field, -1});
}

void check_cells(const std::string& generator, const std::string& field, int n, int at_least) {
  if (n < at_least || n % 2 != 0)
    bad(generator, field, "must be even and >= " + std::to_string(at_least) + ", got " + std::to_string(n));
}

TetMesh checked(const std::string& generator, TetMesh m) {
  try {
    validate(m, generator);
  } catch (const Error& e) {
    throw Error("these parameters give an invalid mesh (" + e.message() + "); use more cells, or a thinner wall",
                e.context());
  }
  return m;
}

// The cells of an nx × ny × nz grid, each split into 6 Kuhn tets whose shared diagonal runs from the cell
// corner nearest `centre` (grid coordinates) to the farthest one: the split is the standard Kuhn split
// mirrored across the grid planes through `centre`, hence still conforming. Orientation is fixed in
// grid space; `place` maps grid nodes to space (it must preserve orientation, checked by validate()).
TetMesh mirrored_kuhn(const std::string& generator, int nx, int ny, int nz, const Eigen::Vector3d& centre,
                      const std::function<Eigen::Vector3d(int, int, int)>& place) {
  auto full = [&](int i, int j, int k) { return i + (nx + 1) * (j + (ny + 1) * k); };
  std::vector<int> compact(static_cast<std::size_t>((nx + 1) * (ny + 1) * (nz + 1)), -1);
  std::vector<std::array<int, 4>> tets;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int mask = (i + 0.5 < centre.x() ? 1 : 0) | (j + 0.5 < centre.y() ? 2 : 0) | (k + 0.5 < centre.z() ? 4 : 0);
        for (const auto& local : kKuhn) {
          std::array<int, 4> t;
          std::array<Eigen::Vector3d, 4> g;
          for (int a = 0; a < 4; ++a) {
            const int c = local[a] ^ mask;
            const int ci = i + (c & 1), cj = j + ((c >> 1) & 1), ck = k + ((c >> 2) & 1);
            t[a] = full(ci, cj, ck);
            g[a] = Eigen::Vector3d(ci, cj, ck);
          }
          if ((g[1] - g[0]).dot((g[2] - g[0]).cross(g[3] - g[0])) < 0) std::swap(t[2], t[3]);
          for (int n : t) compact[static_cast<std::size_t>(n)] = 0;
          tets.push_back(t);
        }
      }
  TetMesh m;
  std::vector<Eigen::Vector3d> positions;
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        if (compact[static_cast<std::size_t>(full(i, j, k))] == 0) {
          compact[static_cast<std::size_t>(full(i, j, k))] = static_cast<int>(positions.size());
          positions.push_back(place(i, j, k));
        }
  m.positions_m.resize(3, static_cast<Eigen::Index>(positions.size()));
  for (std::size_t n = 0; n < positions.size(); ++n) m.positions_m.col(static_cast<Eigen::Index>(n)) = positions[n];
  m.tets.resize(4, static_cast<Eigen::Index>(tets.size()));
  for (std::size_t e = 0; e < tets.size(); ++e)
    for (int a = 0; a < 4; ++a)
      m.tets(a, static_cast<Eigen::Index>(e)) = compact[static_cast<std::size_t>(tets[e][static_cast<std::size_t>(a)])];
  return checked(generator, std::move(m));
}

// Equal-angle cube-to-sphere map: q on the surface of [-1, 1]³ to a unit direction.
Eigen::Vector3d cube_to_sphere(const Eigen::Vector3d& q) {
  return q.unaryExpr([](double v) { return std::tan(0.25 * kPi * v); }).normalized();
}

// A point of a layered shell: its box-surface grid node (0 ≤ grid[a] ≤ cells along axis a), unit
// direction (from the box surface through the equal-angle map) and wall coordinate t (0 = inner
// surface, 1 = outer).
struct ShellNode {
  std::array<int, 3> grid;
  Eigen::Vector3d direction;
  double t;
};

// Prism split by the smallest-index rule of Dompierre, Labbé, Vallet & Camarero, "How to subdivide
// pyramids, prisms and hexahedra into tetrahedra" (IMR 1999): every quad face is cut by the diagonal
// through its smallest global index, so neighbouring prisms agree. Bottom (0,1,2), top (3,4,5) above
// them. Appends 3 tets (orientation not yet fixed).
void split_prism(std::array<int, 6> v, std::vector<std::array<int, 4>>& out) {
  const int lowest = static_cast<int>(std::min_element(v.begin(), v.end()) - v.begin());
  if (lowest >= 3) std::swap_ranges(v.begin(), v.begin() + 3, v.begin() + 3);  // flip top and bottom
  const int r = lowest % 3;  // rotate the triangles so the lowest vertex is 0
  const std::array<int, 6> p = {v[r], v[(r + 1) % 3], v[(r + 2) % 3], v[3 + r], v[3 + (r + 1) % 3], v[3 + (r + 2) % 3]};
  if (std::min(p[1], p[5]) < std::min(p[2], p[4])) {  // quad (1,2,5,4) cut by 1–5
    out.push_back({p[0], p[1], p[2], p[5]});
    out.push_back({p[0], p[1], p[5], p[4]});
  } else {  // cut by 2–4
    out.push_back({p[0], p[1], p[2], p[4]});
    out.push_back({p[0], p[4], p[2], p[5]});
  }
  out.push_back({p[0], p[4], p[5], p[3]});
}

// Shell of `layers` prism layers over the boundary of an nx × ny × nz box: the box surface grid (its
// quads cut along the diagonal that is shorter on the sphere) is mapped to the unit sphere by the
// equal-angle map, repeated at t = ℓ / layers, each triangle × layer prism split into 3 tets. Inner and
// outer surfaces share the same triangulation. With open_bottom the box's −z face is left out: the
// shell is a thick cup whose rim (the ring of the bottom face's edges × layers) joins its inner and
// outer surfaces. Tet orientation is fixed on the reference shell |x| = 1 + t; `place` maps a node to
// space and must keep it (checked by validate()).
TetMesh layered_shell(const std::string& generator, int nx, int ny, int nz, int layers, bool open_bottom,
                      const std::function<Eigen::Vector3d(const ShellNode&)>& place) {
  if (layers < 1) bad(generator, "layers", "must be >= 1");
  for (int n : {nx, ny, nz})
    if (n < 1) bad(generator, "cells", "must be >= 1, got " + std::to_string(n));
  const std::array<int, 3> size = {nx, ny, nz};
  auto full = [&](const std::array<int, 3>& g) { return g[0] + (nx + 1) * (g[1] + (ny + 1) * g[2]); };
  std::vector<int> surface_index(static_cast<std::size_t>((nx + 1) * (ny + 1) * (nz + 1)), -1);
  std::vector<Eigen::Vector3d> directions;
  std::vector<std::array<int, 3>> grid_nodes;
  std::vector<std::array<int, 3>> triangles;
  auto node = [&](const std::array<int, 3>& g) {
    int& index = surface_index[static_cast<std::size_t>(full(g))];
    if (index < 0) {
      index = static_cast<int>(directions.size());
      directions.push_back(cube_to_sphere(Eigen::Vector3d(2.0 * g[0] / nx - 1, 2.0 * g[1] / ny - 1, 2.0 * g[2] / nz - 1)));
      grid_nodes.push_back(g);
    }
    return index;
  };
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    for (int side : {0, size[static_cast<std::size_t>(a)]}) {
      if (open_bottom && a == 2 && side == 0) continue;
      for (int u = 0; u < size[static_cast<std::size_t>(b)]; ++u)
        for (int w = 0; w < size[static_cast<std::size_t>(c)]; ++w) {
          std::array<int, 4> q;
          for (int corner = 0; corner < 4; ++corner) {
            std::array<int, 3> g;
            g[static_cast<std::size_t>(a)] = side;
            g[static_cast<std::size_t>(b)] = u + (corner == 1 || corner == 2 ? 1 : 0);
            g[static_cast<std::size_t>(c)] = w + (corner >= 2 ? 1 : 0);
            q[static_cast<std::size_t>(corner)] = node(g);
          }
          // q runs around the quad: 0 (u,w), 1 (u+1,w), 2 (u+1,w+1), 3 (u,w+1).
          const auto d = [&](int i, int j) { return (directions[static_cast<std::size_t>(q[i])] - directions[static_cast<std::size_t>(q[j])]).norm(); };
          if (d(0, 2) <= d(1, 3) + 1e-12) {
            triangles.push_back({q[0], q[1], q[2]});
            triangles.push_back({q[0], q[2], q[3]});
          } else {
            triangles.push_back({q[0], q[1], q[3]});
            triangles.push_back({q[1], q[2], q[3]});
          }
        }
    }
  }
  const int surface_nodes = static_cast<int>(directions.size());
  std::vector<std::array<int, 4>> tets;
  for (int l = 0; l < layers; ++l)
    for (const auto& t : triangles) {
      const int lo = l * surface_nodes, hi = (l + 1) * surface_nodes;
      split_prism({lo + t[0], lo + t[1], lo + t[2], hi + t[0], hi + t[1], hi + t[2]}, tets);
    }
  TetMesh m;
  m.positions_m.resize(3, static_cast<Eigen::Index>(surface_nodes) * (layers + 1));
  Eigen::Matrix3Xd reference(3, m.positions_m.cols());
  for (int l = 0; l <= layers; ++l)
    for (int s = 0; s < surface_nodes; ++s) {
      const double t = static_cast<double>(l) / layers;
      const Eigen::Vector3d& d = directions[static_cast<std::size_t>(s)];
      reference.col(l * surface_nodes + s) = (1 + t) * d;
      m.positions_m.col(l * surface_nodes + s) = place({grid_nodes[static_cast<std::size_t>(s)], d, t});
    }
  m.tets.resize(4, static_cast<Eigen::Index>(tets.size()));
  for (std::size_t e = 0; e < tets.size(); ++e) {
    std::array<int, 4> t = tets[e];
    if (signed_volume6(reference, t) < 0) std::swap(t[2], t[3]);
    for (int a = 0; a < 4; ++a) m.tets(a, static_cast<Eigen::Index>(e)) = t[static_cast<std::size_t>(a)];
  }
  return checked(generator, std::move(m));
}

// Azimuth (cos φ, sin φ) of direction d; (1, 0) on the axis, where the radius is zero anyway.
Eigen::Vector2d azimuth(const Eigen::Vector3d& d) {
  const double rho = std::hypot(d.x(), d.y());
  return rho > 1e-15 ? Eigen::Vector2d(d.x() / rho, d.y() / rho) : Eigen::Vector2d(1, 0);
}

}  // namespace

TetMesh make_box(const Eigen::Vector3d& origin_m, const Eigen::Vector3d& size_m, int nx, int ny, int nz,
                 HexSplit split) {
  if (nx < 1 || ny < 1 || nz < 1) bad("make_box", "nx/ny/nz", "cell counts must be >= 1");
  if (!(size_m.array() > 0).all()) bad("make_box", "size_m", "size must be positive");
  TetMesh m;
  m.positions_m.resize(3, (nx + 1) * (ny + 1) * (nz + 1));
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        m.positions_m.col(i + (nx + 1) * (j + (ny + 1) * k)) =
            origin_m + Eigen::Vector3d(size_m.x() * i / nx, size_m.y() * j / ny, size_m.z() * k / nz);

  // 5-tet split: four corner tets and a central one; mirrored on odd cells so diagonals match.
  static const std::array<std::array<int, 4>, 5> kFiveEven = {{{0, 1, 2, 4}, {1, 3, 2, 7}, {1, 4, 5, 7},
                                                               {2, 6, 4, 7}, {1, 2, 4, 7}}};
  static const std::array<std::array<int, 4>, 5> kFiveOdd = {{{1, 0, 3, 5}, {0, 2, 3, 6}, {0, 5, 4, 6},
                                                              {3, 7, 5, 6}, {0, 3, 5, 6}}};
  std::vector<std::array<int, 4>> tets;
  tets.reserve(static_cast<std::size_t>(nx) * ny * nz * (split == HexSplit::kSix ? 6 : 5));
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        auto emit = [&](const std::array<int, 4>& local) {
          std::array<int, 4> t;
          for (int a = 0; a < 4; ++a) t[a] = corner(i, j, k, local[a], nx, ny);
          if (signed_volume6(m.positions_m, t) < 0) std::swap(t[2], t[3]);
          tets.push_back(t);
        };
        if (split == HexSplit::kSix) {
          for (const auto& t : kKuhn) emit(t);
        } else {
          for (const auto& t : ((i + j + k) % 2 == 0 ? kFiveEven : kFiveOdd)) emit(t);
        }
      }
  m.tets.resize(4, static_cast<Eigen::Index>(tets.size()));
  for (std::size_t e = 0; e < tets.size(); ++e)
    for (int a = 0; a < 4; ++a) m.tets(a, static_cast<Eigen::Index>(e)) = tets[e][a];
  return m;
}

UterusProfile::UterusProfile(const UterusSpec& s)
    : length_(s.cavity_length_m), u_canal_(s.canal_length_m / s.cavity_length_m), canal_radius_(s.canal_radius_m) {
  const std::string g = "make_uterus";
  if (!(s.cavity_length_m > 0)) bad(g, "cavity_length_m", "must be positive");
  if (!(s.canal_radius_m > 0)) bad(g, "canal_radius_m", "must be positive");
  if (!(s.fundus_radius_m > s.canal_radius_m)) bad(g, "fundus_radius_m", "must exceed canal_radius_m");
  if (!(u_canal_ > 0 && u_canal_ < kUFundus - 0.05)) bad(g, "canal_length_m", "must be in (0, 0.7 cavity_length_m)");
  if (!(s.wall_thickness_m > 0)) bad(g, "wall_thickness_m", "must be positive");
  w_canal_ = s.canal_radius_m / (length_ * std::sqrt(u_canal_ * (1 - u_canal_)));
  // The largest radius grows monotonically with w_f: bisect for fundus_radius_m.
  double lo = w_canal_, hi = 4.0;
  if (max_radius(lo) > s.fundus_radius_m) bad(g, "fundus_radius_m", "too small for the canal it must hold");
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (max_radius(mid) < s.fundus_radius_m ? lo : hi) = mid;
  }
  w_fundus_ = 0.5 * (lo + hi);
  // The body leaves the canal's tube at slope s = dr/dz = w_c cot α_c (w' = 0 there). Within a of the
  // internal os the corner is filleted: r = r_c + s (z − z_c + a)²/(4a) (+ the body's rise above its
  // tangent for z > z_c), C¹ with radius of curvature 2a/s; a = wall_thickness_m s makes that twice the
  // wall, so the offset outer surface cannot fold over (at the sharp 7° corner it did, for rings
  // finer than ~1 mm). The tube is exact below z_c − a (1.2 mm by default).
  const double alpha_canal = std::acos(1 - 2 * u_canal_);
  os_slope_ = w_canal_ * std::cos(alpha_canal) / std::sin(alpha_canal);
  os_fillet_ = s.wall_thickness_m * os_slope_ / length_;
  if (!(os_fillet_ < u_canal_)) bad(g, "wall_thickness_m", "too thick for the internal os' fillet within the canal");
}

Eigen::Vector2d UterusProfile::inner(double alpha) const { return at(alpha, w_fundus_); }

Eigen::Vector2d UterusProfile::outward_normal(double alpha) const {
  constexpr double h = 1e-6;
  const double u = 0.5 * (1 - std::cos(alpha));
  if (u < 0.5) {
    // Normal (1, −dr/dz) from a difference in z: α ↦ z is stationary at α = 0 (the external os).
    auto r = [&](double v) { return inner(std::acos(1 - 2 * v)).x(); };
    const double lo = std::max(0.0, u - 0.1 * h), hi = u + 0.1 * h;
    return Eigen::Vector2d(1, -(r(hi) - r(lo)) / (length_ * (hi - lo))).normalized();
  }
  // Central difference in α: α ↦ (r, z) is smooth and even about the fundus pole, so the difference
  // stays exact in direction there (normal = +z).
  const Eigen::Vector2d d = inner(alpha + h) - inner(alpha - h);
  return Eigen::Vector2d(d.y(), -d.x()).normalized();
}

Eigen::Vector2d UterusProfile::at(double alpha, double w_fundus) const {
  const double u = 0.5 * (1 - std::cos(alpha));
  if (u <= u_canal_ - os_fillet_) return {canal_radius_, length_ * u};  // the open canal's tube
  const double x = std::clamp((u - u_canal_) / (kUFundus - u_canal_), 0.0, 1.0);
  const double w = w_canal_ + (w_fundus - w_canal_) * x * x * (3 - 2 * x);
  const double body = 0.5 * length_ * std::sin(alpha) * w;
  if (u >= u_canal_ + os_fillet_) return {body, length_ * u};
  // The internal os' fillet (see the constructor), lengths in height fractions × L.
  const double fillet = canal_radius_ + os_slope_ * length_ * (u - u_canal_ + os_fillet_) * (u - u_canal_ + os_fillet_) / (4 * os_fillet_);
  const double rise = u > u_canal_ ? body - (canal_radius_ + os_slope_ * length_ * (u - u_canal_)) : 0.0;
  return {fillet + rise, length_ * u};
}

double UterusProfile::max_radius(double w_fundus) const {
  double r = 0;
  for (int i = 0; i <= 2000; ++i) r = std::max(r, at(kPi * i / 2000, w_fundus).x());
  return r;
}

WallPoint UterusProfile::inner_wall(double height_fraction, double azimuth_rad) const {
  if (!(height_fraction >= 0 && height_fraction <= 1)) bad("UterusProfile", "height_fraction", "must be in [0, 1]");
  const double alpha = std::acos(1 - 2 * height_fraction);
  const Eigen::Vector2d rz = inner(alpha), n = outward_normal(alpha);
  const double c = std::cos(azimuth_rad), sn = std::sin(azimuth_rad);
  return {Eigen::Vector3d(rz.x() * c, rz.x() * sn, rz.y()), -Eigen::Vector3d(n.x() * c, n.x() * sn, n.y())};
}

TetMesh make_beam(double length_m, double width_m, double height_m, int nx, int ny, int nz, HexSplit split) {
  return make_box(Eigen::Vector3d(0, -0.5 * width_m, -0.5 * height_m), Eigen::Vector3d(length_m, width_m, height_m), nx,
                  ny, nz, split);
}

TetMesh make_ellipsoid_shell(const EllipsoidShellSpec& s) {
  if (!(s.inner_radii_m.array() > 0).all() || !(s.outer_radii_m.array() > s.inner_radii_m.array()).all())
    bad("make_ellipsoid_shell", "outer_radii_m", "need 0 < inner_radii_m < outer_radii_m on every axis");
  return layered_shell("make_ellipsoid_shell", s.cells, s.cells, s.cells, s.layers, false, [&](const ShellNode& n) {
    const Eigen::Vector3d radii = s.inner_radii_m + n.t * (s.outer_radii_m - s.inner_radii_m);
    return Eigen::Vector3d(s.center_m + radii.cwiseProduct(n.direction));
  });
}

TetMesh make_uterus(const UterusSpec& s) {
  const UterusProfile profile(s);
  const int nx = s.cells_across, nz = s.cells_along;
  if (nx < 2) bad("make_uterus", "cells_across", "must be >= 2");
  if (nz < 1) bad("make_uterus", "cells_along", "must be >= 1");
  // Rings of the meridian from the external os (0) to the fundus pole (2 nz + nx): side-face row g_z is
  // ring 2 g_z, a top-face node at L∞ distance m (in half cells) from the face centre is ring
  // 2 nz + nx − m. Ring i sits where the arc length along the inner profile, weighted by
  // 1 / (r + wall_thickness_m), is the fraction i / (2 nz + nx) of its total: rings crowd where the
  // wall's mid-surface circumference is small (the canal), so the canal's elements are not long
  // needles against their 1 mm circumferential size.
  constexpr int kSamples = 4096;
  std::vector<double> alpha(kSamples + 1), arc(kSamples + 1, 0.0);
  Eigen::Vector2d previous = profile.inner(0);
  for (int i = 0; i <= kSamples; ++i) {
    alpha[i] = kPi * i / kSamples;
    const Eigen::Vector2d p = profile.inner(alpha[i]);
    if (i > 0) arc[i] = arc[i - 1] + (p - previous).norm() / (0.5 * (p.x() + previous.x()) + s.wall_thickness_m);
    previous = p;
  }
  const int rings = 2 * nz + nx;
  auto ring_alpha = [&](int ring) {
    const double target = arc.back() * ring / rings;
    const std::size_t i = std::clamp<std::size_t>(std::lower_bound(arc.begin(), arc.end(), target) - arc.begin(), 1, kSamples);
    return alpha[i - 1] + (alpha[i] - alpha[i - 1]) * (target - arc[i - 1]) / (arc[i] - arc[i - 1]);
  };
  return layered_shell("make_uterus", nx, nx, nz, s.layers, true, [&](const ShellNode& n) {
    const int ring = n.grid[2] < nz ? 2 * n.grid[2]
                                    : 2 * nz + nx - std::max(std::abs(2 * n.grid[0] - nx), std::abs(2 * n.grid[1] - nx));
    const double a = ring == 0 ? 0.0 : ring == rings ? kPi : ring_alpha(ring);
    const Eigen::Vector2d rz = profile.inner(a) + n.t * s.wall_thickness_m * profile.outward_normal(a);
    const Eigen::Vector2d c = azimuth(n.direction);
    return Eigen::Vector3d(rz.x() * c.x(), rz.x() * c.y(), rz.y());
  });
}

TetMesh make_polyp(const PolypSpec& s) {
  const std::string g = "make_polyp";
  if (!(s.base_radius_m > 0)) bad(g, "base_radius_m", "must be positive");
  if (!(s.height_m > 0)) bad(g, "height_m", "must be positive");
  if (!(s.axis.norm() > 0) || !s.axis.allFinite()) bad(g, "axis", "must be a non-zero vector");
  if (!s.base_center_m.allFinite()) bad(g, "base_center_m", "must be finite");
  check_cells(g, "cells", s.cells, 2);
  const int n = s.cells, half = s.cells / 2;
  const Eigen::Matrix3d rotation = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), s.axis).toRotationMatrix();
  return mirrored_kuhn(
      g, n, n, half, Eigen::Vector3d(half, half, 0),
      [&](int i, int j, int k) {
        const Eigen::Vector3d p(i - half, j - half, k);
        const double radius = p.cwiseAbs().maxCoeff();
        if (radius == 0) return Eigen::Vector3d(s.base_center_m);
        const Eigen::Vector3d d = cube_to_sphere(p / radius);
        const Eigen::Vector3d local = (radius / half) * Eigen::Vector3d(s.base_radius_m * d.x(), s.base_radius_m * d.y(), s.height_m * d.z());
        return Eigen::Vector3d(s.base_center_m + rotation * local);
      });
}

}  // namespace tessera::mesh
