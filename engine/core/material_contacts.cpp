#include <hewmesh/core/face_matching.h>
#include <hewmesh/core/material_contacts.h>

#include <algorithm>
#include <array>
#include <map>
#include <utility>

#include "parallel.h"

namespace hewmesh::core {

namespace {

using PairCounts = std::map<std::pair<uint32_t, uint32_t>, int64_t>;

void add(PairCounts& m, uint32_t a, uint32_t b, int64_t n = 1) {
  if (a > b) std::swap(a, b);
  m[{a, b}] += n;
}

std::vector<MaterialContact> to_list(const PairCounts& m) {
  std::vector<MaterialContact> out;
  out.reserve(m.size());
  for (const auto& [k, n] : m) out.push_back({k.first, k.second, n});
  return out;
}

// The neighbour offsets (dx, dy, dz) that come after a voxel in scan order: 3 face neighbours, or 13 of
// the 26, so that each unordered voxel pair is visited once.
std::vector<std::array<int, 3>> forward_offsets(ContactConnectivity c) {
  if (c == ContactConnectivity::Face) return {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  std::vector<std::array<int, 3>> out;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dz > 0 || (dz == 0 && dy > 0) || (dz == 0 && dy == 0 && dx > 0)) out.push_back({dx, dy, dz});
  return out;
}

// K: corners per face (3 for tets, 4 for hexes).
template <std::size_t K, class Mesh, class Cells, class Faces>
std::vector<MaterialContact> mesh_contacts(const Mesh& mesh, const Cells& cells, const Faces& faces) {
  constexpr std::size_t F = std::tuple_size_v<Faces>;
  PairCounts m;
  match_faces<K>(mesh.vertices.size(), cells, faces, [&](int64_t first, int64_t second) {
    const uint32_t a = mesh.materials[static_cast<std::size_t>(first) / F];
    const uint32_t b = second < 0 ? kMeshOutside : mesh.materials[static_cast<std::size_t>(second) / F];
    if (a != b) add(m, a, b);
  });
  return to_list(m);
}

// Pair counts of labels below kDense in a dense table, the others in a map.
constexpr uint32_t kDense = 64;
struct ChunkCounts {
  std::vector<int64_t> dense = std::vector<int64_t>(kDense * kDense, 0);
  PairCounts sparse;
  void add(uint32_t a, uint32_t b) {
    if (a < kDense && b < kDense) ++dense[std::min(a, b) * kDense + std::max(a, b)];
    else hewmesh::core::add(sparse, a, b);
  }
};

}  // namespace

std::vector<MaterialContact> label_contacts(const LabelVolume& labels, ContactConnectivity c) {
  const auto& d = labels.grid.dims;
  const auto offsets = forward_offsets(c);
  PairCounts total;
  detail::for_fixed_chunks<ChunkCounts>(
      static_cast<std::size_t>(d[2]), static_cast<std::size_t>(std::max<int64_t>(1, d[2] / 16)),
      [&](std::size_t zb, std::size_t ze, ChunkCounts& part) {
        for (auto z = static_cast<int64_t>(zb); z < static_cast<int64_t>(ze); ++z)
          for (int64_t y = 0; y < d[1]; ++y)
            for (int64_t x = 0; x < d[0]; ++x) {
              const uint16_t l = labels.at(x, y, z);
              for (const auto& o : offsets) {
                const int64_t u = x + o[0], v = y + o[1], w = z + o[2];
                if (!labels.grid.contains(u, v, w)) continue;
                const uint16_t k = labels.at(u, v, w);
                if (k != l) part.add(l, k);
              }
            }
      },
      [&](ChunkCounts& part) {
        for (uint32_t a = 0; a < kDense; ++a)
          for (uint32_t b = a + 1; b < kDense; ++b)
            if (part.dense[a * kDense + b] > 0) add(total, a, b, part.dense[a * kDense + b]);
        for (const auto& [k, n] : part.sparse) add(total, k.first, k.second, n);
      });
  return to_list(total);
}

std::vector<MaterialContact> material_contacts(const TetMesh& mesh) {
  return mesh_contacts<3>(mesh, mesh.tets, kTetFaces);
}

std::vector<MaterialContact> material_contacts(const HexMesh& mesh) {
  return mesh_contacts<4>(mesh, mesh.hexes, kHexFaces);
}

std::vector<MaterialContact> forbidden_contacts(const std::vector<MaterialContact>& contacts,
                                                std::span<const MaterialPair> forbidden) {
  std::vector<MaterialContact> out;
  for (const auto& c : contacts)
    for (const auto& f : forbidden)
      if ((f.a == c.a && f.b == c.b) || (f.a == c.b && f.b == c.a)) {
        out.push_back(c);
        break;
      }
  return out;
}

}  // namespace hewmesh::core
