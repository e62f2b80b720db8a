// Legacy VTK reader (ASCII UNSTRUCTURED_GRID), after "VTK File Formats" in the VTK User's Guide:
// classic CELLS (file versions up to 4.2) and the OFFSETS/CONNECTIVITY layout of version 5.1.
#include <algorithm>
#include <cctype>
#include <string>

#include "reader_common.hpp"

namespace tessera::mesh::detail {
namespace {

constexpr long kVtkTetra = 10;

std::string upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

std::string trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return std::string(s);
}

class VtkReader {
 public:
  explicit VtkReader(TextReader& in) : in_(in) {}

  RawMesh read() {
    const Token header = in_.raw_line("the '# vtk DataFile Version x.y' header");
    const std::string h = trim(header.text);
    const std::string prefix = "# VTK DATAFILE VERSION";
    if (upper(h).rfind(prefix, 0) != 0) in_.fail(header.line, "expected '# vtk DataFile Version x.y', got " + printable(h));
    const std::string v = trim(std::string_view(h).substr(prefix.size()));
    if (v.empty() || !std::isdigit(static_cast<unsigned char>(v[0])) || v[0] < '1' || v[0] > '5')
      in_.fail(header.line, "unsupported VTK file version " + printable(v) + " (expected 1.0 to 5.1)");
    version5_ = v[0] == '5';
    in_.raw_line("the title line");
    const Token format = in_.raw_line("ASCII or BINARY");
    const std::string f = upper(trim(format.text));
    if (f == "BINARY") in_.fail(format.line, "binary VTK files are not supported; save the mesh as ASCII");
    if (f != "ASCII") in_.fail(format.line, "expected ASCII, got " + printable(trim(format.text)));
    const std::vector<Token> dataset = in_.line("DATASET UNSTRUCTURED_GRID");
    if (upper(dataset[0].text) != "DATASET" || dataset.size() != 2)
      in_.fail(dataset[0].line, "expected 'DATASET UNSTRUCTURED_GRID'");
    if (upper(dataset[1].text) != "UNSTRUCTURED_GRID")
      in_.fail(dataset[0].line, "only UNSTRUCTURED_GRID datasets are supported, got " + printable(dataset[1].text));

    while (!in_.at_end()) {
      const Token t = in_.token("a section keyword");
      const std::string kw = upper(t.text);
      const std::vector<Token> args = in_.rest_of_line();
      if (kw == "POINTS") {
        points(args, t);
      } else if (kw == "CELLS") {
        cells(args, t);
      } else if (kw == "CELL_TYPES") {
        cell_types(args, t);
      } else if (kw == "CELL_DATA" || kw == "POINT_DATA") {
        arguments(args, t, 1, kw + " n");
        attribute_count_ = in_.count(args[0], kw + " count");
        const long expected = kw == "CELL_DATA" ? static_cast<long>(cell_line_.size()) : static_cast<long>(raw_.positions.size());
        if (attribute_count_ != expected)
          in_.fail(t.line, kw + " declares " + std::to_string(attribute_count_) + " values for " + std::to_string(expected) +
                               (kw == "CELL_DATA" ? " cells" : " points"));
        in_cell_data_ = kw == "CELL_DATA";
      } else if (kw == "SCALARS") {
        scalars(args, t);
      } else if (kw == "VECTORS" || kw == "NORMALS") {
        skip_values(t, 3 * attribute(t), kw);
      } else if (kw == "TENSORS") {
        skip_values(t, 9 * attribute(t), kw);
      } else if (kw == "TEXTURE_COORDINATES" || kw == "COLOR_SCALARS") {
        arguments(args, t, kw == "COLOR_SCALARS" ? 2 : 3, kw + " name components");
        skip_values(t, attribute(t) * in_.count(args[1], "number of components"), kw);
      } else if (kw == "FIELD") {
        field(args, t);
      } else if (kw == "METADATA") {
        while (!trim(in_.raw_line("the blank line that ends METADATA").text).empty()) {
        }
      } else {
        in_.fail(t.line, "unexpected keyword " + printable(t.text));
      }
    }
    return tets();
  }

 private:
  void arguments(const std::vector<Token>& args, const Token& kw, std::size_t n, const std::string& form) const {
    if (args.size() < n) in_.fail(kw.line, "expected '" + form + "'");
  }

