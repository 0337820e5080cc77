// VTK XML UnstructuredGrid (.vtu) reader: one Piece; DataArrays in ascii, inline binary (base64) or
// appended format (AppendedData encoding raw or base64), uncompressed or vtkZLibDataCompressor blocks,
// header_type UInt32 or UInt64, little-endian. Cells must all be VTK_TETRA (10) or all VTK_HEXAHEDRON
// (12); materials come from the cell array `material`, else `medit:ref`, else `gmsh:physical` (where
// 65536 stands for 0, as hewmesh's .msh writes it), else 0.
//
// The XML before AppendedData is scanned as tags (comments, processing instructions and both quote styles
// allowed; closing tags must match). Every size in the file is checked against the data that is actually
// there before it is used: array lengths against NumberOfPoints/NumberOfCells, header byte counts against
// the bytes left, compressed blocks are inflated as they come so that memory follows the real data.
#include <fmt/format.h>
#include <zlib.h>

#include <array>
#include <cctype>
#include <cstring>
#include <map>
#include <optional>

#include "mesh_source.h"

namespace hewmesh::io::detail {

namespace {

// ---- XML tags ---------------------------------------------------------------------------------------

struct Tag {
  std::string name;
  std::map<std::string, std::string> attrs;
  std::size_t offset = 0;                      // of '<'
  std::size_t body_begin = 0, body_end = 0;    // text up to the next tag
  std::string parent;                          // enclosing element
  std::optional<std::string> attr(const char* k) const {
    auto it = attrs.find(k);
    if (it == attrs.end()) return std::nullopt;
    return it->second;
  }
};

bool name_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == ':' || c == '-' || c == '.';
}

struct XmlScan {
  const MeshSource& src;
  std::vector<Tag> tags;                 // opening tags in file order
  std::size_t appended_begin = 0, appended_end = 0;  // AppendedData bytes after '_' (0, 0 when absent)
  std::string appended_encoding;
  std::size_t appended_offset = 0;       // of the AppendedData tag

  std::size_t skip_to(std::size_t p, std::string_view end, const char* what) {
    const std::size_t e = src.text().find(end, p);
    if (e == std::string_view::npos) src.fail_at_line(p, std::string("unterminated ") + what);
    return e + end.size();
  }

  // Attributes of the tag whose name ends at p; returns the offset after '>' and whether it was "/>".
  std::pair<std::size_t, bool> attributes(std::size_t p, Tag& t) {
    const std::string_view s = src.text();
    for (;;) {
      while (p < s.size() && std::isspace(static_cast<unsigned char>(s[p]))) ++p;
      if (p >= s.size()) src.fail_at_line(t.offset, "unterminated <" + t.name + "> tag");
      if (s[p] == '>') return {p + 1, false};
      if (s.compare(p, 2, "/>") == 0) return {p + 2, true};
      const std::size_t k = p;
      while (p < s.size() && name_char(s[p])) ++p;
      if (p == k) src.fail_at_line(p, "malformed attribute in <" + t.name + ">: unexpected '" + shown(s.substr(p, 1)) + "'");
      const std::string key(s.substr(k, p - k));
      while (p < s.size() && std::isspace(static_cast<unsigned char>(s[p]))) ++p;
      if (p + 1 >= s.size() || s[p] != '=' ) src.fail_at_line(k, "attribute " + key + " of <" + t.name + "> has no value");
      ++p;
      while (p < s.size() && std::isspace(static_cast<unsigned char>(s[p]))) ++p;
      if (p >= s.size() || (s[p] != '"' && s[p] != '\'')) src.fail_at_line(k, "attribute " + key + " of <" + t.name + "> is not quoted");
      const std::size_t e = s.find(s[p], p + 1);
      if (e == std::string_view::npos) src.fail_at_line(k, "unterminated value of attribute " + key);
      if (t.attrs.count(key)) src.fail_at_line(k, "attribute " + key + " appears twice in <" + t.name + ">");
      t.attrs[key] = std::string(s.substr(p + 1, e - p - 1));
      p = e + 1;
    }
  }

