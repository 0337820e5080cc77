// material_volumes: the volume of each material of a cell mesh, the sum of its cells' signed volumes
// (tets: signed_volume, tet_quality.h; hexes: hex_volume, hex_quality.h), in mm³.
//   mesh   a TetMesh, HexMesh or opened TetConnectivity (live tets only) with in-range indices
//   chunk  the summation order: the cells in index order within consecutive chunks of `chunk` cells, each
//          chunk's per-material partial sum added to the total in chunk order; 0 (default): one chunk, a
//          serial sum in cell order. Chunks run in parallel; the result depends on `chunk`, never on the
//          thread count. The order shows in the last bits, and these sums feed volume corrections, so
//          each caller keeps one order.
// Returns kMaterialSlots entries indexed by material value (0 where no cell has that material).
// MaterialSums is the per-chunk accumulator, for a caller that sums volumes inside its own chunked pass
// (measure_tet_quality, measure_hex_quality) in the same order.
#pragma once
#include <hewmesh/core/tet_connectivity.h>
#include <hewmesh/hex_mesh.h>
#include <hewmesh/tet_mesh.h>

#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

namespace hewmesh::core {

inline constexpr std::size_t kMaterialSlots = 65536;

std::vector<double> tet_material_volumes(const TetMesh& mesh, std::size_t chunk = 0);
std::vector<double> hex_material_volumes(const HexMesh& mesh, std::size_t chunk = 0);
std::vector<double> live_material_volumes(const TetConnectivity& mesh);

// The same (serial sums) as maps over the materials that occur, the form of the flow's reports and of
// volume_offsets.h.
std::map<uint16_t, double> tet_material_volume_map(const TetMesh& mesh);
std::map<uint16_t, double> hex_material_volume_map(const HexMesh& mesh);

// Per-material cell counts and volume sums of one chunk, materials in the order first met (a chunk holds
// few, so a short list beats a kMaterialSlots array).
class MaterialSums {
 public:
  void add(uint16_t material, double volume) {
    if (last_ >= entries_.size() || entries_[last_].material != material) {
      last_ = 0;
      while (last_ < entries_.size() && entries_[last_].material != material) ++last_;
      if (last_ == entries_.size()) entries_.push_back({material, 0, 0.0});
    }
    entries_[last_].cells++;
    entries_[last_].volume += volume;
  }
  // Adds this chunk's sums to totals indexed by material (kMaterialSlots entries each; cells optional).
  void add_to(std::vector<double>& volume, std::vector<int64_t>* cells = nullptr) const {
    for (const Entry& e : entries_) {
      volume[e.material] += e.volume;
      if (cells) (*cells)[e.material] += e.cells;
    }
  }

 private:
  struct Entry {
    uint16_t material;
    int64_t cells;
    double volume;
  };
  std::vector<Entry> entries_;
  std::size_t last_ = 0;
};

}  // namespace hewmesh::core
