#include "tessera/mesh/io.hpp"

#include <algorithm>
#include <charconv>
#include <cctype>
#include <fstream>

#include "reader_common.hpp"
#include "tessera/common/error.hpp"
#include "tessera/mesh/quality.hpp"

namespace tessera::mesh {
namespace detail {

TetMesh finish(const RawMesh& raw, const TextReader& in) {
  TetMesh m;
  m.positions_m.resize(3, static_cast<Eigen::Index>(raw.positions.size()));
  for (std::size_t j = 0; j < raw.positions.size(); ++j) m.positions_m.col(static_cast<Eigen::Index>(j)) = raw.positions[j];
  m.tets.resize(4, static_cast<Eigen::Index>(raw.tets.size()));
  for (std::size_t e = 0; e < raw.tets.size(); ++e)
    for (int a = 0; a < 4; ++a) m.tets(a, static_cast<Eigen::Index>(e)) = raw.tets[e][static_cast<std::size_t>(a)];
  if (std::any_of(raw.region.begin(), raw.region.end(), [](int r) { return r != 0; }))
    m.region = Eigen::Map<const Eigen::VectorXi>(raw.region.data(), static_cast<Eigen::Index>(raw.region.size()));
  try {
    validate(m, in.name());
  } catch (const Error& e) {
    const ErrorContext& c = e.context();
    int line = 0;
    if (c.field == "tet" && c.element >= 0) line = raw.tet_line[static_cast<std::size_t>(c.element)];
    if (c.field == "node" && c.element >= 0) line = raw.node_line[static_cast<std::size_t>(c.element)];
    throw Error(e.message(), {c.file, line, c.field, c.element});
  }
  return m;
}

}  // namespace detail

namespace {

std::string extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// Output buffer; numbers go through std::to_chars, whose shortest form reads back to the same double.
class Out {
 public:
  Out& operator<<(const std::string& s) {
    text_ += s;
    return *this;
  }
  Out& operator<<(const char* s) {
    text_ += s;
    return *this;
  }
  Out& operator<<(char c) {
    text_ += c;
    return *this;
  }
  Out& operator<<(double v) { return put(v); }
  Out& operator<<(int v) { return put(v); }
  Out& operator<<(long v) { return put(v); }

  void save(const std::filesystem::path& path) const {
    std::ofstream f(path, std::ios::binary);
    if (!f) throw Error("cannot open file for writing", {path.string(), 0, "", -1});
    f.write(text_.data(), static_cast<std::streamsize>(text_.size()));
    if (!f) throw Error("write failed", {path.string(), 0, "", -1});
  }

 private:
  template <typename T>
  Out& put(T v) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    text_.append(buf, r.ptr);
    return *this;
  }
  std::string text_;
};

void check_fields(const std::filesystem::path& path, const TetMesh& mesh, const std::vector<PointField>& fields) {
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const PointField& f = fields[i];
    if (f.name.empty() || f.name.find_first_of(" \t\n\"<>&") != std::string::npos)
      throw Error("field name must be non-empty without spaces, quotes or markup", {path.string(), 0, "fields", static_cast<long>(i)});
    if (f.values.cols() != mesh.num_nodes() || f.values.rows() < 1)
      throw Error("field '" + f.name + "' is " + std::to_string(f.values.rows()) + " x " + std::to_string(f.values.cols()) +
                      ", expected k x " + std::to_string(mesh.num_nodes()) + " (one column per node)",
                  {path.string(), 0, "fields", static_cast<long>(i)});
    if (!f.values.allFinite())
      throw Error("field '" + f.name + "' has non-finite values", {path.string(), 0, "fields", static_cast<long>(i)});
  }
}

void check_mesh(const std::filesystem::path& path, const TetMesh& mesh) {
  // Index range and region size; geometry is not required to be valid (a solver may write a failing state).
  if (mesh.region.size() != 0 && mesh.region.size() != mesh.num_tets())
    throw Error("region size does not match the number of tets", {path.string(), 0, "region", -1});
  for (int e = 0; e < mesh.num_tets(); ++e)
    for (int a = 0; a < 4; ++a)
      if (mesh.tets(a, e) < 0 || mesh.tets(a, e) >= mesh.num_nodes())
        throw Error("node index out of range", {path.string(), 0, "tet", e});
}

}  // namespace

TetMesh read_tet_mesh(const std::filesystem::path& path) {
  const std::string ext = extension(path);
  if (ext != ".msh" && ext != ".vtk")
    throw Error("unknown mesh file extension '" + ext + "' (expected .msh or .vtk)", {path.string(), 0, "", -1});
  detail::TextReader in(path);
  return detail::finish(ext == ".msh" ? detail::read_msh(in) : detail::read_vtk(in), in);
}

