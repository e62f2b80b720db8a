// A procedural tongue-sized body for the tongue paper's Table 1 reproduction (spec
// tongue-fem-stiffness-warping §3–§5): a 10 × 8 × 9 hexahedral grid (720 hexahedra, 990 nodes) bent
// into a tongue shape (7 cm long, 5 cm wide at the root tapering to the tip, 4 cm high under a
// domed dorsum), split into 5 tetrahedra per hexahedron (3600 tets), with the floor of the back
// 60 % and the lower half of the root face fixed (the jaw/hyoid attachments), five muscles whose
// fibres are hexahedron edges (tasks A–E of the paper), and 10 evaluation nodes on the mid-sagittal
// dorsum. The geometry is a stand-in for the Gerard et al. mesh, which is not shipped.
//
// TongueShape::kFan has the reference mesh's topology instead: the same 10 × 8 × 9 grid with its
// radial lines (w) fanning from a 6 mm arc around the genial tubercle to the dorsum over 180° of the
// mid-sagittal plane (root behind and below the tubercle, dorsum above, tip in front), the tubercle arc
// and the root's lower end (the hyoid) fixed (126 nodes), the genioglossus fibres radial, the
// hyoglossus running up from the hyoid on both sides, the inferior longitudinalis along arcs around
// the tubercle. It tests whether Table 1 depends on the box stand-in's shape.
#pragma once

#include <string>
#include <vector>

#include "tessera/mesh/tet_mesh.hpp"
#include "tessera/tissue/fem_model.hpp"

namespace tessera::tissue {

struct TongueTask {
  std::string name;    // "A".."E"
  std::string muscle;  // muscle name in the spec's muscles
  double activation_N = 0.0;
};

struct Tongue {
  mesh::TetMesh mesh;
  FemSpec spec;                       // material etc. left at FemSpec defaults; fixed nodes and muscles set
  std::vector<int> evaluation_nodes;  // 10 mid-sagittal dorsum nodes, root to tip
  std::vector<TongueTask> tasks;      // the paper's tasks A–E (Table 1)
};

enum class TongueShape { kBox, kFan };

// `refine` multiplies the grid resolution in every direction (1 → 3600 tets, 2 → 28 800).
Tongue make_tongue(int refine = 1, TongueShape shape = TongueShape::kBox);

// The paper's material constants (§4): E = 6912 Pa, ν = 0.49, ρ = 1040 kg/m³, α = 6.22 1/s,
// β = 0.11 s, for `law`; for yeoh, C₁ = 1152 Pa and C₂ = 540 Pa.
Material tongue_material(MaterialLaw law);

}  // namespace tessera::tissue
