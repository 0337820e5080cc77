// Abaqus input (.inp) reader: keyword lines (`*NODE`, `*ELEMENT, TYPE=..., ELSET=...`, `*ELSET,
// ELSET=... [, GENERATE]`; keywords and parameters case-insensitive), comma-separated data lines (an
// element's line may continue on the next when it ends with a comma), `**` comments. Solid elements
// C3D4* / DC3D4* are tetrahedra, C3D8* / DC3D8* hexahedra; other solids (C3D10, C3D6, ...) are refused;
// non-solid elements (shells, beams, rigid surfaces) are skipped. A cell's material comes from an element
// set named MAT_<m> or MATERIAL_<m> (the ELSET of its *ELEMENT line, or an *ELSET list), else 0. Nodes may
// be defined before or after the elements that use them; vertices and cells are returned in number order.
#include <algorithm>
#include <cctype>
#include <map>

#include "mesh_source.h"
#include "text_header.h"

namespace hewmesh::io::detail {

namespace {

struct Line {
  std::size_t offset = 0;
  std::string_view text;
};

// Comma-separated fields of a line, trimmed.
std::vector<std::string_view> fields(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t c = s.find(',', start);
    out.push_back(trim(s.substr(start, c == std::string_view::npos ? std::string_view::npos : c - start)));
    if (c == std::string_view::npos) break;
    start = c + 1;
  }
  return out;
}

struct Keyword {
  std::string name;                          // upper case, e.g. "ELEMENT", "END PART"
  std::map<std::string, std::string> params;  // upper-case key -> value as written
  const std::string* get(const char* key) const {
    auto it = params.find(key);
    return it == params.end() ? nullptr : &it->second;
  }
};

std::string upper(std::string_view s) {
  std::string r(s);
  for (char& c : r) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return r;
}

Keyword keyword(std::string_view text) {
  const auto f = fields(text.substr(1));
  Keyword k;
  k.name = upper(f[0]);
  for (std::size_t i = 1; i < f.size(); ++i) {
    if (f[i].empty()) continue;
    const std::size_t eq = f[i].find('=');
    k.params[upper(trim(f[i].substr(0, eq)))] = eq == std::string_view::npos ? "" : std::string(trim(f[i].substr(eq + 1)));
  }
  return k;
}

// MAT_<m> / MATERIAL_<m> -> m (fails for m > 65535); -1 for any other set name.
int64_t material_of_set(const std::string& name, const MeshSource& src, std::size_t offset) {
  const std::string u = upper(name);
  for (const char* prefix : {"MAT_", "MATERIAL_"}) {
    const std::string_view p(prefix);
    if (u.size() <= p.size() || u.compare(0, p.size(), p) != 0) continue;
    const std::string digits = u.substr(p.size());
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) return -1;
    int64_t m = 0;
    if (digits.size() > 6 || !parse_integer(digits, m))
      src.fail_at_line(offset, "element set " + name + " names a material above 65535");
    return material_value(m, "element set " + name + ": material", src, offset, false);
  }
  return -1;
}

struct ElementSet {
  int64_t material;
  bool generate;
  std::vector<std::pair<int64_t, std::size_t>> ids;  // element number, offset of its line
};

struct AbaqusReader {
  const MeshSource& src;
  std::size_t pos = 0;
  std::vector<Eigen::Vector3d> vertices;
  TagIndex node_tags, element_tags;
  std::vector<int64_t> element_nodes;          // node numbers, nodes per element
  std::vector<std::size_t> element_offsets;    // line of each element
  std::vector<int64_t> element_material;       // from its *ELEMENT line's ELSET, else -1
  std::vector<ElementSet> sets;
  CellTable t;

  // The next non-empty, non-comment line; false at the end of the file.
  bool next(Line& l) {
    while (pos < src.size()) {
      const std::size_t nl = src.text().find('\n', pos);
      const std::size_t end = nl == std::string_view::npos ? src.size() : nl;
      l.offset = pos;
      l.text = trim(src.text().substr(pos, end - pos));
      pos = end + (nl == std::string_view::npos ? 0 : 1);
      if (!l.text.empty() && l.text.substr(0, 2) != "**") return true;
    }
    return false;
  }
  // Data lines up to the next keyword line (left unread).
  bool data(Line& l) {
    const std::size_t keep = pos;
    if (!next(l)) return false;
    if (l.text[0] == '*') {
      pos = keep;
      return false;
    }
    return true;
  }
  int64_t number(std::string_view f, const Line& l, const std::string& what, int64_t lo, int64_t hi) {
    int64_t v = 0;
    if (!parse_integer(f, v)) src.fail_at_line(l.offset, "expected " + what + " (an integer), found '" + shown(f) + "'");
    if (v < lo || v > hi)
      src.fail_at_line(l.offset, what + " " + std::to_string(v) + " is out of range, expected " + std::to_string(lo) +
                                     ".." + std::to_string(hi));
    return v;
  }

