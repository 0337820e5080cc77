#include <hewmesh/core/tissue_table.h>
#include <hewmesh/error.h>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <map>

namespace hewmesh::core {

namespace {

// "Eye-Balls" -> "eyeballs": lower case without spaces, '-' and '_'.
std::string squeezed(std::string_view name) {
  std::string s;
  for (char c : name)
    if (c != ' ' && c != '-' && c != '_') s += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string where(const TissueTable& t, const Tissue& x) {
  const std::string src = t.source.empty() ? std::string("tissue table") : t.source;
  return x.line > 0 ? fmt::format("{}: line {}", src, x.line) : src;
}

[[noreturn]] void refuse(const TissueTable& t, const Tissue& x, const std::string& what) {
  fail(ErrorKind::InvalidInput, where(t, x) + ": " + what);
}

void check_name(const TissueTable& t, const Tissue& x) {
  if (x.name.empty()) refuse(t, x, fmt::format("tissue {} has an empty name", x.label));
  for (char c : x.name)
    if (c == '"' || static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      refuse(t, x, fmt::format("tissue name '{}' holds a quote or a control character", x.name));
}

}  // namespace

const Tissue* TissueTable::find(uint16_t label) const {
  const auto it = std::lower_bound(tissues.begin(), tissues.end(), label,
                                   [](const Tissue& x, uint16_t l) { return x.label < l; });
  return it != tissues.end() && it->label == label ? &*it : nullptr;
}

const Tissue* TissueTable::find_name(std::string_view name) const {
  for (const Tissue& x : tissues)
    if (x.name == name) return &x;
  return nullptr;
}

std::string TissueTable::name(uint16_t label) const {
  const Tissue* x = find(label);
  if (x) return x->name;
  return label == 0 ? std::string("background") : fmt::format("material_{}", label);
}

std::optional<int> TissueTable::simnibs_tag(uint16_t label) const {
  const Tissue* x = find(label);
  if (!x) return std::nullopt;
  return x->simnibs ? x->simnibs : simnibs_tag_for_name(x->name);
}

void finish_tissue_table(TissueTable& t) {
  std::stable_sort(t.tissues.begin(), t.tissues.end(), [](const Tissue& a, const Tissue& b) { return a.label < b.label; });
  std::map<std::string, const Tissue*> names;
  std::map<uint16_t, const Tissue*> claimed;
  std::map<int, const Tissue*> tags;
  for (std::size_t i = 0; i < t.tissues.size(); ++i) {
    Tissue& x = t.tissues[i];
    if (i > 0 && t.tissues[i - 1].label == x.label)
      refuse(t, x, fmt::format("label {} is defined twice (also at {})", x.label, where(t, t.tissues[i - 1])));
    check_name(t, x);
    if (auto [it, fresh] = names.emplace(x.name, &x); !fresh)
      refuse(t, x, fmt::format("the name '{}' is used twice (also at {})", x.name, where(t, *it->second)));
    if (x.sources.empty()) refuse(t, x, fmt::format("tissue '{}' takes no input label", x.name));
    std::sort(x.sources.begin(), x.sources.end());
    x.sources.erase(std::unique(x.sources.begin(), x.sources.end()), x.sources.end());
    for (uint16_t s : x.sources)
      if (auto [it, fresh] = claimed.emplace(s, &x); !fresh)
        refuse(t, x, fmt::format("input label {} is merged into both '{}' ({}) and '{}'", s, it->second->name,
                                 where(t, *it->second), x.name));
    if (x.simnibs) {
      if (*x.simnibs < 1 || *x.simnibs > 999) refuse(t, x, fmt::format("SimNIBS tag {} is outside 1..999", *x.simnibs));
      if (auto [it, fresh] = tags.emplace(*x.simnibs, &x); !fresh)
        refuse(t, x, fmt::format("SimNIBS tag {} is given to both '{}' and '{}'", *x.simnibs, it->second->name, x.name));
    }
  }
}

std::optional<int> simnibs_tag_for_name(std::string_view name) {
  static const std::map<std::string, int> k{
      {"wm", 1},          {"whitematter", 1},     {"cerebralwhitematter", 1}, {"gm", 2},
      {"greymatter", 2},  {"graymatter", 2},      {"cortex", 2},              {"csf", 3},
      {"cerebrospinalfluid", 3}, {"bone", 4},     {"skull", 4},               {"scalp", 5},
      {"skin", 5},        {"eye", 6},             {"eyes", 6},                {"eyeballs", 6},
      {"compactbone", 7}, {"corticalbone", 7},    {"spongybone", 8},          {"cancellousbone", 8},
      {"blood", 9},       {"vessels", 9},         {"muscle", 10}};
  const auto it = k.find(squeezed(name));
  return it == k.end() ? std::nullopt : std::optional<int>(it->second);
}

int simnibs_surface_tag(int a, std::optional<int> b) {
  if (!b) return 1000 + a;
  static constexpr std::array<int, 10> hierarchy{1, 2, 9, 3, 4, 8, 7, 6, 10, 5};
  auto rank = [](int tag) {
    const auto it = std::find(hierarchy.begin(), hierarchy.end(), tag);
    return it != hierarchy.end() ? static_cast<int>(it - hierarchy.begin()) : 10 + tag;
  };
  return 1000 + (rank(a) <= rank(*b) ? a : *b);
}

TissueTable simnibs_tissue_table() {
  static const char* const names[] = {"WM",           "GM",          "CSF",   "Bone",  "Scalp",
                                      "Eye_balls",    "Compact_bone", "Spongy_bone", "Blood", "Muscle"};
  TissueTable t;
  t.source = "SimNIBS tissue tags";
  for (int tag = 1; tag <= 10; ++tag) {
    Tissue x;
    x.label = static_cast<uint16_t>(tag);
    x.name = names[tag - 1];
    x.simnibs = tag;
    x.sources = {x.label};
    t.tissues.push_back(std::move(x));
  }
  return t;
}

}  // namespace hewmesh::core