  void run() {
    const std::string_view s = src.text();
    std::vector<std::string> open;
    std::size_t p = s.find('<');
    while (p != std::string_view::npos) {
      if (s.compare(p, 4, "<!--") == 0) p = skip_to(p, "-->", "comment");
      else if (s.compare(p, 2, "<?") == 0) p = skip_to(p, "?>", "processing instruction");
      else if (s.compare(p, 2, "<!") == 0) p = skip_to(p, ">", "declaration");
      else if (s.compare(p, 2, "</") == 0) {
        std::size_t e = p + 2;
        while (e < s.size() && name_char(s[e])) ++e;
        const std::string name(s.substr(p + 2, e - p - 2));
        if (open.empty() || open.back() != name)
          src.fail_at_line(p, "closing tag </" + shown(name) + "> does not match " +
                                  (open.empty() ? std::string("any open tag") : "<" + open.back() + ">"));
        open.pop_back();
        p = skip_to(e, ">", "closing tag");
      } else {
        Tag t;
        t.offset = p;
        std::size_t e = p + 1;
        while (e < s.size() && name_char(s[e])) ++e;
        t.name = std::string(s.substr(p + 1, e - p - 1));
        if (t.name.empty()) src.fail_at_line(p, "malformed tag '" + shown(s.substr(p, 20)) + "'");
        const auto [after, self_closing] = attributes(e, t);
        t.parent = open.empty() ? "" : open.back();
        t.body_begin = after;
        const std::size_t next = s.find('<', after);
        t.body_end = next == std::string_view::npos ? s.size() : next;
        if (t.name == "AppendedData") return appended(t, after);
        if (!self_closing) open.push_back(t.name);
        tags.push_back(std::move(t));
        p = after;
      }
      p = s.find('<', p);
    }
    if (!open.empty()) src.fail("unterminated <" + open.back() + "> element (the file ends before </" + open.back() + ">)");
  }

  void appended(const Tag& t, std::size_t after) {
    const std::string_view s = src.text();
    appended_offset = t.offset;
    appended_encoding = t.attr("encoding").value_or("");
    const std::size_t u = s.find('_', after);
    if (u == std::string_view::npos) src.fail_at_line(t.offset, "AppendedData without the '_' that starts its data");
    appended_begin = u + 1;
    const std::size_t close = s.rfind("</AppendedData>");
    appended_end = close == std::string_view::npos || close < appended_begin ? s.size() : close;
  }
};

// ---- bytes of one array --------------------------------------------------------------------------------

// Appends exactly n bytes to out or fails ("truncated ...").
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual void read(std::size_t n, std::vector<unsigned char>& out, const std::string& what) = 0;
  virtual std::size_t left() const = 0;  // an upper bound on the bytes that can still be read
};

class RawSource final : public ByteSource {
 public:
  RawSource(const MeshSource& src, std::size_t pos, std::size_t end) : src_(src), pos_(pos), end_(end) {}
  void read(std::size_t n, std::vector<unsigned char>& out, const std::string& what) override {
    if (n > end_ - pos_)
      src_.fail_at_byte(pos_, "truncated: " + what + " needs " + std::to_string(n) + " bytes, " +
                                  std::to_string(end_ - pos_) + " are left");
    const auto* p = reinterpret_cast<const unsigned char*>(src_.data() + pos_);
    out.insert(out.end(), p, p + n);
    pos_ += n;
  }
  std::size_t left() const override { return end_ - pos_; }

 private:
  const MeshSource& src_;
  std::size_t pos_, end_;
};

