#include "tessera/mesh/io.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tessera/common/error.hpp"
#include "tessera/mesh/generate.hpp"

namespace tessera::mesh {
namespace {

namespace fs = std::filesystem;

fs::path write_fixture(const std::string& name, const std::string& text) {
  const fs::path dir = fs::path(::testing::TempDir()) / "tessera_mesh_io";
  fs::create_directories(dir);
  const fs::path p = dir / name;
  fs::remove(p);  // a fresh file: rewriting one in place makes ext4 flush it on close (slow)
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

// Replaces 1-based line `line` of `text` by `with` (which may hold several lines).
std::string edit_line(const std::string& text, int line, const std::string& with) {
  std::istringstream in(text);
  std::string out, l;
  for (int n = 1; std::getline(in, l); ++n) out += (n == line ? with : l) + "\n";
  return out;
}

std::string first_lines(const std::string& text, int lines) {
  std::istringstream in(text);
  std::string out, l;
  for (int n = 1; n <= lines && std::getline(in, l); ++n) out += l + "\n";
  return out;
}

// Reading `text` as `name` fails with an Error at name:line whose message contains `words`.
void expect_read_error(const std::string& name, const std::string& text, int line, const std::string& words) {
  const fs::path p = write_fixture(name, text);
  try {
    read_tet_mesh(p);
    FAIL() << name << ": no error, expected '" << words << "'";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.context().file, p.string()) << what;
    EXPECT_EQ(e.context().line, line) << what;
    EXPECT_NE(what.find(p.string() + ":" + std::to_string(line) + ":"), std::string::npos) << what;
    EXPECT_NE(what.find(words), std::string::npos) << what;
  }
}

// Two tets sharing face (e1, e2, e3): (0, e1, e2, e3) and (e1, e2, e3, (1,1,1)).
void expect_two_tets(const TetMesh& m, const std::vector<int>& region) {
  ASSERT_EQ(m.num_nodes(), 5);
  ASSERT_EQ(m.num_tets(), 2);
  Eigen::Matrix<double, 3, 5> x;
  x << 0, 1, 0, 0, 1,  //
      0, 0, 1, 0, 1,   //
      0, 0, 0, 1, 1;
  EXPECT_EQ(m.positions_m, x);
  EXPECT_EQ(m.tets.col(0), Eigen::Vector4i(0, 1, 2, 3));
  EXPECT_EQ(m.tets.col(1), Eigen::Vector4i(1, 2, 3, 4));
  ASSERT_EQ(m.region.size(), static_cast<Eigen::Index>(region.size()));
  for (std::size_t e = 0; e < region.size(); ++e) EXPECT_EQ(m.region[static_cast<Eigen::Index>(e)], region[e]);
}

// Gmsh 2.2 with a physical name block, node tags 10..50, a point and a triangle to ignore.
const std::string kMsh2 =
    "$MeshFormat\n"                 // 1
    "2.2 0 8\n"                     // 2
    "$EndMeshFormat\n"              // 3
    "$PhysicalNames\n"              // 4
    "1\n"                           // 5
    "3 7 \"tissue\"\n"              // 6
    "$EndPhysicalNames\n"           // 7
    "$Nodes\n"                      // 8
    "5\n"                           // 9
    "10 0 0 0\n"                    // 10
    "20 1 0 0\n"                    // 11
    "30 0 1 0\n"                    // 12
    "40 0 0 1\n"                    // 13
    "50 1 1 1\n"                    // 14
    "$EndNodes\n"                   // 15
    "$Elements\n"                   // 16
    "4\n"                           // 17
    "1 15 2 0 1 10\n"               // 18
    "2 2 2 0 1 10 20 30\n"          // 19
    "3 4 2 7 1 10 20 30 40\n"       // 20
    "4 4 2 7 1 20 30 40 50\n"       // 21
    "$EndElements\n";               // 22

// Gmsh 4.1: entities with a physical tag on the volume, two node blocks, tags 3, 100, 7, 8, 9.
const std::string kMsh4 =
    "$MeshFormat\n"                 // 1
    "4.1 0 8\n"                     // 2
    "$EndMeshFormat\n"              // 3
    "$Entities\n"                   // 4
    "0 0 1 1\n"                     // 5
    "1 0 0 0 1 1 1 0 0\n"           // 6
    "1 0 0 0 1 1 1 1 5 1 1\n"       // 7
    "$EndEntities\n"                // 8
    "$Nodes\n"                      // 9
    "2 5 3 100\n"                   // 10
    "3 1 0 3\n"                     // 11
    "3\n"                           // 12
    "100\n"                         // 13
    "7\n"                           // 14
    "0 0 0\n"                       // 15
    "1 0 0\n"                       // 16
    "0 1 0\n"                       // 17
    "2 1 0 2\n"                     // 18
    "8\n"                           // 19
    "9\n"                           // 20
    "0 0 1\n"                       // 21
    "1 1 1\n"                       // 22
    "$EndNodes\n"                   // 23
    "$Elements\n"                   // 24
    "2 3 1 3\n"                     // 25
    "2 1 2 1\n"                     // 26
    "1 3 100 7\n"                   // 27
    "3 1 4 2\n"                     // 28
    "2 3 100 7 8\n"                 // 29
    "3 100 7 8 9\n"                 // 30
    "$EndElements\n";               // 31

// Legacy VTK 3.0: a triangle between the tets (skipped), region cell data, point vectors to skip.
const std::string kVtk3 =
    "# vtk DataFile Version 3.0\n"  // 1
    "two tets\n"                    // 2
    "ASCII\n"                       // 3
    "DATASET UNSTRUCTURED_GRID\n"   // 4
    "POINTS 5 double\n"             // 5
    "0 0 0 1 0 0\n"                 // 6
    "0 1 0 0 0 1\n"                 // 7
    "1 1 1\n"                       // 8
    "CELLS 3 14\n"                  // 9
    "4 0 1 2 3\n"                   // 10
    "3 1 2 3\n"                     // 11
    "4 1 2 3 4\n"                   // 12
    "CELL_TYPES 3\n"                // 13
    "10\n"                          // 14
    "5\n"                           // 15
    "10\n"                          // 16
    "CELL_DATA 3\n"                 // 17
    "SCALARS region int 1\n"        // 18
    "LOOKUP_TABLE default\n"        // 19
    "4\n"                           // 20
    "0\n"                           // 21
    "6\n"                           // 22
    "POINT_DATA 5\n"                // 23
    "VECTORS u double\n"            // 24
    "0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n";  // 25

// VTK 5.1 (what current ParaView writes): OFFSETS / CONNECTIVITY and METADATA blocks.
const std::string kVtk5 =
    "# vtk DataFile Version 5.1\n"
    "vtk output\n"
    "ASCII\n"
    "DATASET UNSTRUCTURED_GRID\n"
    "POINTS 5 float\n"
    "0 0 0 1 0 0 0 1 0\n"
    "0 0 1 1 1 1\n"
    "METADATA\n"
    "INFORMATION 0\n"
    "\n"
    "CELLS 3 8\n"
    "OFFSETS vtktypeint64\n"
    "0 4 8\n"
    "CONNECTIVITY vtktypeint64\n"
    "0 1 2 3 1 2 3 4\n"
    "CELL_TYPES 2\n"
    "10\n"
    "10\n";

TEST(ReadMsh, Version22WithTagsAndLowerDimensionalElements) {
  expect_two_tets(read_tet_mesh(write_fixture("v2.msh", kMsh2)), {7, 7});
}

TEST(ReadMsh, Version41WithEntityBlocksAndSparseTags) {
  expect_two_tets(read_tet_mesh(write_fixture("v4.msh", kMsh4)), {5, 5});
}

TEST(ReadMsh, UntaggedElementsGiveEmptyRegion) {
  std::string t = edit_line(kMsh2, 20, "3 4 2 0 1 10 20 30 40");
  t = edit_line(t, 21, "4 4 0 20 30 40 50");
  expect_two_tets(read_tet_mesh(write_fixture("untagged.msh", t)), {});
}

TEST(ReadVtk, Version3SkipsOtherCellsAndReadsRegion) {
  expect_two_tets(read_tet_mesh(write_fixture("v3.vtk", kVtk3)), {4, 6});
}

TEST(ReadVtk, Version51OffsetsAndConnectivity) { expect_two_tets(read_tet_mesh(write_fixture("v5.vtk", kVtk5)), {}); }

TEST(ReadMsh, BrokenFilesNameFileAndLine) {
  expect_read_error("truncated.msh", first_lines(kMsh2, 12), 13, "unexpected end of file: expected node 4 of 5");
  expect_read_error("count_high.msh", edit_line(kMsh2, 9, "6"), 15, "$EndNodes after 5 nodes; the count says 6");
  expect_read_error("count_low.msh", edit_line(kMsh2, 9, "4"), 14, "expected $EndNodes after 4 nodes");
  expect_read_error("elements_low.msh", edit_line(kMsh2, 17, "3"), 21, "expected $EndElements after 3 elements");
  expect_read_error("bad_number.msh", edit_line(kMsh2, 12, "30 0 abc 0"), 12, "expected a number for node coordinate, got 'abc'");
  expect_read_error("nan.msh", edit_line(kMsh2, 12, "30 0 nan 0"), 12, "not finite");
  expect_read_error("inf.msh", edit_line(kMsh2, 13, "40 0 0 -inf"), 13, "not finite");
  expect_read_error("missing_node.msh", edit_line(kMsh2, 21, "4 4 2 7 1 20 30 40 60"), 21,
                    "node tag 60, which $Nodes does not define");
  expect_read_error("short_tet.msh", edit_line(kMsh2, 20, "3 4 2 7 1 10 20 30"), 20, "expected 9 values for a tetrahedron");
  expect_read_error("inverted.msh", edit_line(kMsh2, 21, "4 4 2 7 1 30 20 40 50"), 21, "element 1: inverted tetrahedron");
  expect_read_error("repeated.msh", edit_line(kMsh2, 21, "4 4 2 7 1 20 30 40 40"), 21, "node 3 appears twice");
  expect_read_error("flat.msh", edit_line(kMsh2, 14, "50 0.4 0.6 0"), 21, "degenerate tetrahedron");
  expect_read_error("duplicate_tag.msh", edit_line(kMsh2, 14, "40 1 1 1"), 14, "node tag 40 defined twice");
  expect_read_error("version.msh", edit_line(kMsh2, 2, "3.0 0 8"), 2, "unsupported .msh format version '3.0'");
  expect_read_error("binary.msh", edit_line(kMsh2, 2, "2.2 1 8"), 2, "binary .msh files are not supported");
  expect_read_error("not_msh.msh", "hello\n", 1, "expected $MeshFormat");
  expect_read_error("empty.msh", "", 1, "unexpected end of file: expected $MeshFormat");
  std::string no_tets = edit_line(kMsh2, 17, "2");
  no_tets = edit_line(edit_line(no_tets, 20, "$EndElements"), 21, "");
  expect_read_error("no_tets.msh", first_lines(no_tets, 20), 21, "no tetrahedra (element type 4)");
  expect_read_error("no_end.msh", first_lines(kMsh2, 6), 7, "unexpected end of file: expected $EndPhysicalNames");
}

TEST(ReadMsh, NonManifoldFaceNamesTheThirdTet) {
  std::string t = edit_line(kMsh2, 9, "6");
  t = edit_line(t, 14, "50 1 1 1\n60 0.4 0.4 0.4");  // inserts a line: later lines shift by one
  t = edit_line(t, 18, "5");
  t = edit_line(t, 22, "4 4 2 7 1 20 30 40 50\n5 4 2 7 1 20 30 40 60");
  expect_read_error("non_manifold.msh", t, 23, "face shared by more than two tetrahedra");
}

TEST(ReadMsh, BrokenVersion41BlocksNameFileAndLine) {
  expect_read_error("v4_count.msh", edit_line(kMsh4, 10, "2 6 3 100"), 23, "node blocks hold 5 nodes; the $Nodes header says 6");
  expect_read_error("v4_coords.msh", edit_line(kMsh4, 16, "1 0"), 16, "expected 3 values for node coordinates");
  expect_read_error("v4_elements.msh", edit_line(kMsh4, 25, "2 4 1 3"), 31, "element blocks hold 3 elements; the $Elements header says 4");
  expect_read_error("v4_tet.msh", edit_line(kMsh4, 30, "3 100 7 8"), 30, "expected 5 values for a tetrahedron");
  expect_read_error("v4_truncated.msh", first_lines(kMsh4, 27), 28, "unexpected end of file: expected element block 2 of 2");
  expect_read_error("v4_version.msh", edit_line(kMsh4, 2, "4.0 0 8"), 2, "unsupported .msh format version '4.0'");
}

TEST(ReadVtk, BrokenFilesNameFileAndLine) {
  expect_read_error("truncated.vtk", first_lines(kVtk3, 7), 8, "unexpected end of file: expected coordinate 1 of point 4");
  expect_read_error("binary.vtk", edit_line(kVtk3, 3, "BINARY"), 3, "binary VTK files are not supported");
  expect_read_error("nan.vtk", edit_line(kVtk3, 7, "0 NaN 0 0 0 1"), 7, "not finite");
  expect_read_error("bad_number.vtk", edit_line(kVtk3, 8, "1 1 x"), 8, "expected a number for coordinate of point 4, got 'x'");
  expect_read_error("out_of_range.vtk", edit_line(kVtk3, 12, "4 1 2 3 5"), 12, "point index 5 is outside [0, 5)");
  expect_read_error("cells_size.vtk", edit_line(kVtk3, 9, "CELLS 3 15"), 9, "CELLS list size 15 but the cells use 14");
  expect_read_error("cell_types.vtk", edit_line(kVtk3, 13, "CELL_TYPES 2"), 13, "CELL_TYPES lists 2 cells but CELLS has 3");
  expect_read_error("tet_points.vtk", edit_line(edit_line(kVtk3, 9, "CELLS 3 13"), 12, "3 1 2 3"), 12,
                    "tetrahedron (cell type 10) with 3 points");
  expect_read_error("inverted.vtk", edit_line(kVtk3, 12, "4 2 1 3 4"), 12, "inverted tetrahedron");
  expect_read_error("cell_data.vtk", edit_line(kVtk3, 17, "CELL_DATA 2"), 17, "CELL_DATA declares 2 values for 3 cells");
  expect_read_error("version.vtk", edit_line(kVtk3, 1, "# vtk DataFile Version 6.0"), 1, "unsupported VTK file version '6.0'");
  expect_read_error("dataset.vtk", edit_line(kVtk3, 4, "DATASET POLYDATA"), 4, "only UNSTRUCTURED_GRID datasets are supported");
  expect_read_error("keyword.vtk", edit_line(kVtk3, 23, "POINT_DAT 5"), 23, "unexpected keyword 'POINT_DAT'");
  expect_read_error("no_tets.vtk", edit_line(edit_line(kVtk3, 14, "5"), 16, "5"), 26, "no tetrahedra (cell type 10)");
}

// Every prefix of every valid fixture, and a one-byte corruption at every position, either
// reads as a valid mesh or throws tessera::Error located in the file: no crash, no other exception.
TEST(ReadTetMesh, TruncatedOrCorruptedFixturesGiveErrorsOnly) {
  const std::vector<std::pair<std::string, std::string>> fixtures = {
      {"fuzz_v2.msh", kMsh2}, {"fuzz_v4.msh", kMsh4}, {"fuzz_v3.vtk", kVtk3}, {"fuzz_v5.vtk", kVtk5}};
  int errors = 0, valid = 0;
  auto attempt = [&](const std::string& name, const std::string& text) {
    const fs::path p = write_fixture(name, text);
    try {
      const TetMesh m = read_tet_mesh(p);
      EXPECT_GE(m.num_tets(), 1);
      ++valid;
    } catch (const Error& e) {
      EXPECT_EQ(e.context().file, p.string());
      EXPECT_GE(e.context().line, 1) << e.what();
      ++errors;
    }
  };
  for (const auto& [name, text] : fixtures) {
    for (std::size_t n = 0; n < text.size(); ++n) attempt(name, text.substr(0, n));
    for (std::size_t i = 0; i < text.size(); ++i) {
      std::string t = text;
      t[i] = "9- \nx."[i % 6];  // cycle through digit, sign, blank, line end, letter, point
      attempt(name, t);
    }
  }
  EXPECT_GT(errors, 1500);
  EXPECT_GT(valid, 10);  // e.g. a dropped final newline, or a coordinate digit changed
}

TEST(ReadTetMesh, UnknownExtensionAndMissingFile) {
  EXPECT_THROW(read_tet_mesh(write_fixture("mesh.stl", "solid\n")), Error);
  try {
    read_tet_mesh("/nonexistent/dir/mesh.msh");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/mesh.msh: cannot open"), std::string::npos) << e.what();
  }
}

TetMesh tagged_uterus() {
  TetMesh m = make_uterus(UterusSpec{});
  m.region.resize(m.num_tets());
  for (int e = 0; e < m.num_tets(); ++e) m.region[e] = 1 + e % 3;
  return m;
}

// Written coordinates read back bit-identical (shortest round-trip decimal), connectivity unchanged.
TEST(WriteMesh, MshAndVtkRoundTripExactly) {
  const TetMesh m = tagged_uterus();
  for (const char* name : {"round.msh", "round.vtk"}) {
    const fs::path p = fs::path(::testing::TempDir()) / name;
    write_tet_mesh(p, m);
    const TetMesh r = read_tet_mesh(p);
    EXPECT_EQ(r.positions_m, m.positions_m) << name;
    EXPECT_EQ(r.tets, m.tets) << name;
    EXPECT_EQ(r.region, m.region) << name;
  }
}

TEST(WriteMesh, VtkKeepsPointFieldsReadable) {
  const TetMesh m = make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.1, 0.02, 0.02), 5, 1, 1);
  const Eigen::MatrixXd u = Eigen::MatrixXd::Random(3, m.num_nodes()) * 1e-3;
  const Eigen::MatrixXd p = Eigen::MatrixXd::Random(1, m.num_nodes());
  const Eigen::MatrixXd s = Eigen::MatrixXd::Random(6, m.num_nodes());
  const fs::path path = fs::path(::testing::TempDir()) / "fields.vtk";
  write_vtk(path, m, {{"displacement", u}, {"pressure", p}, {"stress", s}});
  const TetMesh r = read_tet_mesh(path);  // the reader skips the three kinds of point data
  EXPECT_EQ(r.positions_m, m.positions_m);
  EXPECT_EQ(r.tets, m.tets);
}