  long attribute(const Token& kw) const {
    if (attribute_count_ < 0) in_.fail(kw.line, std::string(kw.text) + " outside CELL_DATA or POINT_DATA");
    return attribute_count_;
  }

  void skip_values(const Token& kw, long n, const std::string& what) {
    for (long i = 0; i < n; ++i) in_.token(std::to_string(n) + " values of " + what + " (line " + std::to_string(kw.line) + ")");
  }

  void points(const std::vector<Token>& args, const Token& kw) {
    arguments(args, kw, 2, "POINTS n type");
    if (!raw_.positions.empty()) in_.fail(kw.line, "second POINTS section");
    const long n = in_.count(args[0], "number of points");
    for (long j = 0; j < n; ++j) {
      Eigen::Vector3d x;
      int line = 0;
      for (int a = 0; a < 3; ++a) {
        const Token c = in_.token("coordinate " + std::to_string(a + 1) + " of point " + std::to_string(j) + " (of " + std::to_string(n) + ")");
        if (a == 0) line = c.line;
        x[a] = in_.real(c, "coordinate of point " + std::to_string(j));
      }
      raw_.positions.push_back(x);
      raw_.node_line.push_back(line);
    }
  }

  long index(const std::string& what) { return in_.integer(in_.token(what), what); }

  void cells(const std::vector<Token>& args, const Token& kw) {
    arguments(args, kw, 2, version5_ ? "CELLS offsets connectivity" : "CELLS n size");
    if (!cell_line_.empty()) in_.fail(kw.line, "second CELLS section");
    if (version5_) {
      const long noff = in_.count(args[0], "number of offsets");
      const long nconn = in_.count(args[1], "connectivity size");
      if (upper(in_.token("OFFSETS").text) != "OFFSETS") in_.fail(kw.line, "expected OFFSETS after CELLS");
      in_.rest_of_line();
      std::vector<long> offsets(static_cast<std::size_t>(noff));
      std::vector<int> lines(static_cast<std::size_t>(noff));
      for (long i = 0; i < noff; ++i) {
        const Token t = in_.token("offset " + std::to_string(i) + " of " + std::to_string(noff));
        offsets[static_cast<std::size_t>(i)] = in_.integer(t, "cell offset");
        lines[static_cast<std::size_t>(i)] = t.line;
        if ((i == 0 && offsets[0] != 0) || (i > 0 && offsets[i] < offsets[i - 1]) || offsets[i] > nconn)
          in_.fail(t.line, "offsets must start at 0 and rise to the connectivity size " + std::to_string(nconn));
      }
      if (noff > 0 && offsets.back() != nconn) in_.fail(lines.back(), "last offset is not the connectivity size " + std::to_string(nconn));
      if (upper(in_.token("CONNECTIVITY").text) != "CONNECTIVITY") in_.fail(kw.line, "expected CONNECTIVITY after the offsets");
      in_.rest_of_line();
      for (long c = 0; c + 1 < noff; ++c) {
        cell_start_.push_back(static_cast<long>(connectivity_.size()));
        cell_line_.push_back(0);
        for (long k = offsets[c]; k < offsets[c + 1]; ++k) {
          const Token t = in_.token("connectivity entry " + std::to_string(k) + " of " + std::to_string(nconn));
          if (k == offsets[c]) cell_line_.back() = t.line;
          connectivity_.push_back(in_.integer(t, "point index"));
        }
      }
      cell_start_.push_back(static_cast<long>(connectivity_.size()));
      return;
    }
    const long n = in_.count(args[0], "number of cells");
    const long size = in_.count(args[1], "CELLS list size");
    long used = 0;
    for (long c = 0; c < n; ++c) {
      const Token k = in_.token("cell " + std::to_string(c) + " of " + std::to_string(n));
      const long npts = in_.count(k, "number of points in cell " + std::to_string(c));
      used += npts + 1;
      if (used > size) in_.fail(k.line, "cells use more than the CELLS list size " + std::to_string(size));
      cell_start_.push_back(static_cast<long>(connectivity_.size()));
      cell_line_.push_back(k.line);
      for (long a = 0; a < npts; ++a) connectivity_.push_back(index("point " + std::to_string(a) + " of cell " + std::to_string(c)));
    }
    if (used != size) in_.fail(kw.line, "CELLS list size " + std::to_string(size) + " but the cells use " + std::to_string(used));
    cell_start_.push_back(static_cast<long>(connectivity_.size()));
  }

