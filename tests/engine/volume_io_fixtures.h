// Small volumes made by code for the volume I/O tests: random voxels spanning a type's range on an
// oblique, anisotropic grid, and helpers to patch and cut files.
#pragma once
#include <hewmesh/volume.h>

#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>

namespace hewmesh::test {

// Rotation about a tilted axis, spacing (0.8, 1.1, 2.5) mm, origin (-90, 12.5, 30).
inline Grid oblique_grid(std::array<int64_t, 3> dims) {
  Grid g;
  g.dims = dims;
  g.spacing = {0.8, 1.1, 2.5};
  Eigen::Matrix3d r = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  g.voxel_to_world.setIdentity();
  g.voxel_to_world.block<3, 3>(0, 0) = r * Eigen::Vector3d(0.8, 1.1, 2.5).asDiagonal();
  g.voxel_to_world.block<3, 1>(0, 3) = Eigen::Vector3d(-90, 12.5, 30);
  return g;
}

template <class T>
inline float random_value(std::mt19937& rng) {
  if constexpr (std::is_floating_point_v<T>) {
    std::uniform_real_distribution<float> d(-1000.f, 1000.f);
    return d(rng);
  } else {
    // Integers within float's exact range (24 bits) so float storage is lossless.
    double lo = std::max<double>(static_cast<double>(std::numeric_limits<T>::min()), -(1 << 24));
    double hi = std::min<double>(static_cast<double>(std::numeric_limits<T>::max()), 1 << 24);
    std::uniform_int_distribution<int64_t> d(static_cast<int64_t>(lo), static_cast<int64_t>(hi));
    return static_cast<float>(d(rng));
  }
}

template <class T>
inline Volume random_volume(DataType type, std::array<int64_t, 3> dims, unsigned seed = 1) {
  std::mt19937 rng(seed);
  Volume v(oblique_grid(dims));
  v.source_type = type;
  for (auto& x : v.data) x = random_value<T>(rng);
  // The extremes of the type (as far as float holds them exactly).
  if constexpr (!std::is_floating_point_v<T>) {
    v.data[0] = static_cast<float>(std::max<double>(static_cast<double>(std::numeric_limits<T>::min()), -(1 << 24)));
    v.data[1] = static_cast<float>(std::min<double>(static_cast<double>(std::numeric_limits<T>::max()), 1 << 24));
  }
  return v;
}

inline Volume random_volume_of(DataType t, std::array<int64_t, 3> dims, unsigned seed = 1) {
  switch (t) {
    case DataType::UInt8: return random_volume<uint8_t>(t, dims, seed);
    case DataType::Int8: return random_volume<int8_t>(t, dims, seed);
    case DataType::UInt16: return random_volume<uint16_t>(t, dims, seed);
    case DataType::Int16: return random_volume<int16_t>(t, dims, seed);
    case DataType::UInt32: return random_volume<uint32_t>(t, dims, seed);
    case DataType::Int32: return random_volume<int32_t>(t, dims, seed);
    case DataType::Float32: return random_volume<float>(t, dims, seed);
    case DataType::Float64: return random_volume<double>(t, dims, seed);
  }
  return {};
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

inline void spit(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

template <class T>
inline void poke(std::string& bytes, std::size_t offset, T value) {
  std::memcpy(bytes.data() + offset, &value, sizeof(T));
}

inline double max_abs_diff(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) { return (a - b).cwiseAbs().maxCoeff(); }

}  // namespace hewmesh::test
