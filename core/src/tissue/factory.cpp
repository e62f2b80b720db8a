// Scene-file keys of the FEM tissue types (all SI):
//   geometry   mesh: file (.msh/.vtk, read by mesh::read_tet_mesh), or
//              box: {origin_m: [x,y,z] (default 0), size_m: [x,y,z], cells: [nx,ny,nz], split: six|five}
//   material   young_modulus_Pa > 0 and poisson_ratio in [0, 0.5) (linear/corotational/neo_hookean);
//              yeoh_fem: c1_Pa > 0, c2_Pa >= 0, poisson_ratio; corotational_fem: tangent: warped|consistent
//   elements   element_order: 1|2 (default 1)
//   mass       density_kg_m3 > 0 (default 1000)
//   damping    rayleigh_alpha_1_s >= 0, rayleigh_beta_s >= 0 (default 0)
//   loads      gravity_m_s2: [x,y,z] (default 0)
//   Dirichlet  fixed_below_z_m: nodes with z <= value; fixed_box: {min_m: [..], max_m: [..]}
//   stepping   integrator: implicit_euler|symplectic_euler, newton_iterations >= 1 (default 1),
//              newton_tolerance > 0, implicit_fibres: bool
//   solver     solver: ldlt|cholmod|cg|cg_jacobi|cg_ichol|cg_lagged (solve/linear_solver.hpp), tolerance > 0
//              (1e-6), max_iterations >= 1 (1000), refresh_iterations >= 1 (8, cg_lagged only)
#include "tessera/tissue/factory.hpp"

#include "tessera/common/error.hpp"
#include "tessera/mesh/generate.hpp"
#include "tessera/mesh/io.hpp"
#include "tessera/tissue/fem_body.hpp"

namespace tessera::tissue {

std::vector<std::string> tissue_types() { return {"linear_fem", "corotational_fem", "neo_hookean_fem", "yeoh_fem"}; }

std::unique_ptr<DeformableBody> make_tissue(const std::string& type, const scene::Params& p) {
  using scene::Range;
  FemSpec spec;
  if (type == "linear_fem") {
    spec.material.law = MaterialLaw::kLinear;
  } else if (type == "corotational_fem") {
    spec.material.law = MaterialLaw::kCorotational;
    spec.material.tangent = p.choice("tangent", {"warped", "consistent"}, "warped") == "warped"
                                ? CorotationalTangent::kWarped
                                : CorotationalTangent::kConsistent;
  } else if (type == "neo_hookean_fem") {
    spec.material.law = MaterialLaw::kNeoHookean;
  } else if (type == "yeoh_fem") {
    spec.material.law = MaterialLaw::kYeoh;
  } else {
    std::string list;
    for (const auto& t : tissue_types()) list += (list.empty() ? "" : ", ") + t;
    p.fail("type", "unknown tissue type '" + type + "' (one of: " + list + ")");
  }

  // Geometry.
  mesh::TetMesh mesh;
  if (p.has("mesh")) {
    mesh = mesh::read_tet_mesh(p.file("mesh"));
  } else {
    const scene::Params box = p.child("box");
    const Eigen::Vector3d origin = box.vec3("origin_m", Eigen::Vector3d::Zero());
    const Eigen::Vector3d size = box.vec3("size_m");
    if (!(size.array() > 0).all()) box.fail("size_m", "box sizes must be positive");
    const std::vector<double> cells = box.numbers("cells");
    if (cells.size() != 3) box.fail("cells", "expected [nx, ny, nz]");
    int c[3];
    for (int k = 0; k < 3; ++k) {
      if (cells[k] < 1 || cells[k] > 1000 || cells[k] != static_cast<int>(cells[k]))
        box.fail("cells", "cell counts must be integers in [1, 1000]");
      c[k] = static_cast<int>(cells[k]);
    }
    const auto split = box.choice("split", {"six", "five"}, "six") == "six" ? mesh::HexSplit::kSix : mesh::HexSplit::kFive;
    box.finish();
    mesh = mesh::make_box(origin, size, c[0], c[1], c[2], split);
  }

  if (spec.material.law == MaterialLaw::kYeoh) {
    spec.material.c1_Pa = p.number("c1_Pa", Range::positive());
    spec.material.c2_Pa = p.number("c2_Pa", 0.0, Range::non_negative());
  } else {
    spec.material.young_modulus_Pa = p.number("young_modulus_Pa", Range::positive());
  }
  spec.material.poisson_ratio = p.number("poisson_ratio", Range::half_open(0.0, 0.5));
  spec.element_order = p.integer("element_order", 1, Range::closed(1, 2));
  spec.density_kg_m3 = p.number("density_kg_m3", 1000.0, Range::positive());
  spec.rayleigh_alpha_1_s = p.number("rayleigh_alpha_1_s", 0.0, Range::non_negative());
  spec.rayleigh_beta_s = p.number("rayleigh_beta_s", 0.0, Range::non_negative());
  spec.gravity_m_s2 = p.vec3("gravity_m_s2", Eigen::Vector3d::Zero());

  std::vector<bool> fixed(mesh.num_nodes(), false);
  if (p.has("fixed_below_z_m")) {
    const double z = p.number("fixed_below_z_m");
    for (int i = 0; i < mesh.num_nodes(); ++i) fixed[i] = fixed[i] || mesh.positions_m(2, i) <= z;
  }
  if (p.has("fixed_box")) {
    const scene::Params fb = p.child("fixed_box");
    const Eigen::Vector3d lo = fb.vec3("min_m"), hi = fb.vec3("max_m");
    fb.finish();
    for (int i = 0; i < mesh.num_nodes(); ++i) {
      const Eigen::Vector3d x = mesh.positions_m.col(i);
      fixed[i] = fixed[i] || ((x.array() >= lo.array()).all() && (x.array() <= hi.array()).all());
    }
  }
  for (int i = 0; i < mesh.num_nodes(); ++i)
    if (fixed[i]) spec.fixed_nodes.push_back(i);

  FemOptions opt;
  opt.integrator = p.choice("integrator", {"implicit_euler", "symplectic_euler"}, "implicit_euler") == "implicit_euler"
                       ? Integrator::kImplicitEuler
                       : Integrator::kSymplecticEuler;
  opt.newton_iterations = p.integer("newton_iterations", 1, Range::closed(1, 1000));
  opt.newton_tolerance = p.number("newton_tolerance", 1e-8, Range::positive());
  opt.implicit_fibres = p.boolean("implicit_fibres", true);
  opt.solver.kind = solve::solver_kind(p.choice("solver", solve::solver_names(), "ldlt"));
  opt.solver.tolerance = p.number("tolerance", 1e-6, Range::positive());
  opt.solver.max_iterations = p.integer("max_iterations", 1000, Range::closed(1, 1e8));
  opt.solver.refresh_iterations = p.integer("refresh_iterations", 8, Range::closed(1, 1e8));
  p.finish();

  try {
    return std::make_unique<FemBody>(FemModel::build(mesh, spec), opt);
  } catch (const Error& e) {
    // Locate model-building failures at the block in the scene file.
    ErrorContext c = e.context();
    c.file = p.scene_file().string();
    c.field = p.path() + (c.field.empty() ? "" : "." + c.field);
    throw Error(e.message(), c);
  }
}

}  // namespace tessera::tissue
