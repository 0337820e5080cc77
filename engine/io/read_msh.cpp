// Gmsh .msh reader: format 2.2 and 4.1, ASCII and binary (little-endian, data size 8). Sections are
// $Name ... $EndName; $MeshFormat, $Entities (4.1), $Nodes and $Elements are read, every other section is
// skipped. Node and element tags may be any unique positive integers. Elements of dimension 0-2 (points,
// lines, triangles, quadrangles) are skipped; 4-node tetrahedra (type 4) and 8-node hexahedra (type 5)
// are the cells, other 3D types are refused. A cell's material is its physical tag (2.2: the element's
// first tag; 4.1: the first physical tag of its volume entity), with 65536 standing for material 0 as
// hewmesh writes it; 0 when there is none. Vertices and cells are returned in tag order.
#include <map>
#include <optional>

#include "mesh_source.h"

namespace hewmesh::io::detail {

namespace {

struct GmshType {
  int nodes, dim;
};

std::optional<GmshType> gmsh_type(int64_t type) {
  static const std::map<int64_t, GmshType> k{
      {1, {2, 1}},   {2, {3, 2}},   {3, {4, 2}},   {4, {4, 3}},    {5, {8, 3}},    {6, {6, 3}},   {7, {5, 3}},
      {8, {3, 1}},   {9, {6, 2}},   {10, {9, 2}},  {11, {10, 3}},  {12, {27, 3}},  {13, {18, 3}}, {14, {14, 3}},
      {15, {1, 0}},  {16, {8, 2}},  {17, {20, 3}}, {18, {15, 3}},  {19, {13, 3}},  {20, {9, 2}},  {21, {10, 2}},
      {22, {12, 2}}, {23, {15, 2}}, {24, {15, 2}}, {25, {21, 2}},  {26, {4, 1}},   {27, {5, 1}},  {28, {6, 1}},
      {29, {20, 3}}, {30, {35, 3}}, {31, {56, 3}}, {92, {64, 3}},  {93, {125, 3}}};
  auto it = k.find(type);
  if (it == k.end()) return std::nullopt;
  return it->second;
}

constexpr int64_t kMaxTag = INT64_MAX;
constexpr int64_t kBackgroundTag = 65536;  // hewmesh's physical tag for material 0

struct MshReader {
  const MeshSource& src;
  Tokens tok;
  bool v4 = false, binary = false;
  std::map<std::string, std::size_t> seen;   // section -> offset
  std::map<int64_t, int64_t> volume_physical;  // 4.1 volume entity tag -> first physical tag (absent: none)
  TagIndex node_tags, element_tags;
  std::vector<Eigen::Vector3d> vertices;
  std::vector<int64_t> element_nodes;        // node tags, t.nodes per cell
  std::vector<std::size_t> element_offsets;  // where each cell was read
  CellTable t;

  [[noreturn]] void fail_at(std::size_t offset, const std::string& what) const {
    if (binary) src.fail_at_byte(offset, what);
    src.fail_at_line(offset, what);
  }
  void expect_end(const std::string& name) {
    const std::string_view w = tok.next();
    if (w == "$End" + name) return;
    std::string found = "the end of the file";
    if (!w.empty()) found = std::string(1, '\'').append(shown(w)).append(1, '\'');
    tok.fail("expected $End" + name + ", found " + found);
  }

  void mesh_format() {
    const std::string_view ver = tok.word("the format version");
    if (ver == "4.1") v4 = true;
    else if (ver == "2.2" || ver == "2" || ver == "2.0" || ver == "2.1") v4 = false;
    else src.unsupported("line " + std::to_string(src.line_of(tok.offset())) + ": Gmsh format " + shown(ver) +
                         " is not supported; expected 2.2 or 4.1");
    binary = tok.integer("the file type", 0, 1) == 1;
    const int64_t data_size = tok.integer("the data size", 4, 8);
    if (binary) {
      if (data_size != 8) src.unsupported("binary Gmsh files with data size " + std::to_string(data_size) + " are not supported; expected 8");
      BinaryCursor b(src, tok.end_of_line(), src.size());
      const auto one = b.get<int32_t>("the byte-order mark");
      if (one != 1) {
        if (one == 0x01000000) src.unsupported("big-endian binary Gmsh files are not supported");
        src.fail_at_byte(b.position() - 4, "byte-order mark " + std::to_string(one) + ", expected 1");
      }
      tok.seek(b.position());
    }
    expect_end("MeshFormat");
  }

