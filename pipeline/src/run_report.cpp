#include <hewmesh/pipeline/run_report.h>

#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>

#include <fmt/format.h>
#include <zlib.h>

#include <fstream>
#include <sstream>
#include <vector>

namespace hewmesh::pipeline {

nlohmann::json file_checksum(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(ErrorKind::Io, file.string() + ": cannot read for its checksum");
  uLong crc = crc32(0L, Z_NULL, 0);
  std::vector<char> buf(1 << 20);
  uint64_t bytes = 0;
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    auto n = in.gcount();
    if (n <= 0) break;
    crc = crc32(crc, reinterpret_cast<const Bytef*>(buf.data()), static_cast<uInt>(n));
    bytes += static_cast<uint64_t>(n);
  }
  return {{"crc32", fmt::format("{:08x}", crc)}, {"bytes", bytes}};
}

namespace {

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string value_text(const nlohmann::json& v) {
  if (v.is_number_float()) return fmt::format("{:.6g}", v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

// A two-column table of an object's scalar members (arrays and objects are shown compactly).
void table(std::ostringstream& h, const nlohmann::json& obj) {
  h << "<table>\n";
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    std::string v = it->is_array() && it->size() > 12 ? fmt::format("[{} values]", it->size())
                    : it->is_object() ? it->dump()
                                      : value_text(*it);
    if (v.size() > 400) v = v.substr(0, 400) + " …";
    h << "<tr><th>" << escape(it.key()) << "</th><td>" << escape(v) << "</td></tr>\n";
  }
  h << "</table>\n";
}

}  // namespace

void write_report_html(const nlohmann::json& r, const std::filesystem::path& file) {
  std::ostringstream h;
  h << "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>hewmesh report</title>\n"
       "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
       "table{border-collapse:collapse;margin:0.5em 0 1.5em}th,td{border:1px solid #ccc;padding:3px 8px;"
       "text-align:left;font-size:90%}th{background:#f3f3f3}img{margin:4px;border:1px solid #ddd}</style>"
       "</head><body>\n";
  h << "<h1>hewmesh report</h1>\n";
  if (r.contains("input")) {
    h << "<h2>Input</h2>\n";
    table(h, r["input"]);
  }
  if (r.contains("totals")) {
    h << "<h2>Totals</h2>\n";
    table(h, r["totals"]);
  }
  if (r.contains("pictures")) {
    h << "<h2>Pictures</h2>\n<div>\n";
    for (const auto& p : r["pictures"])
      h << "<figure style=\"display:inline-block\"><img src=\"" << escape(p["file"].get<std::string>())
        << "\"><figcaption>" << escape(p["caption"].get<std::string>()) << "</figcaption></figure>\n";
    h << "</div>\n";
  }
  if (r.contains("stages"))
    for (auto it = r["stages"].begin(); it != r["stages"].end(); ++it) {
      h << "<h2>Stage: " << escape(it.key()) << "</h2>\n";
      table(h, *it);
    }
  if (r.contains("parameters")) {
    h << "<h2>Parameters</h2>\n";
    table(h, r["parameters"]);
  }
  h << "<p>hewmesh " << escape(r.value("version", std::string("?"))) << ", device "
    << escape(r.value("device", std::string("?"))) << "</p>\n</body></html>\n";
  std::string text = h.str();
  io::write_atomic(file, [&](std::ostream& out) { out << text; });
}

}  // namespace hewmesh::pipeline