// Base64 of text[pos, end): whitespace is skipped and '=' padding ends a block, so data encoded in one
// stream and header and data encoded separately (as VTK does for compressed arrays) both decode.
class Base64Source final : public ByteSource {
 public:
  Base64Source(const MeshSource& src, std::size_t pos, std::size_t end) : src_(src), pos_(pos), end_(end) {}
  void read(std::size_t n, std::vector<unsigned char>& out, const std::string& what) override {
    static const auto table = [] {
      std::array<int8_t, 256> t{};
      t.fill(-1);
      const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
      for (int i = 0; i < 64; ++i) t[static_cast<unsigned char>(a[i])] = static_cast<int8_t>(i);
      return t;
    }();
    out.reserve(out.size() + std::min(n, left()));
    const char* d = src_.data();
    std::size_t got = 0;
    while (got < n) {
      if (pos_ >= end_)
        src_.fail_at_byte(pos_, "truncated: " + what + " needs " + std::to_string(n) + " bytes, the base64 data holds " +
                                    std::to_string(got));
      const char c = d[pos_++];
      if (std::isspace(static_cast<unsigned char>(c))) continue;
      if (c == '=') {
        acc_ = 0, bits_ = 0;
        continue;
      }
      const int v = table[static_cast<unsigned char>(c)];
      if (v < 0) src_.fail_at_byte(pos_ - 1, "invalid base64 character '" + shown(std::string_view(&c, 1)) + "'");
      acc_ = (acc_ << 6) | static_cast<unsigned>(v);
      bits_ += 6;
      if (bits_ >= 8) {
        bits_ -= 8;
        out.push_back(static_cast<unsigned char>((acc_ >> bits_) & 0xFF));
        ++got;
      }
    }
  }
  std::size_t left() const override { return (end_ - pos_) / 4 * 3 + 3; }

 private:
  const MeshSource& src_;
  std::size_t pos_, end_;
  unsigned acc_ = 0;
  int bits_ = 0;
};

std::size_t type_size(const std::string& t) {
  if (t == "Float64" || t == "Int64" || t == "UInt64") return 8;
  if (t == "Float32" || t == "Int32" || t == "UInt32") return 4;
  if (t == "Int16" || t == "UInt16") return 2;
  if (t == "Int8" || t == "UInt8") return 1;
  return 0;
}

// Values of one array: reals for Float32/64, integers for the integer types.
struct Values {
  bool integer = false;
  std::vector<double> real;
  std::vector<int64_t> whole;
  std::size_t size() const { return integer ? whole.size() : real.size(); }
  double at(std::size_t i) const { return integer ? static_cast<double>(whole[i]) : real[i]; }
};

// One DataArray and how to reach its values.
struct ArrayRef {
  const Tag* tag = nullptr;
  std::string name, type, format;
  std::size_t components = 1;
};

struct VtuReader {
  const MeshSource& src;
  XmlScan xml;
  std::size_t header_bytes = 4;  // UInt32 or UInt64 size headers
  bool compressed = false;

  [[noreturn]] void fail_at(const Tag& t, const std::string& what) const { src.fail_at_line(t.offset, what); }

  uint64_t header_value(const std::vector<unsigned char>& b, std::size_t i) const {
    uint64_t v = 0;
    std::memcpy(&v, b.data() + i * header_bytes, header_bytes);
    return v;
  }

  // Inflates one zlib block of `compressed_bytes` to exactly `size` bytes appended to out.
  void inflate_block(ByteSource& in, uint64_t compressed_bytes, uint64_t size, std::vector<unsigned char>& out,
                     const std::string& what) {
    if (compressed_bytes > in.left())
      src.fail(what + ": a compressed block of " + std::to_string(compressed_bytes) + " bytes is longer than the data left (" +
               std::to_string(in.left()) + " bytes)");
    std::vector<unsigned char> z;
    in.read(static_cast<std::size_t>(compressed_bytes), z, what);
    z_stream s{};
    if (inflateInit(&s) != Z_OK) hewmesh::fail(ErrorKind::Internal, "zlib: inflateInit failed");
    s.next_in = z.data();
    s.avail_in = static_cast<uInt>(z.size());
    unsigned char chunk[1 << 16];
    const std::size_t start = out.size();
    int rc = Z_OK;
    while (rc == Z_OK) {
      s.next_out = chunk;
      s.avail_out = sizeof chunk;
      rc = inflate(&s, Z_NO_FLUSH);
      const std::size_t have = sizeof chunk - s.avail_out;
      if (out.size() - start + have > size) rc = Z_DATA_ERROR;
      else out.insert(out.end(), chunk, chunk + have);
      if (rc == Z_BUF_ERROR || (rc == Z_OK && have == 0 && s.avail_in == 0)) rc = Z_DATA_ERROR;
    }
    inflateEnd(&s);
    if (rc != Z_STREAM_END || out.size() - start != size)
      src.fail(what + ": corrupt zlib block (expected " + std::to_string(size) + " bytes when inflated)");
  }

