// tessera_mesh — generate, inspect and convert tetrahedral meshes.
//
//   tessera_mesh box    --size X Y Z --cells NX NY NZ [--origin X Y Z] [--split 5|6] -o OUT
//   tessera_mesh beam   --size L W H --cells NX NY NZ [--split 5|6] -o OUT
//   tessera_mesh shell  --inner A B C --outer A B C [--cells N] [--layers M] -o OUT
//   tessera_mesh cavity [cavity options] -o OUT
//   tessera_mesh polyp  [--base-radius R] [--height H] [--cells N]
//                       (--on-cavity U AZIMUTH_DEG [cavity options] | --base X Y Z --axis X Y Z) -o OUT
//   tessera_mesh info FILE
//   tessera_mesh convert IN OUT
// cavity options: --length L --fundus-radius R --canal-radius R --canal-length L --wall T
//                 --cells-across N --cells-along N --layers M
// Lengths in metres. OUT is .msh, .vtk or .vtu. Errors print the tessera::Error message and exit 1.
#include <cctype>
#include <cstdio>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "tessera/common/error.hpp"
#include "tessera/mesh/generate.hpp"
#include "tessera/mesh/io.hpp"
#include "tessera/mesh/quality.hpp"
#include "tessera/mesh/surface.hpp"

namespace {

using tessera::Error;
namespace m = tessera::mesh;

constexpr double kPi = 3.14159265358979323846;

// Options after the command word: "--name v1 v2 ..." with the value count fixed per name.
class Options {
 public:
  Options(int argc, char** argv, int first, const std::map<std::string, int>& arity) {
    for (int i = first; i < argc; ++i) {
      const std::string name = argv[i];
      const auto it = arity.find(name);
      if (it == arity.end()) throw Error("unknown option '" + name + "'", {"", 0, "argv", i});
      std::vector<std::string> v;
      for (int k = 1; k <= it->second; ++k) {
        const std::string value = i + k < argc ? argv[i + k] : "";
        // A value is anything but an option name ("-5e-3" is a value, "-o" and "--cells" are not).
        const std::size_t dashes = value.find_first_not_of('-');
        if (value.empty() || (dashes > 0 && dashes < value.size() && std::isalpha(static_cast<unsigned char>(value[dashes]))))
          throw Error(name + " needs " + std::to_string(it->second) + " value(s), got " + std::to_string(k - 1), {"", 0, name, -1});
        v.push_back(value);
      }
      values_[name] = v;
      i += it->second;
    }
  }
  bool has(const std::string& name) const { return values_.count(name) != 0; }
  double number(const std::string& name, int k = 0) const { return parse<double>(name, k); }
  int integer(const std::string& name, int k = 0) const { return parse<int>(name, k); }
  double number_or(const std::string& name, double fallback) const { return has(name) ? number(name) : fallback; }
  int integer_or(const std::string& name, int fallback) const { return has(name) ? integer(name) : fallback; }
  Eigen::Vector3d vec3(const std::string& name) const { return {number(name, 0), number(name, 1), number(name, 2)}; }
  std::string text(const std::string& name) const {
    if (!has(name)) throw Error("missing required option " + name, {"", 0, name, -1});
    return values_.at(name)[0];
  }

