// The tissues of a head model (segment_head, head_model.h) and the contacts between them that a field
// solver's model must not have. Label values, outside in:
//   0 background (air outside the head)   1 scalp (skin, fat, muscle: the soft tissue outside the skull)
//   2 skull                               3 CSF
//   4 GM (grey matter)                    5 WM (white matter)
//   6 eyes (the eyeballs)                 7 air (cavities inside the head: sinuses, airways)
// Forbidden face contacts:
//   GM and WM with anything but GM, WM and CSF: the brain lies in its CSF;
//   CSF with background, scalp, eyes and air: the skull closes around the CSF (dropped with openings
//   allowed: the foramina and orbits of a model that keeps them open).
#pragma once
#include <hewmesh/core/material_contacts.h>

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

namespace hewmesh::segment {

enum HeadTissue : uint16_t {
  kHeadBackground = 0,
  kHeadScalp = 1,
  kHeadSkull = 2,
  kHeadCsf = 3,
  kHeadGm = 4,
  kHeadWm = 5,
  kHeadEyes = 6,
  kHeadAir = 7,
};
inline constexpr int kHeadTissueCount = 8;

// "background", "scalp", "skull", "CSF", "GM", "WM", "eyes", "air"; nullptr past kHeadAir.
const char* head_tissue_name(uint16_t label) noexcept;
// The label of a tissue name, case-insensitive ("csf", "Skull"); nullopt for an unknown name.
std::optional<uint16_t> parse_head_tissue(std::string_view name) noexcept;

// The forbidden pairs listed above (allow_openings: without the CSF pairs).
std::vector<core::MaterialPair> head_forbidden_contacts(bool allow_openings = false);

}  // namespace hewmesh::segment