  // The array's bytes: a size header then the data, or the compressed block table then the blocks.
  std::vector<unsigned char> bytes(ByteSource& in, uint64_t expected, const std::string& what) {
    std::vector<unsigned char> h, out;
    in.read(header_bytes, h, what + " size header");
    if (!compressed) {
      const uint64_t n = header_value(h, 0);
      if (n != expected)
        src.fail(what + " holds " + std::to_string(n) + " bytes, expected " + std::to_string(expected));
      in.read(static_cast<std::size_t>(n), out, what);
      return out;
    }
    const uint64_t blocks = header_value(h, 0);
    if (blocks > in.left() / header_bytes) src.fail(what + ": " + std::to_string(blocks) + " compressed blocks do not fit in the file");
    in.read(static_cast<std::size_t>(2 + blocks) * header_bytes, h, what + " block table");
    const uint64_t block = header_value(h, 1), last = header_value(h, 2);
    uint64_t total = 0;
    const bool overflow = blocks > 0 && (__builtin_mul_overflow(blocks - 1, block, &total) ||
                                         __builtin_add_overflow(total, last ? last : block, &total));
    if (overflow || total != expected || (blocks > 0 && last > block))
      src.fail(what + ": compressed blocks hold " + (overflow ? std::string("more than 2^64") : std::to_string(total)) +
               " bytes, expected " + std::to_string(expected));
    for (uint64_t b = 0; b < blocks; ++b)
      inflate_block(in, header_value(h, 3 + b), b + 1 == blocks && last ? last : block, out, what);
    return out;
  }

  Values decode(const std::vector<unsigned char>& b, const ArrayRef& a, std::size_t count) const {
    const std::size_t size = type_size(a.type);
    Values v;
    v.integer = a.type.find("Int") != std::string::npos;
    (v.integer ? v.whole.resize(count) : v.real.resize(count));
    for (std::size_t i = 0; i < count; ++i) {
      const unsigned char* p = b.data() + i * size;
      auto get = [&](auto x) {
        std::memcpy(&x, p, sizeof x);
        return x;
      };
      if (a.type == "Float64") v.real[i] = get(double{});
      else if (a.type == "Float32") v.real[i] = get(float{});
      else if (a.type == "UInt64") {
        const uint64_t u = get(uint64_t{});
        if (u > static_cast<uint64_t>(INT64_MAX)) fail_at(*a.tag, "DataArray '" + a.name + "' holds " + std::to_string(u) + ", above 2^63-1");
        v.whole[i] = static_cast<int64_t>(u);
      } else if (a.type == "Int64") v.whole[i] = get(int64_t{});
      else if (a.type == "Int32") v.whole[i] = get(int32_t{});
      else if (a.type == "UInt32") v.whole[i] = get(uint32_t{});
      else if (a.type == "Int16") v.whole[i] = get(int16_t{});
      else if (a.type == "UInt16") v.whole[i] = get(uint16_t{});
      else if (a.type == "Int8") v.whole[i] = get(int8_t{});
      else v.whole[i] = get(uint8_t{});
    }
    return v;
  }

