#include <hewmesh/error.h>
#include <hewmesh/mesh/tissue_sizes.h>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <string>

namespace hewmesh::mesh {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

bool same_ignoring_case(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

// The material a NAME stands for: a tissue of the table (exact name, else the one equal ignoring case)
// or a label number.
uint16_t material_of(std::string_view name, const core::TissueTable& names, std::string_view spec) {
  if (const core::Tissue* t = names.find_name(name)) return t->label;
  const core::Tissue* found = nullptr;
  for (const auto& t : names.tissues)
    if (same_ignoring_case(t.name, name)) {
      if (found) fail(ErrorKind::InvalidInput, fmt::format("--size {}: '{}' matches tissues '{}' and '{}'; give the exact name", spec, name, found->name, t.name));
      found = &t;
    }
  if (found) return found->label;
  unsigned v = 0;
  const auto [end, ec] = std::from_chars(name.data(), name.data() + name.size(), v);
  if (ec == std::errc() && end == name.data() + name.size() && !name.empty() && v <= 0xffff) return static_cast<uint16_t>(v);
  std::string known;
  for (const auto& t : names.tissues) known += (known.empty() ? "" : ", ") + t.name;
  fail(ErrorKind::InvalidInput, fmt::format("--size {}: unknown tissue '{}'; expected {}a label number 0..65535 or default", spec, name,
                                            known.empty() ? "" : "one of " + known + ", "));
}

double size_of(std::string_view value, std::string_view item, std::string_view spec) {
  const std::string v(value);
  std::size_t used = 0;
  double mm = 0;
  try {
    mm = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (v.empty() || used != v.size() || !std::isfinite(mm) || mm <= 0)
    fail(ErrorKind::InvalidInput, fmt::format("--size {}: '{}': the size must be a positive length in mm, got '{}'", spec, item, v));
  return mm;
}

}  // namespace

TissueSizes parse_tissue_sizes(std::string_view spec, const core::TissueTable& names) {
  if (trim(spec).empty()) fail(ErrorKind::InvalidInput, "--size: expected NAME=MM,... (sizes in mm), got an empty list");
  TissueSizes out;
  bool have_default = false;
  for (std::size_t pos = 0; pos <= spec.size();) {
    const std::size_t comma = std::min(spec.find(',', pos), spec.size());
    const std::string_view item = trim(spec.substr(pos, comma - pos));
    pos = comma + 1;
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos)
      fail(ErrorKind::InvalidInput, fmt::format("--size {}: expected NAME=MM, got '{}'", spec, item));
    const std::string_view name = trim(item.substr(0, eq));
    const double mm = size_of(trim(item.substr(eq + 1)), item, spec);
    if (same_ignoring_case(name, "default") && !names.find_name(name)) {
      if (have_default) fail(ErrorKind::InvalidInput, fmt::format("--size {}: default is given twice", spec));
      have_default = true;
      out.default_size = mm;
      continue;
    }
    const uint16_t m = material_of(name, names, spec);
    for (const auto& t : out.sizes)
      if (t.material == m) fail(ErrorKind::InvalidInput, fmt::format("--size {}: '{}' is material {}, which already has a size", spec, name, m));
    out.sizes.push_back({m, mm});
  }
  std::sort(out.sizes.begin(), out.sizes.end(), [](const TissueSize& a, const TissueSize& b) { return a.material < b.material; });
  return out;
}

}  // namespace hewmesh::mesh
