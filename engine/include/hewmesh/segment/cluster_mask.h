// The clustered voxels of a segmentation: every voxel of the grid (no mask given: nothing is stored), or
// those whose flag is non-zero (a mask). Without a mask this saves a byte per voxel that would all be 1.
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace hewmesh::segment {

// A read-only view: empty flags mean every voxel is clustered. Cheap to copy; valid while its flags live.
class ClusterFlags {
 public:
  ClusterFlags() = default;
  ClusterFlags(std::span<const uint8_t> flags) : flags_(flags) {}     // NOLINT: n flags (or none: all)
  ClusterFlags(const std::vector<uint8_t>& flags) : flags_(flags) {}  // NOLINT
  bool operator[](std::size_t i) const { return flags_.empty() || flags_[i] != 0; }
  bool all() const { return flags_.empty(); }
  // Whether the view covers n voxels (no flags, or n of them).
  bool covers(std::size_t n) const { return flags_.empty() || flags_.size() == n; }

 private:
  std::span<const uint8_t> flags_;
};

// The owning mask of CvtInput.
class ClusterMask {
 public:
  ClusterMask() = default;  // every voxel
  explicit ClusterMask(std::vector<uint8_t> flags) : flags_(std::move(flags)) {}
  bool operator[](std::size_t i) const { return flags_.empty() || flags_[i] != 0; }
  bool all() const { return flags_.empty(); }
  ClusterFlags view() const { return {std::span<const uint8_t>(flags_)}; }
  operator ClusterFlags() const { return view(); }  // NOLINT: read through its view
  bool operator==(const ClusterMask&) const = default;

 private:
  std::vector<uint8_t> flags_;
};

}  // namespace hewmesh::segment