  Values ascii(const ArrayRef& a, std::size_t count) const {
    Values v;
    v.integer = a.type.find("Int") != std::string::npos;
    Tokens tok(src, a.tag->body_begin, a.tag->body_end);
    const std::string what = "a value of DataArray '" + a.name + "'";
    for (std::string_view w = tok.next(); !w.empty(); w = tok.next()) {
      if (v.size() == count) tok.fail("DataArray '" + a.name + "' has more than the " + std::to_string(count) + " values expected");
      int64_t i = 0;
      double d = 0;
      if (v.integer ? !parse_integer(w, i) : !parse_real(w, d))
        tok.fail("expected " + what + " (" + (v.integer ? "an integer" : "a finite number") + "), found '" + shown(w) + "'");
      v.integer ? v.whole.push_back(i) : v.real.push_back(d);
    }
    if (v.size() != count)
      fail_at(*a.tag, "DataArray '" + a.name + "' has " + std::to_string(v.size()) + " values, expected " + std::to_string(count));
    return v;
  }

  // The values of array a, which must hold `count` of them.
  Values values(const ArrayRef& a, std::size_t count) {
    const std::size_t size = type_size(a.type);
    if (!size) fail_at(*a.tag, "DataArray '" + a.name + "' has unknown type '" + shown(a.type) + "'");
    if (a.format == "ascii") return ascii(a, count);
    const std::string what = "DataArray '" + a.name + "'";
    uint64_t expected = 0;
    if (__builtin_mul_overflow(static_cast<uint64_t>(count), size, &expected)) fail_at(*a.tag, what + " is too large");
    std::vector<unsigned char> b;
    if (a.format == "binary") {
      Base64Source in(src, a.tag->body_begin, a.tag->body_end);
      b = bytes(in, expected, what + " (line " + std::to_string(src.line_of(a.tag->offset)) + ")");
    } else if (a.format == "appended") {
      if (!xml.appended_begin) fail_at(*a.tag, what + " is appended but the file has no AppendedData");
      int64_t offset = 0;
      if (!parse_integer(a.tag->attr("offset").value_or(""), offset) || offset < 0 ||
          static_cast<uint64_t>(offset) > xml.appended_end - xml.appended_begin)
        fail_at(*a.tag, what + " has offset '" + shown(a.tag->attr("offset").value_or("")) +
                            "', expected a position within the appended data");
      const std::size_t at = xml.appended_begin + static_cast<std::size_t>(offset);
      const std::string where = what + " (appended, byte " + std::to_string(at) + ")";
      if (xml.appended_encoding == "raw") {
        RawSource in(src, at, xml.appended_end);
        b = bytes(in, expected, where);
      } else if (xml.appended_encoding == "base64") {
        Base64Source in(src, at, xml.appended_end);
        b = bytes(in, expected, where);
      } else {
        src.fail_at_line(xml.appended_offset, "AppendedData encoding '" + shown(xml.appended_encoding) + "', expected raw or base64");
      }
    } else {
      fail_at(*a.tag, what + " has format '" + shown(a.format) + "', expected ascii, binary or appended");
    }
    return decode(b, a, count);
  }

  ArrayRef ref(const Tag& t) const {
    ArrayRef a;
    a.tag = &t;
    a.name = t.parent == "Points" ? "Points" : t.attr("Name").value_or("");
    a.type = t.attr("type").value_or("");
    a.format = t.attr("format").value_or("");
    if (auto c = t.attr("NumberOfComponents")) {
      int64_t n = 0;
      if (!parse_integer(*c, n) || n < 1 || n > 64) fail_at(t, "DataArray '" + a.name + "' NumberOfComponents '" + shown(*c) + "', expected 1..64");
      a.components = static_cast<std::size_t>(n);
    }
    return a;
  }
};

int64_t piece_count(const MeshSource& src, const Tag& piece, const char* attr) {
  const auto s = piece.attr(attr);
  if (!s) src.fail_at_line(piece.offset, std::string("<Piece> has no ") + attr);
  int64_t n = 0;
  if (!parse_integer(*s, n) || n < 0 || n > INT32_MAX)
    src.fail_at_line(piece.offset, std::string("<Piece> ") + attr + "=\"" + shown(*s) + "\", expected an integer 0..2147483647");
  return n;
}

