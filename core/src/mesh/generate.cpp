#include "tessera/mesh/generate.hpp"

#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "tessera/common/error.hpp"

namespace tessera::mesh {
namespace {

// Corner c (bits: x = c&1, y = c&2, z = c&4) of cell (i, j, k) as a node index.
int corner(int i, int j, int k, int c, int nx, int ny) {
  return (i + (c & 1)) + (nx + 1) * ((j + ((c >> 1) & 1)) + (ny + 1) * (k + ((c >> 2) & 1)));
}

double signed_volume6(const Eigen::Matrix3Xd& x, const std::array<int, 4>& t) {
  return (x.col(t[1]) - x.col(t[0])).dot((x.col(t[2]) - x.col(t[0])).cross(x.col(t[3]) - x.col(t[0])));
}

}  // namespace

TetMesh make_box(const Eigen::Vector3d& origin_m, const Eigen::Vector3d& size_m, int nx, int ny, int nz,
                 HexSplit split) {
  if (nx < 1 || ny < 1 || nz < 1) throw Error("make_box: cell counts must be >= 1", {"", 0, "nx/ny/nz", -1});
  if (!(size_m.array() > 0).all()) throw Error("make_box: size must be positive", {"", 0, "size_m", -1});
  TetMesh m;
  m.positions_m.resize(3, (nx + 1) * (ny + 1) * (nz + 1));
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        m.positions_m.col(i + (nx + 1) * (j + (ny + 1) * k)) =
            origin_m + Eigen::Vector3d(size_m.x() * i / nx, size_m.y() * j / ny, size_m.z() * k / nz);

  // Kuhn split: the 6 monotone paths from corner 0 to corner 7 along the three axes.
  static const std::array<std::array<int, 4>, 6> kKuhn = {{{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                                                           {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}}};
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

}  // namespace tessera::mesh
