// Internal to engine/mesh: the label grid that the dual-contouring meshers work on. Grid points are
// voxel centres; the volume is padded with one layer of kOutside all round, so that every voxel is an
// interior grid point (shared by eight cells) and materials touching the grid border are closed by it.
// A cell is named by its lowest padded grid point; its centre is a voxel corner. This mirrors the
// conventions of dual_contour_tet.cpp (same padding label, same padded indexing, same mass centre) so
// that tet and hex meshes of one label volume agree; that file keeps its own copy for now.
#pragma once
#include <hewmesh/volume.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace hewmesh::mesh::detail {

inline constexpr uint32_t kOutside = 65536;  // label of the padding layer; never meshed

struct PaddedLabels {
  std::array<int64_t, 3> P{}, stride{};
  std::vector<uint32_t> lab;

  explicit PaddedLabels(const LabelVolume& in) {
    for (int a = 0; a < 3; ++a) P[static_cast<std::size_t>(a)] = in.grid.dims[static_cast<std::size_t>(a)] + 2;
    stride = {1, P[0], P[0] * P[1]};
    lab.assign(static_cast<std::size_t>(P[0] * P[1] * P[2]), kOutside);
    const auto& d = in.grid.dims;
    for (int64_t z = 0; z < d[2]; ++z)
      for (int64_t y = 0; y < d[1]; ++y) {
        const uint16_t* src = in.data.data() + in.grid.index(0, y, z);
        uint32_t* dst = lab.data() + index(1, y + 1, z + 1);
        for (int64_t x = 0; x < d[0]; ++x) dst[x] = src[x];
      }
  }
  int64_t size() const { return P[0] * P[1] * P[2]; }
  int64_t index(int64_t x, int64_t y, int64_t z) const { return x + P[0] * (y + P[1] * z); }
  std::array<int64_t, 3> coords(int64_t p) const { return {p % P[0], (p / P[0]) % P[1], p / (P[0] * P[1])}; }
  uint32_t operator[](int64_t p) const { return lab[static_cast<std::size_t>(p)]; }
  // Corner b (bit 0: +x, bit 1: +y, bit 2: +z) of the cell whose lowest grid point is c.
  int64_t corner(int64_t c, int b) const {
    return c + ((b & 1) ? stride[0] : 0) + ((b & 2) ? stride[1] : 0) + ((b & 4) ? stride[2] : 0);
  }
  // Whether c names a whole cell (its +1 corner is inside the padded grid).
  bool is_cell(int64_t c) const {
    const auto q = coords(c);
    return q[0] + 1 < P[0] && q[1] + 1 < P[1] && q[2] + 1 < P[2];
  }
  // Mass centre of the midpoints of the cell's material change edges (padded voxel units); the cell
  // centre when no edge changes.
  Eigen::Vector3d mass_centre(int64_t c) const {
    const auto q = coords(c);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
    for (int b = 0; b < 8; ++b)
      for (int a = 0; a < 3; ++a)
        if (!(b & (1 << a)) && (*this)[corner(c, b)] != (*this)[corner(c, b | (1 << a))]) {
          sum += Eigen::Vector3d((b & 1) ? 1.0 : 0.0, (b & 2) ? 1.0 : 0.0, (b & 4) ? 1.0 : 0.0) +
                 0.5 * Eigen::Vector3d::Unit(a);
          ++count;
        }
    const Eigen::Vector3d lo(static_cast<double>(q[0]), static_cast<double>(q[1]), static_cast<double>(q[2]));
    return count ? Eigen::Vector3d(lo + sum / count) : Eigen::Vector3d(lo + Eigen::Vector3d::Constant(0.5));
  }
};

}  // namespace hewmesh::mesh::detail
