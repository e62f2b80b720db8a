// Gmsh .msh reader, ASCII formats 2.2 and 4.1, following the Gmsh reference manual's "MSH file format"
// section (node and element blocks; element type 4 = 4-node tetrahedron).
#include <string>
#include <unordered_map>

#include "reader_common.hpp"

namespace tessera::mesh::detail {
namespace {

using Lines = std::vector<Token>;

std::string text(const Token& t) { return std::string(t.text); }

bool is(const Lines& l, const char* word) { return !l.empty() && l[0].text == word; }

// Skips lines up to and including the one that starts with `end`.
void skip_section(TextReader& in, const std::string& end) {
  while (!is(in.line(end), end.c_str())) {
  }
}

void expect_end(TextReader& in, const std::string& end, const std::string& after) {
  const Lines l = in.line(end);
  if (!is(l, end.c_str())) in.fail(l[0].line, "expected " + end + " after " + after + ", got " + printable(l[0].text));
}

void expect_tokens(const TextReader& in, const Lines& l, std::size_t n, const std::string& what) {
  if (l.size() != n)
    in.fail(l[0].line, "expected " + std::to_string(n) + " values for " + what + ", got " + std::to_string(l.size()));
}

class MshReader {
 public:
  explicit MshReader(TextReader& in) : in_(in) {}

  RawMesh read() {
    const Lines first = in_.line("$MeshFormat");
    if (!is(first, "$MeshFormat")) in_.fail(first[0].line, "expected $MeshFormat, got " + printable(first[0].text));
    const Lines format = in_.line("format version, file type and data size");
    expect_tokens(in_, format, 3, "$MeshFormat (version file-type data-size)");
    version_ = text(format[0]);
    if (version_ != "2.2" && version_ != "4.1")
      in_.fail(format[0].line, "unsupported .msh format version " + printable(version_) + " (expected 2.2 or 4.1)");
    if (format[1].text != "0")
      in_.fail(format[1].line, "binary .msh files are not supported (file-type " + printable(format[1].text) +
                                   "); save the mesh as ASCII");
    expect_end(in_, "$EndMeshFormat", "the format line");
    bool have_nodes = false, have_elements = false;
    while (!in_.at_end()) {
      const Lines header = in_.line("a section");
      const std::string name = text(header[0]);
      if (name.size() < 2 || name[0] != '$' || name.rfind("$End", 0) == 0)
        in_.fail(header[0].line, "expected a section header such as $Nodes, got " + printable(name));
      if (name == "$Nodes") {
        version_ == "2.2" ? nodes_v2() : nodes_v4();
        have_nodes = true;
      } else if (name == "$Elements") {
        if (!have_nodes) in_.fail(header[0].line, "$Elements before $Nodes");
        version_ == "2.2" ? elements_v2() : elements_v4();
        have_elements = true;
      } else if (name == "$Entities" && version_ == "4.1") {
        entities_v4();
      } else {
        skip_section(in_, "$End" + name.substr(1));
      }
    }
    if (!have_nodes) in_.fail(in_.last_line(), "no $Nodes section");
    if (!have_elements) in_.fail(in_.last_line(), "no $Elements section");
    if (raw_.tets.empty()) in_.fail(in_.last_line(), "no tetrahedra (element type 4) in $Elements");
    return std::move(raw_);
  }

 private:
  void add_node(long tag, const Lines& l, std::size_t first) {
    if (!index_of_tag_.emplace(tag, static_cast<int>(raw_.positions.size())).second)
      in_.fail(l[0].line, "node tag " + std::to_string(tag) + " defined twice");
    Eigen::Vector3d x;
    for (int a = 0; a < 3; ++a) x[a] = in_.real(l[first + a], "node coordinate");
    raw_.positions.push_back(x);
    raw_.node_line.push_back(l[0].line);
  }

  void add_tet(const Lines& l, std::size_t first, int region) {
    std::array<int, 4> t;
    for (int a = 0; a < 4; ++a) {
      const long tag = in_.integer(l[first + a], "tetrahedron node tag");
      const auto it = index_of_tag_.find(tag);
      if (it == index_of_tag_.end())
        in_.fail(l[first + a].line, "tetrahedron refers to node tag " + std::to_string(tag) +
                                        ", which $Nodes does not define");
      t[a] = it->second;
    }
    raw_.tets.push_back(t);
    raw_.region.push_back(region);
    raw_.tet_line.push_back(l[0].line);
  }

  void nodes_v2() {
    const Lines count = in_.line("the number of nodes");
    expect_tokens(in_, count, 1, "the $Nodes count");
    const long n = in_.count(count[0], "number of nodes");
    for (long i = 0; i < n; ++i) {
      const Lines l = in_.line("node " + std::to_string(i + 1) + " of " + std::to_string(n));
      if (is(l, "$EndNodes"))
        in_.fail(l[0].line, "$EndNodes after " + std::to_string(i) + " nodes; the count says " + std::to_string(n));
      expect_tokens(in_, l, 4, "a node (tag x y z)");
      add_node(in_.integer(l[0], "node tag"), l, 1);
    }
    expect_end(in_, "$EndNodes", std::to_string(n) + " nodes");
  }