  // 4.1 $Entities: the physical tags of the volume entities.
  void entities() {
    if (!v4) {  // not a 2.2 section: skip it
      skip("Entities");
      return;
    }
    if (binary) return entities_binary();
    int64_t count[4];
    for (auto& c : count) c = tok.integer("an entity count", 0, INT32_MAX);
    for (int dim = 0; dim < 4; ++dim)
      for (int64_t e = 0; e < count[dim]; ++e) {
        const int64_t tag = tok.integer("an entity tag", INT32_MIN, INT32_MAX);
        for (int k = 0; k < (dim == 0 ? 3 : 6); ++k) tok.real("an entity bounding box coordinate");
        const int64_t np = tok.integer("a number of physical tags", 0, INT32_MAX);
        for (int64_t p = 0; p < np; ++p) {
          const int64_t phys = tok.integer("a physical tag", INT32_MIN, INT32_MAX);
          if (dim == 3 && p == 0) volume_physical[tag] = phys;
        }
        if (dim > 0) {
          const int64_t nb = tok.integer("a number of bounding entities", 0, INT32_MAX);
          for (int64_t b = 0; b < nb; ++b) tok.integer("a bounding entity tag", INT32_MIN, INT32_MAX);
        }
      }
    expect_end("Entities");
  }

  void entities_binary() {
    BinaryCursor b(src, tok.end_of_line(), src.size());
    uint64_t count[4];
    for (auto& c : count) c = b.count("an entity count", INT32_MAX);
    for (int dim = 0; dim < 4; ++dim)
      for (uint64_t e = 0; e < count[dim]; ++e) {
        const auto tag = b.get<int32_t>("an entity tag");
        b.need(8 * (dim == 0 ? 3 : 6), "an entity bounding box");
        for (int k = 0; k < (dim == 0 ? 3 : 6); ++k) b.get<double>("an entity bounding box");
        const uint64_t np = b.count("a number of physical tags", b.left() / 4);
        for (uint64_t p = 0; p < np; ++p) {
          const auto phys = b.get<int32_t>("a physical tag");
          if (dim == 3 && p == 0) volume_physical[tag] = phys;
        }
        if (dim > 0) {
          const uint64_t nb = b.count("a number of bounding entities", b.left() / 4);
          b.need(4 * nb, "the bounding entity tags");
          for (uint64_t k = 0; k < nb; ++k) b.get<int32_t>("a bounding entity tag");
        }
      }
    tok.seek(b.position());
    expect_end("Entities");
  }

  void add_node(int64_t tag, std::size_t offset, const Eigen::Vector3d& x) {
    if (vertices.size() >= static_cast<std::size_t>(INT32_MAX)) fail_at(offset, "more than 2^31-1 nodes");
    node_tags.add(tag, offset);
    vertices.push_back(x);
  }
  void check_finite(const Eigen::Vector3d& x, std::size_t offset) const {
    if (!x.allFinite()) fail_at(offset, "a node coordinate is not a finite number");
  }