void check_header(const MeshSource& src, const Tag& vtk, VtuReader& r) {
  if (vtk.attr("type").value_or("") != "UnstructuredGrid")
    src.fail_at_line(vtk.offset, "VTK file type '" + shown(vtk.attr("type").value_or("")) + "', expected UnstructuredGrid");
  const std::string order = vtk.attr("byte_order").value_or("LittleEndian");
  if (order == "BigEndian") src.unsupported("big-endian VTU is not supported");
  if (order != "LittleEndian") src.fail_at_line(vtk.offset, "byte_order '" + shown(order) + "', expected LittleEndian");
  const std::string header = vtk.attr("header_type").value_or("UInt32");
  if (header != "UInt32" && header != "UInt64")
    src.fail_at_line(vtk.offset, "header_type '" + shown(header) + "', expected UInt32 or UInt64");
  r.header_bytes = header == "UInt64" ? 8 : 4;
  if (auto c = vtk.attr("compressor")) {
    if (*c == "vtkZLibDataCompressor") r.compressed = true;
    else if (!c->empty()) src.unsupported("VTU compressor " + shown(*c) + " is not supported; expected vtkZLibDataCompressor or none");
  }
}

// The cell kind from the `types` array: 4 or 8 nodes (0 when there are no cells).
int cell_kind(const MeshSource& src, const Tag& at, const Values& types) {
  int nodes = 0;
  for (std::size_t c = 0; c < types.size(); ++c) {
    const int64_t k = types.whole[c];
    const int n = k == 10 ? 4 : k == 12 ? 8 : 0;
    if (n == 0 || (nodes && n != nodes))
      src.fail_at_line(at.offset, "cell " + std::to_string(c) + " is VTK type " + std::to_string(k) +
                                      (nodes ? ", after cells of type " + std::to_string(nodes == 4 ? 10 : 12) : "") +
                                      "; expected tetrahedra (10) only or hexahedra (12) only");
    nodes = n;
  }
  return nodes;
}

// The elements that matter, found among the tags.
struct Layout {
  const Tag *vtk = nullptr, *piece = nullptr, *points = nullptr;
  std::map<std::string, const Tag*> cells, cell_data;  // DataArrays by Name
};

Layout layout(const MeshSource& src, const XmlScan& xml) {
  Layout l;
  for (const Tag& t : xml.tags) {
    if (t.name == "VTKFile" && !l.vtk) {
      l.vtk = &t;
    } else if (t.name == "Piece") {
      if (l.piece) src.unsupported("line " + std::to_string(src.line_of(t.offset)) + ": several Pieces are not supported");
      l.piece = &t;
    } else if (t.name == "DataArray") {
      const std::string name = t.attr("Name").value_or("");
      auto put = [&](std::map<std::string, const Tag*>& into) {
        if (!into.emplace(name, &t).second)
          src.fail_at_line(t.offset, "a second DataArray '" + shown(name) + "' in <" + t.parent + ">");
      };
      if (t.parent == "Points") {
        if (l.points) src.fail_at_line(t.offset, "a second DataArray in <Points>");
        l.points = &t;
      } else if (t.parent == "Cells") {
        put(l.cells);
      } else if (t.parent == "CellData") {
        put(l.cell_data);
      }
    }
  }
  if (!l.vtk) src.fail("not a VTK XML file (no <VTKFile> element)");
  return l;
}

std::vector<Eigen::Vector3d> points(VtuReader& r, const Tag& tag, std::size_t np) {
  const ArrayRef a = r.ref(tag);
  if (a.components != 3) r.fail_at(tag, "Points have " + std::to_string(a.components) + " components, expected 3");
  if (a.type != "Float32" && a.type != "Float64") r.fail_at(tag, "Points of type '" + shown(a.type) + "', expected Float32 or Float64");
  const Values p = r.values(a, 3 * np);
  std::vector<Eigen::Vector3d> v(np);
  for (std::size_t i = 0; i < np; ++i) {
    v[i] = {p.real[3 * i], p.real[3 * i + 1], p.real[3 * i + 2]};
    if (!v[i].allFinite()) r.fail_at(tag, "point " + std::to_string(i) + " has a non-finite coordinate");
  }
  return v;
}

