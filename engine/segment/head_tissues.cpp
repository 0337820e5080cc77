#include <hewmesh/segment/head_tissues.h>

#include <array>
#include <cctype>

namespace hewmesh::segment {

namespace {

constexpr std::array<const char*, kHeadTissueCount> kNames{"background", "scalp", "skull", "CSF", "GM", "WM", "eyes", "air"};

bool same_name(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  return true;
}

}  // namespace

const char* head_tissue_name(uint16_t label) noexcept {
  return label < kHeadTissueCount ? kNames[label] : nullptr;
}

std::optional<uint16_t> parse_head_tissue(std::string_view name) noexcept {
  for (uint16_t l = 0; l < kHeadTissueCount; ++l)
    if (same_name(name, kNames[l])) return l;
  return std::nullopt;
}

std::vector<core::MaterialPair> head_forbidden_contacts(bool allow_openings) {
  std::vector<core::MaterialPair> out;
  for (uint32_t brain : {kHeadGm, kHeadWm})
    for (uint32_t other : {kHeadBackground, kHeadScalp, kHeadSkull, kHeadEyes, kHeadAir}) out.push_back({brain, other});
  if (!allow_openings)
    for (uint32_t other : {kHeadBackground, kHeadScalp, kHeadEyes, kHeadAir}) out.push_back({kHeadCsf, other});
  return out;
}

}  // namespace hewmesh::segment
