// TissueTable: what the labels of a label volume and the materials of a mesh mean. Each tissue has the
// label it carries in the relabelled volume and the mesh (0 is background, meshed only on request), a
// name, optionally a colour and a SimNIBS tag, and the input label values merged into it (sources):
// a label volume made by another tool (FreeSurfer's aseg, SynthSeg, charm, ITK-SNAP) is relabelled by
// relabel_tissues (relabel_tissues.h) before meshing, and the mesh writers (io/mesh_io.h) name each
// volume and each interface after the table. The readers of table files are in io/tissue_table_io.h.
//
// SimNIBS numbering (simnibs/utils/mesh_element_properties.py, ElementTags): 1 WM, 2 GM, 3 CSF, 4 Bone
// (one skull compartment, SimNIBS's average bone conductivity), 5 Scalp, 6 Eye_balls, 7 Compact_bone,
// 8 Spongy_bone, 9 Blood, 10 Muscle; a surface between tissues is 1000 + the tag of the one first in
// SimNIBS's surface hierarchy (1, 2, 9, 3, 4, 8, 7, 6, 10, 5), a surface on the mesh boundary 1000 +
// the tag of its tissue.
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hewmesh::core {

struct Tissue {
  uint16_t label = 0;     // in the relabelled volume and the mesh; 0 is background
  std::string name;       // non-empty, unique in the table, no '"' and no control characters
  std::optional<std::array<uint8_t, 3>> colour;  // RGB
  std::optional<int> simnibs;  // SimNIBS tag (1..999); unset: from the name (simnibs_tag_for_name)
  std::vector<uint16_t> sources;  // input labels that become this tissue, ascending, non-empty
  int line = 0;           // where the tissue is defined in its file (1-based; 0: not from a file)
};

struct TissueTable {
  std::vector<Tissue> tissues;  // ascending label, labels unique
  std::string source;           // the file it was read from ("" when built in code), for messages

  bool empty() const { return tissues.empty(); }
  const Tissue* find(uint16_t label) const;        // null when absent
  const Tissue* find_name(std::string_view name) const;  // exact name; null when absent
  // The tissue's name, or when the table has no such tissue "background" for 0, else "material_<label>".
  std::string name(uint16_t label) const;
  // The SimNIBS tag of a tissue: its own, else simnibs_tag_for_name of its name; unset when neither.
  std::optional<int> simnibs_tag(uint16_t label) const;
};

// Sorts by label and checks the invariants above: labels and names unique, names valid, sources
// non-empty and claimed by one tissue each, SimNIBS tags in 1..999 and unique. Throws
// Error(InvalidInput) "<source>: line N: ..." (or "<source>: ..." for tissues without a line).
void finish_tissue_table(TissueTable& table);

// The SimNIBS tag of a tissue name, matched ignoring case, spaces, '-' and '_': wm, white matter,
// cerebral white matter -> 1; gm, grey/gray matter, cortex -> 2; csf, cerebrospinal fluid -> 3; bone,
// skull -> 4; scalp, skin -> 5; eye(s), eye balls -> 6; compact bone, cortical bone -> 7; spongy bone,
// cancellous bone -> 8; blood, vessels -> 9; muscle -> 10. Unset for any other name.
std::optional<int> simnibs_tag_for_name(std::string_view name);

// A surface's SimNIBS tag: 1000 + the tag of the tissue of a and b that comes first in SimNIBS's
// surface hierarchy (1, 2, 9, 3, 4, 8, 7, 6, 10, 5, then any other tag ascending); b unset: the mesh
// boundary of a, 1000 + a.
int simnibs_surface_tag(int a, std::optional<int> b);

// SimNIBS's own table for labels that already are SimNIBS tags (charm's final tissues): 1 WM, 2 GM,
// 3 CSF, 4 Bone, 5 Scalp, 6 Eye_balls, 7 Compact_bone, 8 Spongy_bone, 9 Blood, 10 Muscle, each its own
// source and SimNIBS tag.
TissueTable simnibs_tissue_table();

}  // namespace hewmesh::core