Values integers(VtuReader& r, const Tag& tag, std::size_t count) {
  const ArrayRef a = r.ref(tag);
  Values v = r.values(a, count);
  if (!v.integer) r.fail_at(tag, "DataArray '" + a.name + "' is " + a.type + ", expected an integer type");
  return v;
}

// types, offsets and connectivity of nc cells into t.
void cells(VtuReader& r, const Layout& l, std::size_t np, std::size_t nc, CellTable& t) {
  auto need = [&](const char* name) -> const Tag& {
    auto it = l.cells.find(name);
    if (it == l.cells.end()) r.fail_at(*l.piece, std::string("no DataArray '") + name + "' in <Cells>");
    return *it->second;
  };
  const Tag& types = need("types");
  t.nodes = cell_kind(r.src, types, integers(r, types, nc));
  const auto n = static_cast<std::size_t>(t.nodes);
  const Tag& offsets_tag = need("offsets");
  const Values offsets = integers(r, offsets_tag, nc);
  for (std::size_t c = 0; c < nc; ++c)
    if (offsets.whole[c] != static_cast<int64_t>(n * (c + 1)))
      r.fail_at(offsets_tag, "cell " + std::to_string(c) + " has offset " + std::to_string(offsets.whole[c]) + ", expected " +
                                 std::to_string(n * (c + 1)) + " for cells of " + std::to_string(n) + " points");
  const Tag& conn_tag = need("connectivity");
  const Values conn = integers(r, conn_tag, n * nc);
  t.index.resize(n * nc);
  for (std::size_t i = 0; i < n * nc; ++i) {
    const int64_t v = conn.whole[i];
    if (v < 0 || static_cast<uint64_t>(v) >= np)
      r.fail_at(conn_tag, "cell " + std::to_string(i / n) + " has point index " + std::to_string(v) + ", expected 0.." +
                              std::to_string(static_cast<int64_t>(np) - 1));
    t.index[i] = static_cast<int32_t>(v);
  }
}

// The first of the material arrays present, else 0 for every cell.
std::vector<uint16_t> materials(VtuReader& r, const Layout& l, std::size_t nc) {
  std::vector<uint16_t> out(nc, 0);
  for (const char* name : {"material", "medit:ref", "gmsh:physical"}) {
    auto it = l.cell_data.find(name);
    if (it == l.cell_data.end()) continue;
    const Values m = r.values(r.ref(*it->second), nc);
    for (std::size_t c = 0; c < nc; ++c) {
      const double v = m.at(c);
      const bool background = std::string_view(name) == "gmsh:physical" && v == 65536;
      if (!background && !(v >= 0 && v <= 65535 && v == static_cast<double>(static_cast<int64_t>(v))))
        r.fail_at(*it->second, "cell " + std::to_string(c) + " has " + name + " " + fmt::format("{}", v) +
                                   ", expected a material label 0..65535");
      out[c] = background ? 0 : static_cast<uint16_t>(v);
    }
    break;
  }
  return out;
}

}  // namespace

CellTable read_vtu(const MeshSource& src) {
  VtuReader r{src, XmlScan{src, {}, 0, 0, {}, 0}};
  r.xml.run();
  const Layout l = layout(src, r.xml);
  check_header(src, *l.vtk, r);
  if (!l.piece) src.fail("no <Piece> element");
  const auto np = static_cast<std::size_t>(piece_count(src, *l.piece, "NumberOfPoints"));
  const auto nc = static_cast<std::size_t>(piece_count(src, *l.piece, "NumberOfCells"));
  CellTable t;
  if (!l.points && np > 0) r.fail_at(*l.piece, "no <Points> DataArray");
  if (l.points) t.vertices = points(r, *l.points, np);
  if (nc == 0) return t;
  cells(r, l, np, nc, t);
  t.materials = materials(r, l, nc);
  return t;
}

}  // namespace hewmesh::io::detail
