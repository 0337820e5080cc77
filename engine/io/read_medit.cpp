// Medit (INRIA .mesh) ASCII reader: keywords (case-insensitive) each followed by a count and that many
// entries; Vertices (x y z ref) must come before the cells, Tetrahedra (4 vertices + ref) or Hexahedra
// (8 vertices + ref) give the cells with ref = material, a fixed list of other sections is skipped, End
// stops. Each section may appear once; vertex indices are 1-based.
#include <map>

#include "mesh_source.h"
#include "text_header.h"

namespace hewmesh::io::detail {

namespace {

// Values per entry of the sections that are skipped (reference included).
const std::map<std::string, int>& skipped_sections() {
  static const std::map<std::string, int> k{
      {"edges", 3},          {"triangles", 4},         {"quadrilaterals", 5},
      {"corners", 1},        {"requiredvertices", 1},  {"ridges", 1},
      {"requirededges", 1},  {"requiredtriangles", 1}, {"requiredquadrilaterals", 1},
      {"normals", 3},        {"tangents", 3},          {"normalatvertices", 2},
      {"tangentatvertices", 2}, {"normalattrianglevertices", 3}, {"normalatquadrilateralvertices", 3},
      {"tangentatedgevertices", 3}};
  return k;
}

struct MeditReader {
  const MeshSource& src;
  Tokens tok;
  CellTable t;
  std::map<std::string, std::size_t> seen;  // section -> offset of its keyword

  // The count after a section keyword, bounded by the bytes left for `values` numbers per entry.
  uint64_t count(const std::string& section, int values) {
    const auto n = static_cast<uint64_t>(tok.integer(section + " count", 0, INT32_MAX));
    const uint64_t min_bytes = 2 * static_cast<uint64_t>(values) - 1;
    const uint64_t left = src.size() - tok.cursor();
    if (n > 0 && (n - 1) * (min_bytes + 1) + min_bytes > left)
      tok.fail(section + " count " + std::to_string(n) + " needs at least " + std::to_string(n * (min_bytes + 1)) +
               " more bytes, the file has " + std::to_string(left));
    return n;
  }

  void vertices() {
    const uint64_t n = count("Vertices", 4);
    t.vertices.resize(static_cast<std::size_t>(n));
    for (uint64_t i = 0; i < n; ++i) {
      const std::string what = "vertex " + std::to_string(i + 1);
      auto& v = t.vertices[static_cast<std::size_t>(i)];
      for (int k = 0; k < 3; ++k) v[k] = tok.real(what + " coordinate");
      tok.integer(what + " reference", INT64_MIN, INT64_MAX);
    }
  }

  void cells(const std::string& section, int nodes) {
    if (!seen.count("vertices")) tok.fail(section + " before Vertices; expected the vertices first");
    set_cell_kind(t, nodes, src, tok.offset(), false);
    const uint64_t n = count(section, nodes + 1);
    const std::string noun = nodes == 4 ? "tetrahedron " : "hexahedron ";
    const auto nv = static_cast<int64_t>(t.vertices.size());
    t.index.reserve(static_cast<std::size_t>(n) * static_cast<std::size_t>(nodes));
    t.materials.reserve(static_cast<std::size_t>(n));
    for (uint64_t c = 0; c < n; ++c) {
      const std::string what = noun + std::to_string(c + 1);
      for (int k = 0; k < nodes; ++k) t.index.push_back(static_cast<int32_t>(tok.integer(what + " vertex", 1, nv) - 1));
      const int64_t ref = tok.integer(what + " reference", INT64_MIN, INT64_MAX);
      t.materials.push_back(material_value(ref, what + " reference", src, tok.offset(), false));
    }
  }

  void skip(const std::string& section, int values) {
    const uint64_t n = count(section, values);
    for (uint64_t i = 0; i < n * static_cast<uint64_t>(values); ++i) tok.real(section + " entry");
  }

  // One keyword and its section; false at End or the end of the file.
  bool section() {
    const std::string_view w = tok.next();
    if (w.empty()) return false;
    const std::string key = to_lower(w);
    if (key == "end") return false;
    const std::size_t at = tok.offset();
    if (auto it = seen.find(key); it != seen.end())
      tok.fail("a second " + std::string(w) + " section; the first is at line " + std::to_string(src.line_of(it->second)));
    seen[key] = at;
    if (key == "meshversionformatted") {
      tok.integer("MeshVersionFormatted", 1, 4);
    } else if (key == "dimension") {
      const int64_t d = tok.integer("Dimension", 2, 3);
      if (d != 3) tok.fail("Dimension 2; expected a 3D mesh (Dimension 3)");
    } else if (key == "vertices") {
      vertices();
    } else if (key == "tetrahedra" || key == "hexahedra") {
      cells(std::string(w), key == "tetrahedra" ? 4 : 8);
    } else if (key == "prisms" || key == "pyramids") {
      src.unsupported("line " + std::to_string(src.line_of(at)) + ": " + std::string(w) +
                      " are not supported; expected Tetrahedra or Hexahedra");
    } else if (auto s = skipped_sections().find(key); s != skipped_sections().end()) {
      skip(std::string(w), s->second);
    } else {
      tok.fail("unknown Medit section '" + shown(w) + "'");
    }
    return true;
  }
};

}  // namespace

CellTable read_medit(const MeshSource& src) {
  MeditReader r{src, Tokens(src, 0, src.size(), true), {}, {}};
  while (r.section()) {
  }
  if (!r.seen.count("meshversionformatted") && !r.seen.count("vertices"))
    src.fail("not a Medit mesh: no MeshVersionFormatted and no Vertices section");
  return std::move(r.t);
}

}  // namespace hewmesh::io::detail