 private:
  template <typename T>
  T parse(const std::string& name, int k) const {
    text(name);  // throws when the option is missing
    const std::string v = values_.at(name)[static_cast<std::size_t>(k)];
    std::size_t used = 0;
    T out{};
    try {
      if constexpr (std::is_same_v<T, int>) out = std::stoi(v, &used);
      else out = std::stod(v, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != v.size() || v.empty()) throw Error("expected a number, got '" + v + "'", {"", 0, name, k});
    return out;
  }
  std::map<std::string, std::vector<std::string>> values_;
};

const std::map<std::string, int> kCavityOptions = {
    {"--length", 1},       {"--fundus-radius", 1}, {"--canal-radius", 1}, {"--canal-length", 1},
    {"--wall", 1},         {"--cells-across", 1},  {"--cells-along", 1},  {"--layers", 1}, {"-o", 1}};

m::UterusSpec cavity_spec(const Options& o) {
  m::UterusSpec s;
  s.cavity_length_m = o.number_or("--length", s.cavity_length_m);
  s.fundus_radius_m = o.number_or("--fundus-radius", s.fundus_radius_m);
  s.canal_radius_m = o.number_or("--canal-radius", s.canal_radius_m);
  s.canal_length_m = o.number_or("--canal-length", s.canal_length_m);
  s.wall_thickness_m = o.number_or("--wall", s.wall_thickness_m);
  s.cells_across = o.integer_or("--cells-across", s.cells_across);
  s.cells_along = o.integer_or("--cells-along", s.cells_along);
  s.layers = o.integer_or("--layers", s.layers);
  return s;
}

m::HexSplit split(const Options& o) {
  const int n = o.integer_or("--split", 6);
  if (n != 5 && n != 6) throw Error("must be 5 or 6", {"", 0, "--split", -1});
  return n == 5 ? m::HexSplit::kFive : m::HexSplit::kSix;
}

void print_stats(const char* name, const m::Stats& s, double scale, const char* unit) {
  std::printf("  %-22s min %-12.6g max %-12.6g mean %-12.6g %s\n", name, s.min * scale, s.max * scale, s.mean * scale, unit);
}

void info(const std::string& path) {
  const m::TetMesh mesh = m::read_tet_mesh(path);
  const m::QualityReport q = m::quality(mesh);
  const m::Surface s = m::extract_surface(mesh);
  std::printf("%s\n  nodes %d  tets %d  surface triangles %d  surface vertices %d  regions %s\n", path.c_str(), q.num_nodes,
              q.num_tets, s.mesh.num_triangles(), s.mesh.num_vertices(), mesh.region.size() ? "tagged" : "untagged");
  std::printf("  bbox min [%.6g %.6g %.6g] max [%.6g %.6g %.6g] m\n", q.bbox_min_m.x(), q.bbox_min_m.y(), q.bbox_min_m.z(),
              q.bbox_max_m.x(), q.bbox_max_m.y(), q.bbox_max_m.z());
  std::printf("  volume %.9g m^3 (surface encloses %.9g m^3)\n", q.total_volume_m3, m::enclosed_volume_m3(s.mesh));
  print_stats("tet volume", q.volume_m3, 1e9, "mm^3");
  print_stats("edge length", q.edge_length_m, 1e3, "mm");
  print_stats("aspect ratio R/3r", q.aspect_ratio, 1, "");
  print_stats("min dihedral", q.min_dihedral_deg, 1, "deg");
  print_stats("max dihedral", q.max_dihedral_deg, 1, "deg");
}

int run(int argc, char** argv) {
  if (argc < 2) throw Error("usage: tessera_mesh box|beam|shell|cavity|polyp|info|convert ... (see the header of tools/tessera_mesh.cpp)");
  const std::string cmd = argv[1];
  if (cmd == "info") {
    if (argc != 3) throw Error("usage: tessera_mesh info FILE");
    info(argv[2]);
    return 0;
  }
  if (cmd == "convert") {
    if (argc != 4) throw Error("usage: tessera_mesh convert IN OUT");
    m::write_tet_mesh(argv[3], m::read_tet_mesh(argv[2]));
    return 0;
  }
  m::TetMesh mesh;
  std::string out;
  if (cmd == "box" || cmd == "beam") {
    const Options o(argc, argv, 2, {{"--size", 3}, {"--cells", 3}, {"--origin", 3}, {"--split", 1}, {"-o", 1}});
    const Eigen::Vector3d size = o.vec3("--size");
    const int nx = o.integer("--cells", 0), ny = o.integer("--cells", 1), nz = o.integer("--cells", 2);
    if (cmd == "box") {
      mesh = m::make_box(o.has("--origin") ? o.vec3("--origin") : Eigen::Vector3d::Zero(), size, nx, ny, nz, split(o));
    } else {
      if (o.has("--origin")) throw Error("beam has no --origin (it starts at x = 0, centred on the x axis)");
      mesh = m::make_beam(size.x(), size.y(), size.z(), nx, ny, nz, split(o));
    }
    out = o.text("-o");
  } else if (cmd == "shell") {
    const Options o(argc, argv, 2, {{"--inner", 3}, {"--outer", 3}, {"--cells", 1}, {"--layers", 1}, {"-o", 1}});
    m::EllipsoidShellSpec s;
    s.inner_radii_m = o.vec3("--inner");
    s.outer_radii_m = o.vec3("--outer");
    s.cells = o.integer_or("--cells", s.cells);
    s.layers = o.integer_or("--layers", s.layers);
    mesh = m::make_ellipsoid_shell(s);
    out = o.text("-o");
  } else if (cmd == "cavity") {
    const Options o(argc, argv, 2, kCavityOptions);
    mesh = m::make_uterus(cavity_spec(o));
    out = o.text("-o");
  } else if (cmd == "polyp") {
    std::map<std::string, int> arity = kCavityOptions;
    arity.insert({{"--base-radius", 1}, {"--height", 1}, {"--cells", 1}, {"--on-cavity", 2}, {"--base", 3}, {"--axis", 3}});
    const Options o(argc, argv, 2, arity);
    m::PolypSpec s;
    s.base_radius_m = o.number_or("--base-radius", s.base_radius_m);
    s.height_m = o.number_or("--height", s.height_m);
    s.cells = o.integer_or("--cells", s.cells);
    if (o.has("--on-cavity") == (o.has("--base") || o.has("--axis")))
      throw Error("give either --on-cavity U AZIMUTH_DEG or --base X Y Z --axis X Y Z");
    if (o.has("--on-cavity")) {
      const m::WallPoint p = m::UterusProfile(cavity_spec(o)).inner_wall(o.number("--on-cavity", 0), o.number("--on-cavity", 1) * kPi / 180);
      s.base_center_m = p.position_m;
      s.axis = p.normal;
    } else {
      s.base_center_m = o.vec3("--base");
      s.axis = o.vec3("--axis");
    }
    mesh = m::make_polyp(s);
    out = o.text("-o");
  } else {
    throw Error("unknown command '" + cmd + "' (expected box, beam, shell, cavity, polyp, info or convert)");
  }
  m::write_tet_mesh(out, mesh);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const tessera::Error& e) {
    std::cerr << "tessera_mesh: " << e.what() << '\n';
    return 1;
  }
}
