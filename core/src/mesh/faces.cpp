#include "tessera/mesh/faces.hpp"

#include <algorithm>

namespace tessera::mesh {

std::vector<OrientedFace> sorted_faces(const TetMesh& mesh) {
  std::vector<OrientedFace> faces;
  faces.reserve(4 * static_cast<std::size_t>(mesh.num_tets()));
  for (int e = 0; e < mesh.num_tets(); ++e)
    for (int k = 0; k < 4; ++k) {
      std::array<int, 3> f;
      for (int a = 0; a < 3; ++a) f[a] = mesh.tets(kTetFaces[k][a], e);
      // Sorting three entries with a swap count gives the permutation parity.
      bool even = true;
      if (f[0] > f[1]) std::swap(f[0], f[1]), even = !even;
      if (f[1] > f[2]) std::swap(f[1], f[2]), even = !even;
      if (f[0] > f[1]) std::swap(f[0], f[1]), even = !even;
      faces.push_back({f, e, k, even});
    }
  std::sort(faces.begin(), faces.end(), [](const OrientedFace& a, const OrientedFace& b) {
    return a.key != b.key ? a.key < b.key : a.tet < b.tet;
  });
  return faces;
}

}  // namespace tessera::mesh