  void nodes() {
    if (binary) return v4 ? nodes4_binary() : nodes2_binary();
    if (!v4) {
      const int64_t n = tok.integer("the number of nodes", 0, INT32_MAX);
      vertices.reserve(bounded_reserve(static_cast<uint64_t>(n), src.size() - tok.cursor(), 8));
      for (int64_t i = 0; i < n; ++i) {
        const int64_t tag = tok.integer("a node tag", 1, kMaxTag);
        const std::size_t at = tok.offset();
        Eigen::Vector3d x;
        for (int k = 0; k < 3; ++k) x[k] = tok.real("a node coordinate");
        add_node(tag, at, x);
      }
      return expect_end("Nodes");
    }
    const int64_t blocks = tok.integer("the number of node blocks", 0, INT32_MAX);
    const int64_t total = tok.integer("the number of nodes", 0, INT32_MAX);
    tok.integer("the smallest node tag", 0, kMaxTag);
    tok.integer("the largest node tag", 0, kMaxTag);
    vertices.reserve(bounded_reserve(static_cast<uint64_t>(total), src.size() - tok.cursor(), 8));
    for (int64_t b = 0; b < blocks; ++b) {
      const int64_t dim = tok.integer("a node block's entity dimension", 0, 3);
      tok.integer("a node block's entity tag", INT32_MIN, INT32_MAX);
      const bool parametric = tok.integer("a node block's parametric flag", 0, 1) == 1;
      const int64_t n = tok.integer("a node block's size", 0, total);
      for (int64_t i = 0; i < n; ++i) node_tags.add(tok.integer("a node tag", 1, kMaxTag), tok.offset());
      for (int64_t i = 0; i < n; ++i) {
        Eigen::Vector3d x;
        for (int k = 0; k < 3; ++k) x[k] = tok.real("a node coordinate");
        for (int64_t k = 0; parametric && k < dim; ++k) tok.real("a parametric coordinate");
        if (vertices.size() >= static_cast<std::size_t>(INT32_MAX)) tok.fail("more than 2^31-1 nodes");
        vertices.push_back(x);
      }
    }
    if (static_cast<int64_t>(vertices.size()) != total)
      tok.fail("$Nodes announces " + std::to_string(total) + " nodes, its blocks hold " + std::to_string(vertices.size()));
    expect_end("Nodes");
  }

  void nodes2_binary() {
    const int64_t n = tok.integer("the number of nodes", 0, INT32_MAX);
    BinaryCursor b(src, tok.end_of_line(), src.size());
    b.need(static_cast<std::size_t>(n) * 28, "the node records (4 + 3 x 8 bytes each)");
    vertices.reserve(static_cast<std::size_t>(n));
    for (int64_t i = 0; i < n; ++i) {
      const std::size_t at = b.position();
      const auto tag = b.get<int32_t>("a node tag");
      if (tag < 1) src.fail_at_byte(at, "node tag " + std::to_string(tag) + ", expected a positive integer");
      Eigen::Vector3d x;
      for (int k = 0; k < 3; ++k) x[k] = b.get<double>("a node coordinate");
      check_finite(x, at);
      add_node(tag, at, x);
    }
    tok.seek(b.position());
    expect_end("Nodes");
  }

