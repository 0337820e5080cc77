#include "html_text.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace hewmesh::pipeline::html {

namespace {
constexpr const char* kThinSpace = "\u202f";  // narrow no-break space
constexpr const char* kMinus = "\u2212";

// "1234567" -> "1 234 567" on the digits before any decimal point.
std::string group_thousands(const std::string& digits) {
  const std::size_t dot = digits.find('.');
  const std::string head = digits.substr(0, dot), tail = dot == std::string::npos ? "" : digits.substr(dot);
  std::string out;
  const std::size_t n = head.size();
  for (std::size_t i = 0; i < n; ++i) {
    out += head[i];
    const std::size_t left = n - 1 - i;
    if (left > 0 && left % 3 == 0) out += kThinSpace;
  }
  return out + tail;
}
}  // namespace

std::string escape(std::string_view s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      case '\'': o += "&#39;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string count(int64_t n) {
  const std::string digits = group_thousands(std::to_string(n < 0 ? -n : n));
  return n < 0 ? kMinus + digits : digits;
}

std::string fixed(double v, int significant, int max_decimals) {
  if (!std::isfinite(v)) return std::isnan(v) ? "–" : (v > 0 ? "∞" : kMinus + std::string("∞"));
  if (v == 0) return "0";
  const int magnitude = static_cast<int>(std::floor(std::log10(std::abs(v))));
  const int decimals = std::clamp(significant - 1 - magnitude, 0, max_decimals);
  std::string digits = fmt::format("{:.{}f}", std::abs(v), decimals);
  if (digits.find_first_not_of("0.") == std::string::npos) return "0";
  digits = group_thousands(digits);
  return v < 0 ? kMinus + digits : digits;
}

std::string trimmed(double v, int max_decimals) {
  if (!std::isfinite(v)) return fixed(v);
  std::string s = fmt::format("{:.{}f}", std::abs(v), max_decimals);
  if (s.find('.') != std::string::npos) {
    s.erase(s.find_last_not_of('0') + 1);
    if (s.back() == '.') s.pop_back();
  }
  if (s == "0") return s;
  return v < 0 ? kMinus + group_thousands(s) : group_thousands(s);
}

std::string seconds(double s) {
  if (!std::isfinite(s) || s < 0) return "–";
  if (s < 0.005) return "<\u00a00.01\u00a0s";
  if (s < 60) return fixed(s, s < 1 ? 2 : 3, 2) + "\u00a0s";
  const auto total = static_cast<int64_t>(std::lround(s));
  if (total < 3600) return fmt::format("{}\u00a0min {}\u00a0s", total / 60, total % 60);
  return fmt::format("{}\u00a0h {}\u00a0min", total / 3600, (total % 3600) / 60);
}

std::string signed_percent(double percent, int decimals) {
  if (!std::isfinite(percent)) return "–";
  std::string digits = fmt::format("{:.{}f}", std::abs(percent), decimals);
  const bool zero = digits.find_first_not_of("0.") == std::string::npos;
  return (zero ? "" : percent < 0 ? kMinus : "+") + digits + "%";
}

std::string value(const nlohmann::json& v, std::size_t max_items) {
  if (v.is_null()) return "–";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number_integer() || v.is_number_unsigned()) return count(v.get<int64_t>());
  if (v.is_number_float()) return fixed(v.get<double>(), 4);
  if (v.is_string()) return v.get<std::string>();
  if (v.is_array()) {
    if (v.empty()) return "none";
    if (v.size() == 2 && v[0].is_number() && v[1].is_number()) return value(v[0]) + " / " + value(v[1]);
    std::string out;
    const std::size_t shown = std::min(v.size(), max_items);
    for (std::size_t i = 0; i < shown; ++i) out += (i ? ", " : "") + (v[i].is_structured() ? std::string("…") : value(v[i]));
    if (shown < v.size()) out += fmt::format(", … ({} values)", v.size());
    return out;
  }
  return fmt::format("{} entries", v.size());
}

std::string hex_colour(int r, int g, int b) { return fmt::format("#{:02x}{:02x}{:02x}", r, g, b); }

}  // namespace hewmesh::pipeline::html
