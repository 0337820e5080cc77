// Internal to engine/io: what the four mesh readers (read_vtu, read_msh, read_medit, read_abaqus) share.
//
// MeshSource holds one whole file in memory and turns a problem at a byte offset into one
// Error(InvalidInput) line naming the file and the line (text) or byte offset (binary data).
// Tokens walks whitespace-separated words of a text region and parses numbers whole (no trailing
// garbage, no overflow, finite reals only). BinaryCursor reads little-endian values with bounds checks.
// TagIndex maps the node or element tags of a file (any positive integers, in any order) to dense
// 0-based indices and refuses repeated tags. CellTable is what every reader returns: the vertices and
// cells of one kind, flattened, with one material per cell, every index already checked.
// No reader allocates from a count it has read before the count is bounded by the bytes that are left
// (bounded_reserve).
#pragma once
#include <hewmesh/error.h>

#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace hewmesh::io::detail {

// Vertices and cells of one kind (4-node tetrahedra or 8-node hexahedra) as read from a mesh file.
struct CellTable {
  std::vector<Eigen::Vector3d> vertices;
  int nodes = 0;                  // 4 or 8; 0 while no cell has been read
  std::vector<int32_t> index;     // nodes × #cells 0-based vertex indices, each < vertices.size()
  std::vector<uint16_t> materials;  // one per cell
  std::size_t cells() const { return materials.size(); }
};

class MeshSource {
 public:
  // Reads the whole file. Throws Error(Io) for a missing, unreadable or non-regular file and
  // Error(InvalidInput) for an empty one.
  explicit MeshSource(const std::filesystem::path& file);
  const std::string& name() const { return name_; }
  std::string_view text() const { return data_; }
  std::size_t size() const { return data_.size(); }
  const char* data() const { return data_.data(); }
  // 1-based line of a byte offset.
  std::size_t line_of(std::size_t offset) const;
  [[noreturn]] void fail(const std::string& what) const;                              // "<file>: what"
  [[noreturn]] void fail_at_line(std::size_t offset, const std::string& what) const;  // "<file>: line N: what"
  [[noreturn]] void fail_at_byte(std::size_t offset, const std::string& what) const;  // "<file>: byte N: what"
  [[noreturn]] void unsupported(const std::string& what) const;                       // Error(Unsupported)

 private:
  std::string name_;
  std::string data_;
};

// A token for a message: at most 40 characters, non-printable bytes as '?'.
std::string shown(std::string_view token);

// Whitespace-separated words of text[begin, end). With hash_comments, '#' starts a comment that runs to
// the end of its line.
class Tokens {
 public:
  Tokens(const MeshSource& src, std::size_t begin, std::size_t end, bool hash_comments = false);
  // The next word; empty at the end of the region.
  std::string_view next();
  // The next word, or fails "expected <what>, found the end of the file".
  std::string_view word(const std::string& what);
  // The next word as an integer in [lo, hi]; fails naming `what` when it is not one.
  int64_t integer(const std::string& what, int64_t lo, int64_t hi);
  // The next word as a finite real number.
  double real(const std::string& what);
  // Moves past the rest of the current line (which must hold only blanks); the offset of the next line.
  std::size_t end_of_line();
  std::size_t offset() const { return last_; }  // where the last word started
  std::size_t cursor() const { return pos_; }
  void seek(std::size_t pos) { pos_ = pos; }
  [[noreturn]] void fail(const std::string& what) const { src_.fail_at_line(last_, what); }
  const MeshSource& source() const { return src_; }

 private:
  const MeshSource& src_;
  std::size_t pos_, end_, last_;
  bool hash_;
};

// Whole-string numbers: nullopt-like false when `s` is not exactly one number.
bool parse_integer(std::string_view s, int64_t& out);
bool parse_real(std::string_view s, double& out);  // finite values only

// Little-endian binary values of text[pos, end) with bounds checks.
class BinaryCursor {
 public:
  BinaryCursor(const MeshSource& src, std::size_t pos, std::size_t end) : src_(src), pos_(pos), end_(end) {}
  template <class T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, src_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  // An unsigned count (size_t-sized in the file) bounded to [0, hi].
  uint64_t count(const char* what, uint64_t hi);
  void need(std::size_t bytes, const char* what) const;
  std::size_t position() const { return pos_; }
  std::size_t left() const { return end_ - pos_; }
  [[noreturn]] void fail(const std::string& what) const { src_.fail_at_byte(pos_, what); }

 private:
  const MeshSource& src_;
  std::size_t pos_, end_;
};

// min(count, bytes_left / min_bytes_each): what may be reserved for `count` entries of at least
// `min_bytes_each` bytes each when `bytes_left` bytes remain (a lying count reserves nothing extra).
std::size_t bounded_reserve(uint64_t count, std::size_t bytes_left, std::size_t min_bytes_each);

// Tags (positive integers, unique) to dense indices: the rank of each tag in ascending order, so that
// vertices and cells put in tag order keep the numbering of the file.
class TagIndex {
 public:
  // Adds the next tag; `offset` (where it was read) is kept for the message about a repeated tag.
  void add(int64_t tag, std::size_t offset) {
    tags_.push_back(tag);
    offsets_.push_back(offset);
  }
  std::size_t size() const { return tags_.size(); }
  // Builds the lookup; fails at the line (or byte, when binary) of a repeated tag.
  void finish(const MeshSource& src, const char* noun, bool binary);
  // Rank of a tag, or -1 when it was not added.
  int64_t find(int64_t tag) const;
  // True when the tags were added as 1..n in order (rank = tag - 1 = insertion index).
  bool identity() const { return identity_; }
  // rank()[i]: the rank of the i-th added tag (a permutation of 0..n-1).
  const std::vector<std::size_t>& rank() const { return rank_; }

 private:
  std::vector<int64_t> tags_;
  std::vector<std::size_t> offsets_;
  bool identity_ = true;
  int64_t min_ = 0;
  std::vector<int32_t> dense_;        // tag - min_ -> rank (-1: absent), when the tags are dense enough
  std::vector<int64_t> sorted_;       // otherwise the tags sorted (rank = position)
  std::vector<std::size_t> rank_;
};

// The cell kind a file's element type stands for: 4 (tetrahedron), 8 (hexahedron); sets table.nodes on
// the first cell and fails at `offset` when a second kind appears.
void set_cell_kind(CellTable& table, int nodes, const MeshSource& src, std::size_t offset, bool binary);

// A cell reference or physical tag as a material: 0..65535 as is; fails otherwise naming `what`.
uint16_t material_value(int64_t v, const std::string& what, const MeshSource& src, std::size_t offset, bool binary);

// Puts the cells of `table` in the order given by `order` (order[i] = new position of cell i).
void reorder_cells(CellTable& table, const std::vector<std::size_t>& order);
// The same for vertices.
void reorder_vertices(std::vector<Eigen::Vector3d>& vertices, const std::vector<std::size_t>& order);

CellTable read_vtu(const MeshSource& src);
CellTable read_msh(const MeshSource& src);
CellTable read_medit(const MeshSource& src);
CellTable read_abaqus(const MeshSource& src);

}  // namespace hewmesh::io::detail