  void nodes(const Keyword& k) {
    if (const std::string* s = k.get("SYSTEM"); s && upper(*s) != "R")
      src.unsupported("*NODE, SYSTEM=" + *s + " is not supported; expected rectangular coordinates");
    Line l;
    while (data(l)) {
      const auto f = fields(l.text);
      if (f.size() != 4 && !(f.size() == 5 && f[4].empty()))
        src.fail_at_line(l.offset, "expected a node line 'number, x, y, z', found '" + shown(l.text) + "'");
      node_tags.add(number(f[0], l, "node number", 1, INT64_MAX), l.offset);
      Eigen::Vector3d x;
      for (int c = 0; c < 3; ++c)
        if (!parse_real(f[static_cast<std::size_t>(c) + 1], x[c]))
          src.fail_at_line(l.offset, "expected a coordinate (a finite number), found '" + shown(f[static_cast<std::size_t>(c) + 1]) + "'");
      if (vertices.size() >= static_cast<std::size_t>(INT32_MAX)) src.fail_at_line(l.offset, "more than 2^31-1 nodes");
      vertices.push_back(x);
    }
  }

  // Nodes per element of TYPE: 4 or 8 for solids we read, 0 for elements that are skipped.
  int element_nodes_of(const Keyword& k, std::size_t offset) {
    const std::string* type = k.get("TYPE");
    if (!type) src.fail_at_line(offset, "*ELEMENT without TYPE=");
    const std::string u = upper(*type);
    const std::size_t p = u.rfind("C3D", 0) == 0 ? 3 : u.rfind("DC3D", 0) == 0 ? 4 : 0;
    if (p == 0) return 0;
    std::size_t e = p;
    while (e < u.size() && u[e] >= '0' && u[e] <= '9') ++e;
    const std::string n = u.substr(p, e - p);
    if (n == "4") return 4;
    if (n == "8") return 8;
    src.unsupported("line " + std::to_string(src.line_of(offset)) + ": element type " + *type +
                    " is not supported; expected C3D4 (tetrahedra) or C3D8 (hexahedra)");
  }

  void elements(const Keyword& k, std::size_t offset) {
    const int nodes = element_nodes_of(k, offset);
    Line l;
    if (nodes == 0) {
      while (data(l)) {
      }
      return;
    }
    set_cell_kind(t, nodes, src, offset, false);
    int64_t material = -1;
    if (const std::string* set = k.get("ELSET")) material = material_of_set(*set, src, offset);
    while (data(l)) {
      auto f = fields(l.text);
      const std::size_t start = l.offset;
      while (f.back().empty() && f.size() <= static_cast<std::size_t>(nodes) + 1) {  // continued on the next line
        f.pop_back();
        Line more;
        if (!data(more)) src.fail_at_line(start, "truncated element line: expected " + std::to_string(nodes + 1) + " numbers");
        const auto g = fields(more.text);
        f.insert(f.end(), g.begin(), g.end());
      }
      if (f.size() == static_cast<std::size_t>(nodes) + 2 && f.back().empty()) f.pop_back();
      if (f.size() != static_cast<std::size_t>(nodes) + 1)
        src.fail_at_line(start, "expected an element number and " + std::to_string(nodes) + " node numbers, found " +
                                    std::to_string(f.size()) + " fields");
      element_tags.add(number(f[0], l, "element number", 1, INT64_MAX), start);
      for (int c = 1; c <= nodes; ++c) element_nodes.push_back(number(f[static_cast<std::size_t>(c)], l, "node number", 1, INT64_MAX));
      element_offsets.push_back(start);
      element_material.push_back(material);
    }
  }