  void cell_types(const std::vector<Token>& args, const Token& kw) {
    arguments(args, kw, 1, "CELL_TYPES n");
    const long n = in_.count(args[0], "number of cell types");
    if (n != static_cast<long>(cell_line_.size()))
      in_.fail(kw.line, "CELL_TYPES lists " + std::to_string(n) + " cells but CELLS has " + std::to_string(cell_line_.size()));
    for (long c = 0; c < n; ++c) types_.push_back(index("type of cell " + std::to_string(c) + " of " + std::to_string(n)));
  }

  void scalars(const std::vector<Token>& args, const Token& kw) {
    arguments(args, kw, 2, "SCALARS name type [components]");
    const long n = attribute(kw);
    const long components = args.size() > 2 ? in_.count(args[2], "number of components") : 1;
    if (upper(in_.peek("scalar values").text) == "LOOKUP_TABLE") {
      in_.token("LOOKUP_TABLE");
      in_.rest_of_line();
    }
    if (!(in_cell_data_ && args[0].text == "region")) {
      skip_values(kw, n * components, "SCALARS " + std::string(args[0].text));
      return;
    }
    if (components != 1) in_.fail(kw.line, "region must have one component");
    region_of_cell_.resize(static_cast<std::size_t>(n));
    for (long c = 0; c < n; ++c) region_of_cell_[static_cast<std::size_t>(c)] = static_cast<int>(index("region of cell " + std::to_string(c)));
  }

  void field(const std::vector<Token>& args, const Token& kw) {
    arguments(args, kw, 2, "FIELD name arrays");
    const long arrays = in_.count(args[1], "number of field arrays");
    for (long a = 0; a < arrays; ++a) {
      const std::vector<Token> l = in_.line("field array " + std::to_string(a + 1) + " (name components tuples type)");
      if (l.size() != 4) in_.fail(l[0].line, "expected 'name components tuples type' for a field array");
      skip_values(l[0], in_.count(l[1], "number of components") * in_.count(l[2], "number of tuples"), std::string(l[0].text));
      if (version5_ && upper(in_.peek("next section").text) == "METADATA") {
        in_.token("METADATA");
        while (!trim(in_.raw_line("the blank line that ends METADATA").text).empty()) {
        }
      }
    }
  }

  RawMesh tets() {
    if (raw_.positions.empty()) in_.fail(in_.last_line(), "no POINTS section");
    if (cell_line_.empty()) in_.fail(in_.last_line(), "no CELLS section");
    if (types_.size() != cell_line_.size()) in_.fail(in_.last_line(), "no CELL_TYPES section");
    const long npoints = static_cast<long>(raw_.positions.size());
    for (std::size_t c = 0; c < cell_line_.size(); ++c) {
      if (types_[c] != kVtkTetra) continue;
      const long k = cell_start_[c + 1] - cell_start_[c];
      if (k != 4) in_.fail(cell_line_[c], "tetrahedron (cell type 10) with " + std::to_string(k) + " points", static_cast<long>(c));
      std::array<int, 4> t;
      for (int a = 0; a < 4; ++a) {
        const long p = connectivity_[static_cast<std::size_t>(cell_start_[c] + a)];
        if (p < 0 || p >= npoints)
          in_.fail(cell_line_[c], "point index " + std::to_string(p) + " is outside [0, " + std::to_string(npoints) + ")",
                   static_cast<long>(c));
        t[a] = static_cast<int>(p);
      }
      raw_.tets.push_back(t);
      raw_.tet_line.push_back(cell_line_[c]);
      raw_.region.push_back(region_of_cell_.empty() ? 0 : region_of_cell_[c]);
    }
    if (raw_.tets.empty()) in_.fail(in_.last_line(), "no tetrahedra (cell type 10)");
    return std::move(raw_);
  }

  TextReader& in_;
  bool version5_ = false;
  RawMesh raw_;
  std::vector<long> connectivity_, cell_start_, types_;
  std::vector<int> cell_line_, region_of_cell_;
  long attribute_count_ = -1;
  bool in_cell_data_ = false;
};

}  // namespace

RawMesh read_vtk(TextReader& in) { return VtkReader(in).read(); }

}  // namespace tessera::mesh::detail