  void nodes4_binary() {
    BinaryCursor b(src, tok.end_of_line(), src.size());
    const uint64_t blocks = b.count("the number of node blocks", b.left() / 20);
    const uint64_t total = b.count("the number of nodes", INT32_MAX);
    b.get<uint64_t>("the smallest node tag");
    b.get<uint64_t>("the largest node tag");
    for (uint64_t k = 0; k < blocks; ++k) {
      const auto dim = b.get<int32_t>("a node block's entity dimension");
      b.get<int32_t>("a node block's entity tag");
      const auto parametric = b.get<int32_t>("a node block's parametric flag");
      if (dim < 0 || dim > 3 || parametric < 0 || parametric > 1)
        src.fail_at_byte(b.position() - 4, "node block with entity dimension " + std::to_string(dim) +
                                               " and parametric flag " + std::to_string(parametric) + ", expected 0..3 and 0/1");
      const uint64_t n = b.count("a node block's size", total);
      const std::size_t per = 8 * (3 + static_cast<std::size_t>(parametric ? dim : 0));
      b.need(static_cast<std::size_t>(n) * (8 + per), "the node block's tags and coordinates");
      std::vector<std::size_t> at(static_cast<std::size_t>(n));
      for (uint64_t i = 0; i < n; ++i) {
        at[i] = b.position();
        const auto tag = b.get<uint64_t>("a node tag");
        if (tag < 1 || tag > static_cast<uint64_t>(kMaxTag)) src.fail_at_byte(at[i], "node tag " + std::to_string(tag) + " is out of range");
        node_tags.add(static_cast<int64_t>(tag), at[i]);
      }
      for (uint64_t i = 0; i < n; ++i) {
        const std::size_t here = b.position();
        Eigen::Vector3d x;
        for (int c = 0; c < 3; ++c) x[c] = b.get<double>("a node coordinate");
        for (int c = 0; parametric && c < dim; ++c) b.get<double>("a parametric coordinate");
        check_finite(x, here);
        if (vertices.size() >= static_cast<std::size_t>(INT32_MAX)) src.fail_at_byte(here, "more than 2^31-1 nodes");
        vertices.push_back(x);
      }
    }
    if (vertices.size() != total)
      src.fail_at_byte(b.position(), "$Nodes announces " + std::to_string(total) + " nodes, its blocks hold " +
                                         std::to_string(vertices.size()));
    tok.seek(b.position());
    expect_end("Nodes");
  }

  // The cell kind of an element type: 4 or 8 nodes, 0 to skip (dimension < 3); refuses other solids.
  int cell_nodes(int64_t type, std::size_t offset) const {
    const auto g = gmsh_type(type);
    if (!g) fail_at(offset, "unknown Gmsh element type " + std::to_string(type));
    if (g->dim < 3) return 0;
    if (type == 4 || type == 5) return g->nodes;
    src.unsupported((binary ? "byte " + std::to_string(offset) : "line " + std::to_string(src.line_of(offset))) +
                    ": Gmsh element type " + std::to_string(type) +
                    " is not supported; expected 4-node tetrahedra (4) or 8-node hexahedra (5)");
  }

  uint16_t material_of(int64_t physical, std::size_t offset) const {
    if (physical == kBackgroundTag) return 0;
    return material_value(physical, "physical tag", src, offset, binary);
  }

  void add_cell(int64_t tag, std::size_t offset, int nodes, uint16_t material) {
    set_cell_kind(t, nodes, src, offset, binary);
    element_tags.add(tag, offset);
    element_offsets.push_back(offset);
    t.materials.push_back(material);
  }

  void elements2() {
    const int64_t n = tok.integer("the number of elements", 0, INT32_MAX);
    if (binary) return elements2_binary(n);
    for (int64_t i = 0; i < n; ++i) {
      const int64_t tag = tok.integer("an element tag", 1, kMaxTag);
      const std::size_t at = tok.offset();
      const int64_t type = tok.integer("an element type", 1, INT32_MAX);
      const int64_t ntags = tok.integer("a number of element tags", 0, 64);
      int64_t physical = -1;
      for (int64_t k = 0; k < ntags; ++k) {
        const int64_t v = tok.integer("an element tag value", INT32_MIN, INT32_MAX);
        if (k == 0) physical = v;
      }
      const int nodes = cell_nodes(type, at);
      const int count = nodes ? nodes : gmsh_type(type)->nodes;
      for (int k = 0; k < count; ++k) {
        const int64_t v = tok.integer("a node tag", 1, kMaxTag);
        if (nodes) element_nodes.push_back(v);
      }
      if (nodes) add_cell(tag, at, nodes, physical < 0 ? 0 : material_of(physical, at));
    }
    expect_end("Elements");
  }