// Values of the <DataArray ... Name="name"> (or the Points array when name is empty) of a .vtu file.
std::vector<double> vtu_array(const std::string& text, const std::string& name) {
  const std::string tag = name.empty() ? "<Points>" : "Name=\"" + name + "\"";
  std::size_t at = text.find(tag);
  EXPECT_NE(at, std::string::npos) << tag;
  at = text.find('>', text.find("<DataArray", name.empty() ? at : text.rfind("<DataArray", at))) + 1;
  const std::size_t end = text.find("</DataArray>", at);
  std::istringstream in(text.substr(at, end - at));
  std::vector<double> v;
  for (std::string tok; in >> tok;) v.push_back(std::strtod(tok.c_str(), nullptr));
  return v;
}

TEST(WriteMesh, VtuHoldsExactPointsConnectivityAndFields) {
  const TetMesh m = tagged_uterus();
  Eigen::MatrixXd velocity = Eigen::MatrixXd::Random(3, m.num_nodes());
  const fs::path path = fs::path(::testing::TempDir()) / "mesh.vtu";
  write_vtu(path, m, {{"velocity", velocity}});
  std::ifstream f(path);
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("NumberOfPoints=\"" + std::to_string(m.num_nodes()) + "\" NumberOfCells=\"" +
                      std::to_string(m.num_tets()) + "\""),
            std::string::npos);
  const std::vector<double> x = vtu_array(text, ""), conn = vtu_array(text, "connectivity"),
                            offsets = vtu_array(text, "offsets"), types = vtu_array(text, "types"),
                            v = vtu_array(text, "velocity"), region = vtu_array(text, "region");
  ASSERT_EQ(x.size(), 3u * m.num_nodes());
  ASSERT_EQ(conn.size(), 4u * m.num_tets());
  ASSERT_EQ(v.size(), 3u * m.num_nodes());
  ASSERT_EQ(region.size(), static_cast<std::size_t>(m.num_tets()));
  for (int j = 0; j < m.num_nodes(); ++j)
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(x[static_cast<std::size_t>(3 * j + a)], m.positions_m(a, j));
      EXPECT_EQ(v[static_cast<std::size_t>(3 * j + a)], velocity(a, j));
    }
  for (int e = 0; e < m.num_tets(); ++e) {
    for (int a = 0; a < 4; ++a) EXPECT_EQ(conn[static_cast<std::size_t>(4 * e + a)], m.tets(a, e));
    EXPECT_EQ(offsets[static_cast<std::size_t>(e)], 4.0 * (e + 1));
    EXPECT_EQ(types[static_cast<std::size_t>(e)], 10.0);
    EXPECT_EQ(region[static_cast<std::size_t>(e)], m.region[e]);
  }
}

TEST(WriteMesh, BadFieldsAndPathsAreErrors) {
  const TetMesh m = make_box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), 1, 1, 1);
  const fs::path p = fs::path(::testing::TempDir()) / "bad.vtu";
  try {
    write_vtu(p, m, {{"force", Eigen::MatrixXd::Zero(3, 7)}});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("field 'force' is 3 x 7, expected k x 8"), std::string::npos) << e.what();
  }
  Eigen::MatrixXd nan = Eigen::MatrixXd::Zero(1, 8);
  nan(0, 3) = std::nan("");
  EXPECT_THROW(write_vtk(p, m, {{"p", nan}}), Error);
  EXPECT_THROW(write_vtu(p, m, {{"two words", Eigen::MatrixXd::Zero(1, 8)}}), Error);
  EXPECT_THROW(write_tet_mesh(fs::path(::testing::TempDir()) / "f.msh", m, {{"p", Eigen::MatrixXd::Zero(1, 8)}}), Error);
  EXPECT_THROW(write_tet_mesh(fs::path(::testing::TempDir()) / "f.obj", m), Error);
  EXPECT_THROW(write_msh("/nonexistent/dir/f.msh", m), Error);
}

}  // namespace
}  // namespace tessera::mesh
