// Internal to engine/io: writing voxels. VoxelSource is a read-only view of float or label voxels with
// their grid; encode_voxels stores them as a chosen type, little-endian, in chunks, either straight to a
// stream or through Deflater (gzip or zlib framing) so that no second full copy is ever made.
#pragma once
#include <hewmesh/io/volume_io.h>
#include <hewmesh/volume.h>

#include <functional>
#include <memory>
#include <ostream>

namespace hewmesh::io::detail {

struct VoxelSource {
  const Grid* grid = nullptr;
  const float* f = nullptr;     // one of f / u / typed is set
  const uint16_t* u = nullptr;
  const TypedVolume* typed = nullptr;
  DataType type = DataType::Float32;  // type to store

  int64_t count() const { return grid->voxel_count(); }
  double value(int64_t i) const {
    return f ? static_cast<double>(f[i]) : u ? static_cast<double>(u[i]) : typed->value(i);
  }
};

VoxelSource source_of(const Volume& v);       // stored as source_type if exact, else float32
VoxelSource source_of(const LabelVolume& v);  // uint8 if max <= 255, else uint16
VoxelSource source_of(const TypedVolume& v);  // stored as v.type (its bytes copied as they are)

// True if every voxel value is exactly representable in `t`.
bool fits_exactly(const VoxelSource& src, DataType t);

using ByteSink = std::function<void(const void*, std::size_t)>;

// Calls sink with the voxel bytes (little-endian, src.type) in chunks.
void encode_voxels(const VoxelSource& src, const ByteSink& sink);

// zlib deflate into an ostream; counts the compressed bytes.
class Deflater {
 public:
  enum class Framing { Gzip, Zlib };
  Deflater(std::ostream& out, Framing framing);
  ~Deflater();
  Deflater(const Deflater&) = delete;
  Deflater& operator=(const Deflater&) = delete;
  void write(const void* data, std::size_t n);
  void finish();
  uint64_t compressed_bytes() const { return written_; }

 private:
  void pump(int flush);
  std::ostream& out_;
  struct State;
  std::unique_ptr<State> s_;
  uint64_t written_ = 0;
  bool finished_ = false;
};

// Writes the voxels of src to out, compressed (gzip framing) or not. Returns the bytes written.
uint64_t write_voxels(std::ostream& out, const VoxelSource& src, bool compress,
                      Deflater::Framing framing = Deflater::Framing::Gzip);

}  // namespace hewmesh::io::detail
