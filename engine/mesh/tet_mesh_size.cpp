#include <hewmesh/mesh/tet_mesh_size.h>

#include <cmath>

namespace hewmesh::mesh {

TetMeshSize estimate_tet_mesh_size(const LabelVolume& labels, bool mesh_background) {
  TetMeshSize s;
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
        const int64_t ijk[3] = {i, j, k};
        for (int axis = 0; axis < 3; ++axis) {
          if (ijk[axis] + 1 >= d[axis]) continue;
          const uint16_t b = labels.data[static_cast<std::size_t>(at + step[axis])];
          const bool mb = meshed(b);
          if (ma && mb) s.edge_tets += a == b ? 4 : 8;
          else if (ma || mb) s.edge_tets += 4;
          // The face spanned by this axis and the next one: bridged when a diagonal pair shares a label
          // the other two corners lack.
          const int other = (axis + 1) % 3;
          if (ijk[other] + 1 >= d[other]) continue;
          const uint16_t c = labels.data[static_cast<std::size_t>(at + step[axis] + step[other])];
          const uint16_t e = labels.data[static_cast<std::size_t>(at + step[other])];
          if ((a == c && b != a && e != a) || (b == e && a != b && c != b)) ++s.bridged_faces;
        }
      }
  s.tets = static_cast<int64_t>(std::ceil(static_cast<double>(s.edge_tets) * kTetCountMargin));
  return s;
}

}  // namespace hewmesh::mesh