  void elements2_binary(int64_t n) {
    BinaryCursor b(src, tok.end_of_line(), src.size());
    for (int64_t done = 0; done < n;) {
      const std::size_t head = b.position();
      const auto type = b.get<int32_t>("an element block's type");
      const auto count = b.get<int32_t>("an element block's size");
      const auto ntags = b.get<int32_t>("an element block's number of tags");
      if (count < 1 || count > n - done || ntags < 0 || ntags > 64)
        src.fail_at_byte(head, "element block of " + std::to_string(count) + " elements with " + std::to_string(ntags) +
                                   " tags, expected 1.." + std::to_string(n - done) + " elements and 0..64 tags");
      const int nodes = cell_nodes(type, head);
      const int width = nodes ? nodes : gmsh_type(type)->nodes;
      b.need(static_cast<std::size_t>(count) * 4 * static_cast<std::size_t>(1 + ntags + width), "the element block");
      for (int32_t e = 0; e < count; ++e) {
        const std::size_t at = b.position();
        const auto tag = b.get<int32_t>("an element tag");
        int64_t physical = -1;
        for (int32_t k = 0; k < ntags; ++k) {
          const auto v = b.get<int32_t>("an element tag value");
          if (k == 0) physical = v;
        }
        for (int k = 0; k < width; ++k) {
          const auto v = b.get<int32_t>("a node tag");
          if (nodes) element_nodes.push_back(v);
        }
        if (!nodes) continue;
        if (tag < 1) src.fail_at_byte(at, "element tag " + std::to_string(tag) + ", expected a positive integer");
        add_cell(tag, at, nodes, physical < 0 ? 0 : material_of(physical, at));
      }
      done += count;
    }
    tok.seek(b.position());
    expect_end("Elements");
  }

  uint16_t entity_material(int64_t entity, std::size_t offset) const {
    auto it = volume_physical.find(entity);
    return it == volume_physical.end() ? 0 : material_of(it->second, offset);
  }

  void elements4() {
    if (binary) return elements4_binary();
    const int64_t blocks = tok.integer("the number of element blocks", 0, INT32_MAX);
    const int64_t total = tok.integer("the number of elements", 0, kMaxTag);
    tok.integer("the smallest element tag", 0, kMaxTag);
    tok.integer("the largest element tag", 0, kMaxTag);
    int64_t seen_elements = 0;
    for (int64_t k = 0; k < blocks; ++k) {
      tok.integer("an element block's entity dimension", 0, 3);
      const int64_t entity = tok.integer("an element block's entity tag", INT32_MIN, INT32_MAX);
      const int64_t type = tok.integer("an element block's type", 1, INT32_MAX);
      const std::size_t at = tok.offset();
      const int64_t n = tok.integer("an element block's size", 0, total - seen_elements);
      const int nodes = cell_nodes(type, at);
      const int width = nodes ? nodes : gmsh_type(type)->nodes;
      const uint16_t material = nodes ? entity_material(entity, at) : 0;
      for (int64_t e = 0; e < n; ++e) {
        const int64_t tag = tok.integer("an element tag", 1, kMaxTag);
        const std::size_t here = tok.offset();
        for (int c = 0; c < width; ++c) {
          const int64_t v = tok.integer("a node tag", 1, kMaxTag);
          if (nodes) element_nodes.push_back(v);
        }
        if (nodes) add_cell(tag, here, nodes, material);
      }
      seen_elements += n;
    }
    if (seen_elements != total)
      tok.fail("$Elements announces " + std::to_string(total) + " elements, its blocks hold " + std::to_string(seen_elements));
    expect_end("Elements");
  }

