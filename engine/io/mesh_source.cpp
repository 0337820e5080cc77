#include "mesh_source.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sys/stat.h>

namespace hewmesh::io::detail {

namespace {

bool blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

}  // namespace

MeshSource::MeshSource(const std::filesystem::path& file) : name_(file.string()) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) {
    const int err = errno;
    if (err == ENOENT) hewmesh::fail(ErrorKind::Io, name_ + ": no such file");
    hewmesh::fail(ErrorKind::Io, name_ + ": cannot open: " + std::strerror(err));
  }
  if (S_ISDIR(st.st_mode)) hewmesh::fail(ErrorKind::Io, name_ + ": is a directory, expected a mesh file");
  if (!S_ISREG(st.st_mode)) hewmesh::fail(ErrorKind::Io, name_ + ": not a regular file, expected a mesh file");
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (!f) {
    const int err = errno;
    hewmesh::fail(ErrorKind::Io, name_ + ": cannot read: " + std::strerror(err));
  }
  data_.resize(static_cast<std::size_t>(st.st_size));
  const std::size_t got = std::fread(data_.data(), 1, data_.size(), f);
  const bool error = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (error) hewmesh::fail(ErrorKind::Io, name_ + ": read error: " + std::strerror(err));
  data_.resize(got);
  if (data_.empty()) hewmesh::fail(ErrorKind::InvalidInput, name_ + ": empty file, expected a mesh");
}

std::size_t MeshSource::line_of(std::size_t offset) const {
  offset = std::min(offset, data_.size());
  return 1 + static_cast<std::size_t>(std::count(data_.begin(), data_.begin() + static_cast<std::ptrdiff_t>(offset), '\n'));
}

void MeshSource::fail(const std::string& what) const { hewmesh::fail(ErrorKind::InvalidInput, name_ + ": " + what); }

void MeshSource::fail_at_line(std::size_t offset, const std::string& what) const {
  hewmesh::fail(ErrorKind::InvalidInput, name_ + ": line " + std::to_string(line_of(offset)) + ": " + what);
}

void MeshSource::fail_at_byte(std::size_t offset, const std::string& what) const {
  hewmesh::fail(ErrorKind::InvalidInput, name_ + ": byte " + std::to_string(offset) + ": " + what);
}

void MeshSource::unsupported(const std::string& what) const {
  hewmesh::fail(ErrorKind::Unsupported, name_ + ": " + what);
}

std::string shown(std::string_view t) {
  std::string s;
  for (char c : t.substr(0, 40)) s += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
  if (t.size() > 40) s += "...";
  return s;
}

bool parse_integer(std::string_view s, int64_t& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size();
}

bool parse_real(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out, std::chars_format::general);
  return ec == std::errc() && p == s.data() + s.size() && std::isfinite(out);
}

// ---------------------------------------------------------------------------------------------------------

Tokens::Tokens(const MeshSource& src, std::size_t begin, std::size_t end, bool hash_comments)
    : src_(src), pos_(begin), end_(std::min(end, src.size())), last_(begin), hash_(hash_comments) {}

std::string_view Tokens::next() {
  const char* d = src_.data();
  for (;;) {
    while (pos_ < end_ && blank(d[pos_])) ++pos_;
    if (hash_ && pos_ < end_ && d[pos_] == '#') {
      while (pos_ < end_ && d[pos_] != '\n') ++pos_;
      continue;
    }
    break;
  }
  last_ = pos_;
  while (pos_ < end_ && !blank(d[pos_])) ++pos_;
  return std::string_view(d + last_, pos_ - last_);
}

std::string_view Tokens::word(const std::string& what) {
  const std::string_view w = next();
  if (w.empty()) fail("expected " + what + ", found the end of the file");
  return w;
}

int64_t Tokens::integer(const std::string& what, int64_t lo, int64_t hi) {
  const std::string_view w = word(what);
  int64_t v = 0;
  if (!parse_integer(w, v)) fail("expected " + what + " (an integer), found '" + shown(w) + "'");
  if (v < lo || v > hi)
    fail(what + " " + std::to_string(v) + " is out of range, expected " + std::to_string(lo) + ".." + std::to_string(hi));
  return v;
}

double Tokens::real(const std::string& what) {
  const std::string_view w = word(what);
  double v = 0;
  if (!parse_real(w, v)) fail("expected " + what + " (a finite number), found '" + shown(w) + "'");
  return v;
}

std::size_t Tokens::end_of_line() {
  const char* d = src_.data();
  while (pos_ < end_ && d[pos_] != '\n') {
    if (!blank(d[pos_])) {
      last_ = pos_;
      fail("unexpected '" + shown(std::string_view(d + pos_, std::min<std::size_t>(end_ - pos_, 20))) +
           "' at the end of a line");
    }
    ++pos_;
  }
  if (pos_ < end_) ++pos_;
  return pos_;
}

// ---------------------------------------------------------------------------------------------------------

void BinaryCursor::need(std::size_t bytes, const char* what) const {
  if (bytes > end_ - pos_)
    src_.fail_at_byte(pos_, std::string("truncated: ") + what + " needs " + std::to_string(bytes) + " bytes, " +
                                std::to_string(end_ - pos_) + " are left");
}