void write_vtu(const std::filesystem::path& path, const TetMesh& mesh, const std::vector<PointField>& fields) {
  check_mesh(path, mesh);
  check_fields(path, mesh, fields);
  constexpr int kVtkTetra = 10;
  Out o;
  o << "<?xml version=\"1.0\"?>\n"
    << "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
    << "  <UnstructuredGrid>\n"
    << "    <Piece NumberOfPoints=\"" << mesh.num_nodes() << "\" NumberOfCells=\"" << mesh.num_tets() << "\">\n"
    << "      <PointData>\n";
  for (const PointField& f : fields) {
    o << "        <DataArray type=\"Float64\" Name=\"" << f.name << "\" NumberOfComponents=\""
      << static_cast<int>(f.values.rows()) << "\" format=\"ascii\">\n";
    for (int j = 0; j < mesh.num_nodes(); ++j) {
      for (Eigen::Index k = 0; k < f.values.rows(); ++k) o << (k ? " " : "          ") << f.values(k, j);
      o << '\n';
    }
    o << "        </DataArray>\n";
  }
  o << "      </PointData>\n      <CellData>\n";
  if (mesh.region.size() != 0) {
    o << "        <DataArray type=\"Int32\" Name=\"region\" format=\"ascii\">\n";
    for (int e = 0; e < mesh.num_tets(); ++e) o << "          " << mesh.region[e] << '\n';
    o << "        </DataArray>\n";
  }
  o << "      </CellData>\n      <Points>\n"
    << "        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (int j = 0; j < mesh.num_nodes(); ++j)
    o << "          " << mesh.positions_m(0, j) << ' ' << mesh.positions_m(1, j) << ' ' << mesh.positions_m(2, j) << '\n';
  o << "        </DataArray>\n      </Points>\n      <Cells>\n"
    << "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (int e = 0; e < mesh.num_tets(); ++e)
    o << "          " << mesh.tets(0, e) << ' ' << mesh.tets(1, e) << ' ' << mesh.tets(2, e) << ' ' << mesh.tets(3, e) << '\n';
  o << "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (int e = 0; e < mesh.num_tets(); ++e) o << "          " << 4L * (e + 1) << '\n';
  o << "        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (int e = 0; e < mesh.num_tets(); ++e) o << "          " << kVtkTetra << '\n';
  o << "        </DataArray>\n      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  o.save(path);
}

void write_vtk(const std::filesystem::path& path, const TetMesh& mesh, const std::vector<PointField>& fields) {
  check_mesh(path, mesh);
  check_fields(path, mesh, fields);
  Out o;
  o << "# vtk DataFile Version 3.0\ntessera tetrahedral mesh\nASCII\nDATASET UNSTRUCTURED_GRID\n"
    << "POINTS " << mesh.num_nodes() << " double\n";
  for (int j = 0; j < mesh.num_nodes(); ++j)
    o << mesh.positions_m(0, j) << ' ' << mesh.positions_m(1, j) << ' ' << mesh.positions_m(2, j) << '\n';
  o << "CELLS " << mesh.num_tets() << ' ' << 5L * mesh.num_tets() << '\n';
  for (int e = 0; e < mesh.num_tets(); ++e)
    o << "4 " << mesh.tets(0, e) << ' ' << mesh.tets(1, e) << ' ' << mesh.tets(2, e) << ' ' << mesh.tets(3, e) << '\n';
  o << "CELL_TYPES " << mesh.num_tets() << '\n';
  for (int e = 0; e < mesh.num_tets(); ++e) o << "10\n";
  if (mesh.region.size() != 0) {
    o << "CELL_DATA " << mesh.num_tets() << "\nSCALARS region int 1\nLOOKUP_TABLE default\n";
    for (int e = 0; e < mesh.num_tets(); ++e) o << mesh.region[e] << '\n';
  }
  if (!fields.empty()) o << "POINT_DATA " << mesh.num_nodes() << '\n';
  for (const PointField& f : fields) {
    const int k = static_cast<int>(f.values.rows());
    if (k == 1)
      o << "SCALARS " << f.name << " double 1\nLOOKUP_TABLE default\n";
    else if (k == 3)
      o << "VECTORS " << f.name << " double\n";
    else
      o << "FIELD FieldData 1\n" << f.name << ' ' << k << ' ' << mesh.num_nodes() << " double\n";
    for (int j = 0; j < mesh.num_nodes(); ++j) {
      for (int c = 0; c < k; ++c) o << (c ? " " : "") << f.values(c, j);
      o << '\n';
    }
  }
  o.save(path);
}

void write_msh(const std::filesystem::path& path, const TetMesh& mesh) {
  check_mesh(path, mesh);
  Out o;
  o << "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n" << mesh.num_nodes() << '\n';
  for (int j = 0; j < mesh.num_nodes(); ++j)
    o << j + 1 << ' ' << mesh.positions_m(0, j) << ' ' << mesh.positions_m(1, j) << ' ' << mesh.positions_m(2, j) << '\n';
  o << "$EndNodes\n$Elements\n" << mesh.num_tets() << '\n';
  for (int e = 0; e < mesh.num_tets(); ++e) {
    const int tag = mesh.region.size() != 0 ? mesh.region[e] : 0;
    o << e + 1 << " 4 2 " << tag << ' ' << tag;
    for (int a = 0; a < 4; ++a) o << ' ' << mesh.tets(a, e) + 1;
    o << '\n';
  }
  o << "$EndElements\n";
  o.save(path);
}

void write_tet_mesh(const std::filesystem::path& path, const TetMesh& mesh, const std::vector<PointField>& fields) {
  const std::string ext = extension(path);
  if (ext == ".vtu") return write_vtu(path, mesh, fields);
  if (ext == ".vtk") return write_vtk(path, mesh, fields);
  if (ext == ".msh") {
    if (!fields.empty()) throw Error("point fields cannot be written to .msh; use .vtu or .vtk", {path.string(), 0, "fields", -1});
    return write_msh(path, mesh);
  }
  throw Error("unknown mesh file extension '" + ext + "' (expected .vtu, .vtk or .msh)", {path.string(), 0, "", -1});
}

}  // namespace tessera::mesh