  void elements4_binary() {
    BinaryCursor b(src, tok.end_of_line(), src.size());
    const uint64_t blocks = b.count("the number of element blocks", b.left() / 20);
    const uint64_t total = b.count("the number of elements", b.left() / 16);
    b.get<uint64_t>("the smallest element tag");
    b.get<uint64_t>("the largest element tag");
    uint64_t seen_elements = 0;
    for (uint64_t k = 0; k < blocks; ++k) {
      const std::size_t head = b.position();
      b.get<int32_t>("an element block's entity dimension");
      const auto entity = b.get<int32_t>("an element block's entity tag");
      const auto type = b.get<int32_t>("an element block's type");
      const uint64_t n = b.count("an element block's size", total - seen_elements);
      const int nodes = cell_nodes(type, head);
      const int width = nodes ? nodes : gmsh_type(type)->nodes;
      b.need(static_cast<std::size_t>(n) * 8 * static_cast<std::size_t>(1 + width), "the element block");
      const uint16_t material = nodes ? entity_material(entity, head) : 0;
      for (uint64_t e = 0; e < n; ++e) {
        const std::size_t at = b.position();
        const auto tag = b.get<uint64_t>("an element tag");
        for (int c = 0; c < width; ++c) {
          const auto v = b.get<uint64_t>("a node tag");
          if (nodes) element_nodes.push_back(v > static_cast<uint64_t>(kMaxTag) ? -1 : static_cast<int64_t>(v));
        }
        if (!nodes) continue;
        if (tag < 1 || tag > static_cast<uint64_t>(kMaxTag)) src.fail_at_byte(at, "element tag " + std::to_string(tag) + " is out of range");
        add_cell(static_cast<int64_t>(tag), at, nodes, material);
      }
      seen_elements += n;
    }
    if (seen_elements != total)
      src.fail_at_byte(b.position(), "$Elements announces " + std::to_string(total) + " elements, its blocks hold " +
                                         std::to_string(seen_elements));
    tok.seek(b.position());
    expect_end("Elements");
  }

  // Skips to the line after "$End<name>".
  void skip(const std::string& name) {
    const std::string end = "$End" + name;
    std::size_t p = tok.cursor();
    for (;;) {
      p = src.text().find(end, p);
      if (p == std::string_view::npos) tok.fail("section $" + name + " has no " + end);
      if (p == 0 || src.data()[p - 1] == '\n') break;
      p += end.size();
    }
    tok.seek(p);
    expect_end(name);
  }

  bool section() {
    const std::string_view w = tok.next();
    if (w.empty()) return false;
    if (w[0] != '$') tok.fail("expected a section such as $Nodes, found '" + shown(w) + "'");
    const std::string name(w.substr(1));
    if (auto it = seen.find(name); it != seen.end())
      tok.fail("a second $" + shown(name) + " section; the first is at line " + std::to_string(src.line_of(it->second)));
    seen[name] = tok.offset();
    if (seen.size() == 1 && name != "MeshFormat") tok.fail("not a Gmsh mesh: expected $MeshFormat first, found '" + shown(w) + "'");
    if (name == "MeshFormat") mesh_format();
    else if (name == "Entities") entities();
    else if (name == "Nodes") nodes();
    else if (name == "Elements") v4 ? elements4() : elements2();
    else skip(name);
    return true;
  }

  void resolve() {
    node_tags.finish(src, "node", binary);
    element_tags.finish(src, "element", binary);
    t.vertices = std::move(vertices);
    if (!node_tags.identity()) reorder_vertices(t.vertices, node_tags.rank());
    t.index.resize(element_nodes.size());
    const auto n = static_cast<std::size_t>(std::max(t.nodes, 1));
    for (std::size_t i = 0; i < element_nodes.size(); ++i) {
      const int64_t v = element_nodes[i] < 1 ? -1 : node_tags.find(element_nodes[i]);
      if (v < 0) fail_at(element_offsets[i / n], "element uses node " + std::to_string(element_nodes[i]) + ", which $Nodes does not define");
      t.index[i] = static_cast<int32_t>(v);
    }
    if (!element_tags.identity()) reorder_cells(t, element_tags.rank());
  }
};

}  // namespace

CellTable read_msh(const MeshSource& src) {
  MshReader r{src, Tokens(src, 0, src.size())};
  while (r.section()) {
  }
  if (!r.seen.count("MeshFormat")) src.fail("not a Gmsh mesh: no $MeshFormat section");
  if (!r.seen.count("Nodes")) src.fail("no $Nodes section");
  r.resolve();
  return std::move(r.t);
}

}  // namespace hewmesh::io::detail
