#include "mesh_names.h"

#include <hewmesh/error.h>

#include <fmt/format.h>

#include <cctype>
#include <set>

namespace hewmesh::io::detail {

namespace {

// An Abaqus name: letters, digits and '_', starting with a letter.
std::string abaqus_word(const std::string& s) {
  std::string w;
  for (char c : s) w += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  if (w.empty() || !std::isalpha(static_cast<unsigned char>(w[0]))) w = "T_" + w;
  return w;
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// Abaqus names are case-insensitive and at most 80 characters; a clash or an overlong name gets a suffix.
class AbaqusNames {
 public:
  std::string take(std::string w, int id) {
    if (w.size() > 72) w = w.substr(0, 64) + fmt::format("_{}", id);
    while (!used_.insert(upper(w)).second) w += fmt::format("_{}", id);
    return w;
  }

 private:
  std::set<std::string> used_;
};

int material_tag(const core::TissueTable& t, uint16_t m, const std::string& file) {
  const auto tag = t.simnibs_tag(m);
  if (!tag)
    fail(ErrorKind::InvalidInput,
         fmt::format("{}: --tags simnibs: material {} ('{}') has no SimNIBS tag; name it WM, GM, CSF, bone, scalp, eyes, "
                     "compact bone, spongy bone, blood or muscle, or give simnibs=TAG in the tissue table",
                     file, m, t.name(m)));
  return *tag;
}

std::string surface_group(const MeshNames& n, int number) {
  for (const auto& [m, tag] : n.number)
    if (tag == number - 1000) return n.name.at(m) + "_surface";
  return fmt::format("surface_{}", number);
}

}  // namespace

MeshNames mesh_names(const std::vector<uint16_t>& materials, const std::vector<std::pair<int, int>>& pairs,
                     const MeshWriteOptions& options, const std::string& file) {
  MeshNames n;
  n.named = options.named();
  n.simnibs = options.tags == MeshTags::SimNIBS;
  n.msh = options.msh;
  const core::TissueTable table = options.tissues.empty() && n.simnibs ? core::simnibs_tissue_table() : options.tissues;
  AbaqusNames abaqus;
  for (uint16_t m : materials) {
    n.number[m] = n.simnibs ? material_tag(table, m, file) : m;
    n.name[m] = table.name(m);
  }
  for (uint16_t m : materials) abaqus.take(fmt::format("MAT_{}", n.number[m]), m);
  for (uint16_t m : materials) n.abaqus[m] = abaqus.take(abaqus_word(n.name[m]), m);
  if (!n.named) return n;
  int entity = 0;
  for (const auto& [a, b] : pairs) {
    InterfaceName f;
    f.a = a;
    f.b = b;
    const auto ua = static_cast<uint16_t>(a);
    const std::string nb = b == kOutside ? std::string("outside") : n.name[static_cast<uint16_t>(b)];
    f.name = n.name[ua] + "|" + nb;
    f.entity = ++entity;
    if (n.simnibs) {
      const std::optional<int> tb = b == kOutside ? std::nullopt : std::optional<int>(n.number[static_cast<uint16_t>(b)]);
      f.number = core::simnibs_surface_tag(n.number[ua], tb);
      f.group = surface_group(n, f.number);
    } else {
      f.number = entity;
      f.group = f.name;
    }
    f.abaqus = abaqus.take(abaqus_word(n.name[ua]) + "_TO_" + (b == kOutside ? std::string("OUTSIDE") : abaqus_word(nb)), entity);
    n.interfaces.push_back(std::move(f));
  }
  return n;
}

}  // namespace hewmesh::io::detail
