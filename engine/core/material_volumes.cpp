#include <hewmesh/core/hex_quality.h>
#include <hewmesh/core/material_volumes.h>
#include <hewmesh/core/tet_quality.h>

#include "parallel.h"

namespace hewmesh::core {
namespace {

// volume(c) summed per material(c) over cells [0, n) in the chunk order of material_volumes.h.
template <class Material, class Volume>
std::vector<double> sum_by_material(std::size_t n, std::size_t chunk, Material&& material, Volume&& volume) {
  std::vector<double> out(kMaterialSlots, 0.0);
  if (chunk == 0 || chunk >= n) {  // one chunk: its partial sums are the totals
    for (std::size_t c = 0; c < n; ++c) out[material(c)] += volume(c);
    return out;
  }
  detail::for_fixed_chunks<MaterialSums>(
      n, chunk,
      [&](std::size_t b, std::size_t e, MaterialSums& part) {
        for (std::size_t c = b; c < e; ++c) part.add(material(c), volume(c));
      },
      [&](const MaterialSums& part) { part.add_to(out); });
  return out;
}

// The entries of `volumes` for the materials that occur in `materials`.
std::map<uint16_t, double> present(const std::vector<double>& volumes, const std::vector<uint16_t>& materials) {
  std::vector<char> occurs(kMaterialSlots, 0);
  for (uint16_t m : materials) occurs[m] = 1;
  std::map<uint16_t, double> out;
  for (std::size_t m = 0; m < kMaterialSlots; ++m)
    if (occurs[m]) out.emplace(static_cast<uint16_t>(m), volumes[m]);
  return out;
}

}  // namespace

std::vector<double> tet_material_volumes(const TetMesh& m, std::size_t chunk) {
  return sum_by_material(
      m.tets.size(), chunk, [&](std::size_t t) { return m.materials[t]; },
      [&](std::size_t t) {
        const auto& k = m.tets[t];
        return signed_volume(m.vertices[static_cast<std::size_t>(k[0])], m.vertices[static_cast<std::size_t>(k[1])],
                             m.vertices[static_cast<std::size_t>(k[2])], m.vertices[static_cast<std::size_t>(k[3])]);
      });
}

std::vector<double> hex_material_volumes(const HexMesh& m, std::size_t chunk) {
  return sum_by_material(
      m.hexes.size(), chunk, [&](std::size_t h) { return m.materials[h]; },
      [&](std::size_t h) { return hex_volume(hex_points(m, h)); });
}

std::vector<double> live_material_volumes(const TetConnectivity& m) {
  std::vector<double> out(kMaterialSlots, 0.0);
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    if (!m.alive(static_cast<int32_t>(t))) continue;
    const auto& k = m.tets[t];
    out[m.materials[t]] += signed_volume(m.vertices[static_cast<std::size_t>(k[0])], m.vertices[static_cast<std::size_t>(k[1])],
                                         m.vertices[static_cast<std::size_t>(k[2])], m.vertices[static_cast<std::size_t>(k[3])]);
  }
  return out;
}

std::map<uint16_t, double> tet_material_volume_map(const TetMesh& m) { return present(tet_material_volumes(m), m.materials); }

std::map<uint16_t, double> hex_material_volume_map(const HexMesh& m) { return present(hex_material_volumes(m), m.materials); }

}  // namespace hewmesh::core