  void elements_v2() {
    const Lines count = in_.line("the number of elements");
    expect_tokens(in_, count, 1, "the $Elements count");
    const long n = in_.count(count[0], "number of elements");
    for (long i = 0; i < n; ++i) {
      const Lines l = in_.line("element " + std::to_string(i + 1) + " of " + std::to_string(n));
      if (is(l, "$EndElements"))
        in_.fail(l[0].line, "$EndElements after " + std::to_string(i) + " elements; the count says " + std::to_string(n));
      if (l.size() < 3) in_.fail(l[0].line, "expected an element (tag type num-tags tags... nodes...)");
      const long type = in_.integer(l[1], "element type");
      const long ntags = in_.count(l[2], "number of element tags");
      if (type != 4) continue;
      expect_tokens(in_, l, 3 + static_cast<std::size_t>(ntags) + 4, "a tetrahedron with " + std::to_string(ntags) + " tags");
      const int region = ntags > 0 ? static_cast<int>(in_.integer(l[3], "physical tag")) : 0;
      add_tet(l, 3 + static_cast<std::size_t>(ntags), region);
    }
    expect_end(in_, "$EndElements", std::to_string(n) + " elements");
  }

  // $Entities: points, curves, surfaces, volumes, one per line; keeps each volume's first physical tag.
  void entities_v4() {
    const Lines count = in_.line("entity counts");
    expect_tokens(in_, count, 4, "$Entities counts (points curves surfaces volumes)");
    long below = 0;
    for (int d = 0; d < 3; ++d) below += in_.count(count[d], "number of entities");
    const long volumes = in_.count(count[3], "number of volumes");
    for (long i = 0; i < below; ++i) in_.line("an entity");
    for (long i = 0; i < volumes; ++i) {
      const Lines l = in_.line("volume entity " + std::to_string(i + 1));
      if (l.size() < 8) in_.fail(l[0].line, "expected a volume entity (tag bbox(6) num-physical-tags ...)");
      const long tag = in_.integer(l[0], "volume tag");
      const long nphys = in_.count(l[7], "number of physical tags");
      if (l.size() < 8 + static_cast<std::size_t>(nphys)) in_.fail(l[0].line, "volume entity lists fewer physical tags than it declares");
      physical_of_volume_[tag] = nphys > 0 ? static_cast<int>(in_.integer(l[8], "physical tag")) : 0;
    }
    expect_end(in_, "$EndEntities", "the entities");
  }

  void nodes_v4() {
    const Lines header = in_.line("$Nodes header");
    expect_tokens(in_, header, 4, "the $Nodes header (blocks nodes min-tag max-tag)");
    const long blocks = in_.count(header[0], "number of node blocks");
    const long total = in_.count(header[1], "number of nodes");
    long seen = 0;
    for (long b = 0; b < blocks; ++b) {
      const Lines block = in_.line("node block " + std::to_string(b + 1) + " of " + std::to_string(blocks));
      expect_tokens(in_, block, 4, "a node block header (entity-dim entity-tag parametric count)");
      const long dim = in_.count(block[0], "entity dimension");
      const long parametric = in_.count(block[2], "parametric flag");
      const long n = in_.count(block[3], "number of nodes in block");
      if (seen + n > total) in_.fail(block[0].line, "node blocks hold more nodes than the $Nodes header's " + std::to_string(total));
      std::vector<long> tags(static_cast<std::size_t>(n));
      for (long i = 0; i < n; ++i) tags[static_cast<std::size_t>(i)] = in_.integer(in_.token("node tag"), "node tag");
      for (long i = 0; i < n; ++i) {
        const Lines l = in_.line("node coordinates");
        expect_tokens(in_, l, 3 + static_cast<std::size_t>(parametric ? dim : 0), "node coordinates (x y z)");
        add_node(tags[static_cast<std::size_t>(i)], l, 0);
      }
      seen += n;
    }
    if (seen != total)
      in_.fail(in_.last_line(), "node blocks hold " + std::to_string(seen) + " nodes; the $Nodes header says " + std::to_string(total));
    expect_end(in_, "$EndNodes", std::to_string(blocks) + " node blocks");
  }

  void elements_v4() {
    const Lines header = in_.line("$Elements header");
    expect_tokens(in_, header, 4, "the $Elements header (blocks elements min-tag max-tag)");
    const long blocks = in_.count(header[0], "number of element blocks");
    const long total = in_.count(header[1], "number of elements");
    long seen = 0;
    for (long b = 0; b < blocks; ++b) {
      const Lines block = in_.line("element block " + std::to_string(b + 1) + " of " + std::to_string(blocks));
      expect_tokens(in_, block, 4, "an element block header (entity-dim entity-tag type count)");
      const long dim = in_.count(block[0], "entity dimension");
      const long entity = in_.integer(block[1], "entity tag");
      const long type = in_.integer(block[2], "element type");
      const long n = in_.count(block[3], "number of elements in block");
      if (seen + n > total) in_.fail(block[0].line, "element blocks hold more elements than the $Elements header's " + std::to_string(total));
      int region = 0;
      if (dim == 3) {
        const auto it = physical_of_volume_.find(entity);
        if (it != physical_of_volume_.end()) region = it->second;
      }
      for (long i = 0; i < n; ++i) {
        const Lines l = in_.line("element " + std::to_string(i + 1) + " of block " + std::to_string(b + 1));
        if (type != 4) continue;
        expect_tokens(in_, l, 5, "a tetrahedron (tag n1 n2 n3 n4)");
        add_tet(l, 1, region);
      }
      seen += n;
    }
    if (seen != total)
      in_.fail(in_.last_line(), "element blocks hold " + std::to_string(seen) + " elements; the $Elements header says " + std::to_string(total));
    expect_end(in_, "$EndElements", std::to_string(blocks) + " element blocks");
  }

  TextReader& in_;
  std::string version_;
  RawMesh raw_;
  std::unordered_map<long, int> index_of_tag_;
  std::unordered_map<long, int> physical_of_volume_;
};

}  // namespace

RawMesh read_msh(TextReader& in) { return MshReader(in).read(); }

}  // namespace tessera::mesh::detail
