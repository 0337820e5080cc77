#include <hewmesh/mesh/hex_mesh_size.h>

namespace hewmesh::mesh {

HexMeshSize estimate_hex_mesh_size(const LabelVolume& labels, bool mesh_background, bool pillow) {
  HexMeshSize s;
  const auto& d = labels.grid.dims;
  const auto meshed = [&](uint16_t l) { return mesh_background || l != 0; };
  const int64_t step[3] = {1, d[0], d[0] * d[1]};
  for (int64_t k = 0; k < d[2]; ++k)
    for (int64_t j = 0; j < d[1]; ++j)
      for (int64_t i = 0; i < d[0]; ++i) {
        const int64_t at = i + d[0] * (j + d[1] * k);
        const uint16_t a = labels.data[static_cast<std::size_t>(at)];
        const bool ma = meshed(a);
        s.meshed_voxels += ma;
        if (!pillow) continue;
        const int64_t ijk[3] = {i, j, k};
        for (int axis = 0; axis < 3; ++axis) {
          if (ma && ijk[axis] == 0) ++s.pillow_quads;  // the grid's border, low side
          if (ijk[axis] + 1 >= d[axis]) {
            s.pillow_quads += ma;  // high side
            continue;
          }
          const uint16_t b = labels.data[static_cast<std::size_t>(at + step[axis])];
          if (a != b) s.pillow_quads += int64_t{ma} + int64_t{meshed(b)};
        }
      }
  s.hexes = s.meshed_voxels + s.pillow_quads;
  return s;
}

}  // namespace hewmesh::mesh
