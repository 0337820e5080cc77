// Internal to engine/io: reading the bytes of a volume file with errors that name the file.
//
// FileReader opens a file after checking that it exists, is a regular file, is readable and is not empty,
// and reads it through a buffer (text lines for headers, then binary). GzipReader inflates a gzip or zlib
// stream (several concatenated gzip members too) from another reader. Both report every failure as a
// hewmesh::Error naming the file: Io for the file system, InvalidInput for truncated or corrupt data.
// decode_voxels converts a stream of stored voxels to float (or keeps them as stored), chunk by chunk, so
// that reading a volume needs its array plus one chunk, never a second full copy.
#pragma once
#include <hewmesh/error.h>
#include <hewmesh/volume.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace hewmesh::io::detail {

class ByteReader {
 public:
  virtual ~ByteReader() = default;
  // Reads up to n bytes; returns fewer only at the end of the stream.
  virtual std::size_t read(void* buffer, std::size_t n) = 0;
  // The file name used in messages.
  virtual const std::string& name() const = 0;
  // Reads exactly n bytes or throws InvalidInput "<file>: truncated: <what>".
  void read_exact(void* buffer, std::size_t n, const std::string& what);
  // Skips n bytes (throws like read_exact).
  void skip(uint64_t n, const std::string& what);
  // True if no byte is left.
  bool at_end();
};

class FileReader final : public ByteReader {
 public:
  // Throws Error(Io) for a missing file, a directory, no read permission; Error(InvalidInput) for an empty
  // file.
  // `display` replaces the path in messages (e.g. "x.raw.gz (data file of x.nhdr)").
  explicit FileReader(const std::filesystem::path& file, std::string display = {});
  ~FileReader() override;
  FileReader(const FileReader&) = delete;
  FileReader& operator=(const FileReader&) = delete;

  std::size_t read(void* buffer, std::size_t n) override;
  const std::string& name() const override { return name_; }
  uint64_t size() const { return size_; }
  uint64_t position() const { return consumed_; }
  // Moves to an absolute byte position (binary files only).
  void seek(uint64_t pos);
  // Reads one text line (without "\n" or "\r\n"); false at end of file. Lines longer than max_len throw
  // InvalidInput (a binary file is not a header).
  bool getline(std::string& line, std::size_t max_len = 1 << 16);
  // First bytes of the file (up to n) without consuming them.
  std::string peek(std::size_t n);

 private:
  void fill();
  std::FILE* f_ = nullptr;
  std::string name_;
  uint64_t size_ = 0;
  uint64_t consumed_ = 0;
  std::vector<char> buf_;
  std::size_t pos_ = 0, end_ = 0;
};

class GzipReader final : public ByteReader {
 public:
  // Inflates `in` (gzip or zlib, detected by its header); a corrupt stream throws InvalidInput.
  explicit GzipReader(ByteReader& in);
  ~GzipReader() override;
  GzipReader(const GzipReader&) = delete;
  GzipReader& operator=(const GzipReader&) = delete;
  std::size_t read(void* buffer, std::size_t n) override;
  const std::string& name() const override { return in_.name(); }

 private:
  ByteReader& in_;
  struct State;
  std::unique_ptr<State> s_;
};

// True if the two bytes are the gzip magic 1f 8b.
bool is_gzip_magic(const std::string& first_bytes);

// Largest number of bytes a deflate stream of `compressed` bytes can expand to (deflate's 1032:1 bound plus
// slack for headers), used to refuse headers that promise more data than a file can hold.
uint64_t max_inflated_size(uint64_t compressed);

// count × size_of(type) in bytes, or throws InvalidInput naming `file` if it overflows 64 bits.
uint64_t checked_byte_count(const std::string& file, const std::array<int64_t, 3>& dims, int64_t volumes,
                            DataType type);
// Throws InvalidInput unless every dim is >= 1.
void check_dims(const std::string& file, const std::array<int64_t, 3>& dims, const char* source);

// How stored voxels are turned into floats.
struct VoxelEncoding {
  DataType type = DataType::UInt8;
  bool big_endian = false;
  double slope = 1.0, inter = 0.0;  // value = stored * slope + inter (applied only if slope != 1 or inter != 0)
};

// Where a reader puts the voxels it decodes: float intensities (scaled by the encoding's slope and
// intercept; read_volume) or, when `typed`, the stored values unchanged in native byte order
// (read_volume_typed). The reader reserves the whole volume (after the memory check, which reserves
// address space only) and the voxels are appended chunk by chunk, so the memory in use grows with the data
// actually read, never with what a header claims.
struct VoxelSink {
  bool typed = false;
  std::vector<float> f;
  std::vector<unsigned char> raw;
};

// Reads `count` voxels from `in` and appends them to `out`. Throws InvalidInput
// "<file>: truncated: <what> needs N bytes, got M" if the stream ends early.
void decode_voxels(ByteReader& in, const VoxelEncoding& enc, int64_t count, VoxelSink& out, const std::string& what);

// Appends one voxel given as a number (NRRD ascii data): a float, or for a typed sink the value in `type`,
// which it must fit exactly (else InvalidInput naming `file`).
void append_value(VoxelSink& out, double v, DataType type, const std::string& file);

// Throws InvalidInput "<file>: <what>: more data than the header describes (N bytes expected)" unless `in`
// is at its end; counts the extra bytes for the message.
void expect_end(ByteReader& in, uint64_t expected_bytes, const std::string& what);

// Reads `in` to its end, discarding the bytes: for a gzip stream this checks its CRC and length trailer,
// so a corrupt member is refused even when the voxels needed were decoded before the damage showed.
void drain(ByteReader& in);

// "181x217x181"
std::string dims_string(const std::array<int64_t, 3>& dims);

}  // namespace hewmesh::io::detail