uint64_t BinaryCursor::count(const char* what, uint64_t hi) {
  const std::size_t at = pos_;
  const auto v = get<uint64_t>(what);
  if (v > hi)
    src_.fail_at_byte(at, std::string(what) + " " + std::to_string(v) + " is out of range, expected 0.." + std::to_string(hi));
  return v;
}

std::size_t bounded_reserve(uint64_t count, std::size_t bytes_left, std::size_t min_bytes_each) {
  return static_cast<std::size_t>(std::min<uint64_t>(count, bytes_left / std::max<std::size_t>(min_bytes_each, 1)));
}

// ---------------------------------------------------------------------------------------------------------

void TagIndex::finish(const MeshSource& src, const char* noun, bool binary) {
  const std::size_t n = tags_.size();
  identity_ = true;
  for (std::size_t i = 0; i < n && identity_; ++i) identity_ = tags_[i] == static_cast<int64_t>(i) + 1;
  rank_.resize(n);
  if (identity_ || n == 0) {
    for (std::size_t i = 0; i < n; ++i) rank_[i] = i;
    return;
  }
  const auto [lo, hi] = std::minmax_element(tags_.begin(), tags_.end());
  min_ = *lo;
  auto repeated = [&](std::size_t i) {
    const std::string what = std::string(noun) + " tag " + std::to_string(tags_[i]) + " appears twice";
    if (binary) src.fail_at_byte(offsets_[i], what);
    src.fail_at_line(offsets_[i], what);
  };
  // A dense table when the tags span at most a few times their number, else a sorted one.
  const uint64_t span = static_cast<uint64_t>(*hi) - static_cast<uint64_t>(*lo);
  if (span < 4 * static_cast<uint64_t>(n) + 1024) {
    dense_.assign(static_cast<std::size_t>(span) + 1, -1);
    for (std::size_t i = 0; i < n; ++i) {
      int32_t& slot = dense_[static_cast<std::size_t>(tags_[i] - min_)];
      if (slot >= 0) repeated(i);
      slot = static_cast<int32_t>(i);
    }
    int32_t r = 0;
    for (int32_t& slot : dense_)
      if (slot >= 0) rank_[static_cast<std::size_t>(slot)] = static_cast<std::size_t>(r), slot = r++;
    return;
  }
  std::vector<std::pair<int64_t, std::size_t>> by_tag(n);
  for (std::size_t i = 0; i < n; ++i) by_tag[i] = {tags_[i], i};
  std::sort(by_tag.begin(), by_tag.end());
  sorted_.resize(n);
  for (std::size_t r = 0; r < n; ++r) {
    if (r > 0 && by_tag[r].first == by_tag[r - 1].first) repeated(std::max(by_tag[r].second, by_tag[r - 1].second));
    sorted_[r] = by_tag[r].first;
    rank_[by_tag[r].second] = r;
  }
}

int64_t TagIndex::find(int64_t tag) const {
  if (identity_) return tag >= 1 && static_cast<uint64_t>(tag) <= tags_.size() ? tag - 1 : -1;
  if (!dense_.empty()) {
    if (tag < min_ || static_cast<uint64_t>(tag) - static_cast<uint64_t>(min_) >= dense_.size()) return -1;
    return dense_[static_cast<std::size_t>(tag - min_)];
  }
  auto it = std::lower_bound(sorted_.begin(), sorted_.end(), tag);
  return it != sorted_.end() && *it == tag ? it - sorted_.begin() : -1;
}

// ---------------------------------------------------------------------------------------------------------

void set_cell_kind(CellTable& t, int nodes, const MeshSource& src, std::size_t offset, bool binary) {
  if (t.nodes == 0) t.nodes = nodes;
  if (t.nodes == nodes) return;
  const std::string what = "both tetrahedra and hexahedra; expected cells of one kind";
  binary ? src.fail_at_byte(offset, what) : src.fail_at_line(offset, what);
}

uint16_t material_value(int64_t v, const std::string& what, const MeshSource& src, std::size_t offset, bool binary) {
  if (v >= 0 && v <= 65535) return static_cast<uint16_t>(v);
  const std::string msg = what + " " + std::to_string(v) + " is not a material label, expected 0..65535";
  if (binary) src.fail_at_byte(offset, msg);
  src.fail_at_line(offset, msg);
}

void reorder_vertices(std::vector<Eigen::Vector3d>& v, const std::vector<std::size_t>& order) {
  std::vector<Eigen::Vector3d> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[order[i]] = v[i];
  v = std::move(out);
}

void reorder_cells(CellTable& t, const std::vector<std::size_t>& order) {
  const auto n = static_cast<std::size_t>(t.nodes);
  std::vector<int32_t> index(t.index.size());
  std::vector<uint16_t> materials(t.materials.size());
  for (std::size_t c = 0; c < order.size(); ++c) {
    std::copy_n(t.index.begin() + static_cast<std::ptrdiff_t>(c * n), n,
                index.begin() + static_cast<std::ptrdiff_t>(order[c] * n));
    materials[order[c]] = t.materials[c];
  }
  t.index = std::move(index);
  t.materials = std::move(materials);
}

}  // namespace hewmesh::io::detail