  void element_set(const Keyword& k, std::size_t offset) {
    const std::string* name = k.get("ELSET");
    if (!name) src.fail_at_line(offset, "*ELSET without ELSET=");
    ElementSet s{material_of_set(*name, src, offset), k.get("GENERATE") != nullptr, {}};
    Line l;
    while (data(l)) {
      if (s.material < 0) continue;  // not a material set
      for (std::string_view f : fields(l.text)) {
        if (f.empty()) continue;
        s.ids.push_back({number(f, l, "element number in *ELSET " + *name, s.generate ? 0 : 1, INT64_MAX), l.offset});
      }
    }
    if (s.generate && s.ids.size() % 3 != 0)
      src.fail_at_line(offset, "*ELSET " + *name + ", GENERATE: expected 'first, last, step' lines");
    if (s.material >= 0) sets.push_back(std::move(s));
  }

  void parse() {
    Line l;
    bool any_node = false;
    while (next(l)) {
      if (l.text[0] != '*') {
        continue;  // data of a keyword we skip (or of *HEADING)
      }
      const Keyword k = keyword(l.text);
      if (k.name == "NODE") {
        any_node = true;
        if (k.get("INPUT")) src.unsupported("*NODE, INPUT= (nodes in another file) is not supported");
        nodes(k);
      } else if (k.name == "ELEMENT") {
        if (k.get("INPUT")) src.unsupported("*ELEMENT, INPUT= (elements in another file) is not supported");
        elements(k, l.offset);
      } else if (k.name == "ELSET") {
        element_set(k, l.offset);
      } else if (k.name == "INCLUDE") {
        src.unsupported("*INCLUDE is not supported; expected one self-contained input file");
      }
    }
    if (!any_node) src.fail("not an Abaqus input file: no *NODE section");
  }

  void resolve_cells() {
    node_tags.finish(src, "node", false);
    element_tags.finish(src, "element", false);
    const auto n = static_cast<std::size_t>(t.nodes);
    t.vertices = std::move(vertices);
    if (!node_tags.identity()) reorder_vertices(t.vertices, node_tags.rank());
    t.index.resize(element_nodes.size());
    for (std::size_t i = 0; i < element_nodes.size(); ++i) {
      const int64_t v = node_tags.find(element_nodes[i]);
      if (v < 0)
        src.fail_at_line(element_offsets[i / n], "element uses node " + std::to_string(element_nodes[i]) +
                                                     ", which no *NODE line defines");
      t.index[i] = static_cast<int32_t>(v);
    }
  }

  void resolve_materials() {
    const std::size_t cells = element_offsets.size();
    std::vector<int64_t> m = element_material;
    for (const ElementSet& s : sets) {
      auto assign = [&](int64_t id, std::size_t offset) {
        const int64_t c = element_tags.find(id);
        if (c < 0) src.fail_at_line(offset, "element set lists element " + std::to_string(id) + ", which no *ELEMENT line defines");
        int64_t& slot = m[static_cast<std::size_t>(c)];
        if (slot >= 0 && slot != s.material)
          src.fail_at_line(offset, "element " + std::to_string(id) + " is in the sets of materials " + std::to_string(slot) +
                                       " and " + std::to_string(s.material));
        slot = s.material;
      };
      if (!s.generate) {
        for (const auto& [id, offset] : s.ids) assign(id, offset);
        continue;
      }
      for (std::size_t g = 0; g < s.ids.size(); g += 3) {
        const auto [first, at] = s.ids[g];
        const int64_t last = s.ids[g + 1].first, step = s.ids[g + 2].first;
        if (step < 1 || last < first) src.fail_at_line(at, "*ELSET, GENERATE expects 'first, last, step' with first <= last, step >= 1");
        for (int64_t id = first;; id += step) {  // stops at the first id that is not an element
          assign(id, at);
          if (last - id < step) break;
        }
      }
    }
    t.materials.resize(cells);
    for (std::size_t c = 0; c < cells; ++c) t.materials[c] = static_cast<uint16_t>(std::max<int64_t>(m[c], 0));
    if (!element_tags.identity()) reorder_cells(t, element_tags.rank());
  }
};

}  // namespace

CellTable read_abaqus(const MeshSource& src) {
  AbaqusReader r{src};
  r.parse();
  r.resolve_cells();
  r.resolve_materials();
  return std::move(r.t);
}

}  // namespace hewmesh::io::detail
