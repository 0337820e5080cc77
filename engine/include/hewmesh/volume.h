// Volumes on a regular grid in physical space.
//
// A Grid is nx × ny × nz voxels, x fastest: linear index = x + nx * (y + ny * z). Voxel (i,j,k) has its
// centre at world point voxel_to_world * (i, j, k, 1)ᵀ, in millimetres, in the scanner/world frame
// (RAS+ for NIfTI as nibabel reports it). spacing is the length of the three columns of the 3×3 part, kept
// separately because most algorithms need only it. Meshes are produced in world coordinates from this.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hewmesh {

struct Grid {
  std::array<int64_t, 3> dims{0, 0, 0};
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  Eigen::Matrix4d voxel_to_world = Eigen::Matrix4d::Identity();
  // NIfTI xform codes of the file this grid was read from (0: not NIfTI / unknown). Writers keep them so
  // that an output (e.g. labels) names the same space as its input: 1 scanner, 2 aligned, 3 Talairach, 4 MNI.
  int sform_code = 0;
  int qform_code = 0;

  int64_t voxel_count() const { return dims[0] * dims[1] * dims[2]; }
  int64_t index(int64_t x, int64_t y, int64_t z) const { return x + dims[0] * (y + dims[1] * z); }
  bool contains(int64_t x, int64_t y, int64_t z) const {
    return x >= 0 && y >= 0 && z >= 0 && x < dims[0] && y < dims[1] && z < dims[2];
  }
  double voxel_volume() const { return spacing[0] * spacing[1] * spacing[2]; }
  Eigen::Vector3d to_world(double x, double y, double z) const {
    return (voxel_to_world * Eigen::Vector4d(x, y, z, 1.0)).head<3>();
  }
  // A grid with the given dims and spacing and an axis-aligned transform (origin at voxel 0).
  static Grid axis_aligned(std::array<int64_t, 3> dims, std::array<double, 3> spacing,
                           std::array<double, 3> origin = {0, 0, 0});
  // Same dims and geometry (transform compared to 1e-6 mm).
  bool same_geometry(const Grid& other) const;
};

// Voxel datatypes as stored in files; in memory, intensities are float and labels uint16.
enum class DataType { UInt8, Int8, UInt16, Int16, UInt32, Int32, Float32, Float64 };
const char* to_string(DataType t) noexcept;
std::size_t size_of(DataType t) noexcept;

template <class T>
struct VolumeT {
  Grid grid;
  std::vector<T> data;  // grid.voxel_count() values, x fastest

  VolumeT() = default;
  explicit VolumeT(const Grid& g, T fill = T{}) : grid(g), data(static_cast<std::size_t>(g.voxel_count()), fill) {}
  T& at(int64_t x, int64_t y, int64_t z) { return data[static_cast<std::size_t>(grid.index(x, y, z))]; }
  const T& at(int64_t x, int64_t y, int64_t z) const { return data[static_cast<std::size_t>(grid.index(x, y, z))]; }
};

// Grey-level image: intensities as float (scl_slope/scl_inter already applied).
struct Volume : VolumeT<float> {
  using VolumeT<float>::VolumeT;
  DataType source_type = DataType::Float32;  // datatype of the file it came from
};

// Label image: 0 is background, 1..L-1 are materials/classes.
using LabelVolume = VolumeT<uint16_t>;

}  // namespace hewmesh
