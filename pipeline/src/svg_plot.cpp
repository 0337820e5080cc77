#include "svg_plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "html_text.h"

namespace hewmesh::pipeline::svg {

namespace {

constexpr double kHeight = 300;  // line plots and histograms
constexpr double kLeft = 62, kRight = 14, kTop = 44, kBottom = 46;
constexpr const char* kMinus = "\u2212";

std::string num(double v) { return fmt::format("{:.1f}", v); }

// A stable id for the <defs> of one plot (pages hold several plots).
std::string plot_id(const std::string& key) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : key) h = (h ^ c) * 1099511628211ull;
  return fmt::format("p{:08x}", static_cast<uint32_t>(h ^ (h >> 32)));
}

// One axis's data range [lo, hi] and ticks, from the axis's fixed ends or the data rounded out.
struct Scale {
  double lo = 0, hi = 1;
  Ticks ticks;
  double largest = 1;
};

Scale make_scale(const Axis& a, double data_lo, double data_hi, int tick_count) {
  if (!(data_lo <= data_hi)) data_lo = 0, data_hi = 1;
  if (a.include_zero) data_lo = std::min(data_lo, 0.0), data_hi = std::max(data_hi, 0.0);
  if (a.lo) data_lo = *a.lo;
  if (a.hi) data_hi = *a.hi;
  Scale s;
  s.ticks = nice_ticks(data_lo, data_hi, tick_count);
  const double step = s.ticks.step;
  s.lo = a.lo ? *a.lo : std::floor(data_lo / step + 1e-9) * step;
  s.hi = a.hi ? *a.hi : std::ceil(data_hi / step - 1e-9) * step;
  if (s.hi <= s.lo) s.hi = s.lo + step;
  s.ticks = nice_ticks(s.lo, s.hi, tick_count);
  s.largest = std::max(std::abs(s.lo), std::abs(s.hi));
  return s;
}

// The plotting box in viewBox pixels and the two scales.
struct Frame {
  double x0, x1, y0, y1;  // left, right, top, bottom
  Scale sx, sy;
  double px(double x) const { return x0 + (x - sx.lo) / (sx.hi - sx.lo) * (x1 - x0); }
  double py(double y) const { return y1 - (y - sy.lo) / (sy.hi - sy.lo) * (y1 - y0); }
};

std::string open_svg(double width, double height, const std::string& aria, std::size_t points) {
  return fmt::format("<svg class=\"plot\" viewBox=\"0 0 {} {}\" role=\"img\" aria-label=\"{}\" data-points=\"{}\">"
                     "<title>{}</title>\n",
                     num(width), num(height), html::escape(aria), points, html::escape(aria));
}

std::string text(double x, double y, const std::string& s, const char* anchor = "middle", const char* cls = "tick") {
  return fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"{}\" class=\"{}\">{}</text>", num(x), num(y), anchor, cls,
                     html::escape(s));
}

// Grid lines, ticks and labels of both axes; the x axis's labels under the box, the y axis's left of it.
std::string axes(const Frame& f, const Axis& ax, const Axis& ay) {
  std::string o = "<g class=\"axes\">";
  for (double v : f.sy.ticks.values) {
    const double y = f.py(v);
    o += fmt::format("<line class=\"grid\" x1=\"{}\" x2=\"{}\" y1=\"{}\" y2=\"{}\"/>", num(f.x0), num(f.x1), num(y), num(y));
    o += text(f.x0 - 6, y + 4, tick_label(v, f.sy.ticks.step, f.sy.largest), "end");
  }
  for (double v : f.sx.ticks.values) {
    const double x = f.px(v);
    o += fmt::format("<line class=\"tickmark\" x1=\"{}\" x2=\"{}\" y1=\"{}\" y2=\"{}\"/>", num(x), num(x), num(f.y1), num(f.y1 + 4));
    o += text(x, f.y1 + 17, tick_label(v, f.sx.ticks.step, f.sx.largest));
  }
  o += fmt::format("<line class=\"axis\" x1=\"{}\" x2=\"{}\" y1=\"{}\" y2=\"{}\"/>", num(f.x0), num(f.x1), num(f.y1), num(f.y1));
  o += fmt::format("<line class=\"axis\" x1=\"{}\" x2=\"{}\" y1=\"{}\" y2=\"{}\"/>", num(f.x0), num(f.x0), num(f.y0), num(f.y1));
  o += text((f.x0 + f.x1) / 2, f.y1 + 36, ax.label, "middle", "label");
  if (!ay.label.empty())
    o += fmt::format("<text class=\"label\" text-anchor=\"middle\" transform=\"translate(13 {}) rotate(-90)\">{}</text>",
                     num((f.y0 + f.y1) / 2), html::escape(ay.label));
  return o + "</g>\n";
}

// Swatches and names in one row from x at the top of the plot.
std::string legend(const std::vector<LegendEntry>& entries, double x, double y, const std::string& hatch_id) {
  if (entries.size() < 2 && !(entries.size() == 1 && entries[0].hatched)) return {};
  std::string o = "<g class=\"legend\">";
  for (const LegendEntry& e : entries) {
    o += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"12\" height=\"12\" rx=\"2\" fill=\"{}\"/>", num(x), num(y - 10),
                     e.hatched ? "url(#" + hatch_id + ")" : html::escape(e.colour));
    o += text(x + 16, y, e.name, "start", "legend-text");
    x += 16 + 7.0 * static_cast<double>(e.name.size()) + 18;
  }
  return o + "</g>\n";
}

std::string markers(const Frame& f, const std::vector<Marker>& ms) {
  std::string o;
  for (const Marker& m : ms) {
    if (m.x < f.sx.lo || m.x > f.sx.hi) continue;
    const double x = f.px(m.x);
    o += fmt::format("<line class=\"bound\" x1=\"{}\" x2=\"{}\" y1=\"{}\" y2=\"{}\"/>", num(x), num(x), num(f.y0 - 4), num(f.y1));
    o += text(x, f.y0 - 7, m.label, "middle", "bound-text");
  }
  return o;
}

std::string empty_note(const Frame& f) { return text((f.x0 + f.x1) / 2, (f.y0 + f.y1) / 2, "no data", "middle", "label"); }

}  // namespace

Ticks nice_ticks(double lo, double hi, int count) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0, hi = 1;
  if (hi < lo) std::swap(lo, hi);
  if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) {
    const double pad = lo == 0 ? 1 : std::abs(lo) * 0.1;
    lo -= pad, hi += pad;
  }
  const double raw = (hi - lo) / std::max(1, count);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  Ticks t;
  t.step = (f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10) * mag;
  for (double v = std::ceil(lo / t.step - 1e-9) * t.step; v <= hi + t.step * 1e-9; v += t.step)
    t.values.push_back(std::abs(v) < t.step * 1e-9 ? 0.0 : v);
  return t;
}

std::string tick_label(double v, double step, double largest) {
  double scale = 1;
  const char* suffix = "";
  if (largest >= 1e6) scale = 1e6, suffix = "M";
  else if (largest >= 1e4) scale = 1e3, suffix = "k";
  const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step / scale) - 1e-9)));
  std::string s = fmt::format("{:.{}f}", std::abs(v) / scale, decimals);
  const bool zero = s.find_first_not_of("0.") == std::string::npos;
  return (v < 0 && !zero ? kMinus : "") + s + (zero ? "" : suffix);
}

std::string line_plot(const LinePlot& p) {
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo;
  std::size_t points = 0;
  for (const Line& l : p.lines)
    for (std::size_t i = 0; i < std::min(l.x.size(), l.y.size()); ++i) {
      if (!std::isfinite(l.x[i]) || !std::isfinite(l.y[i])) continue;
      xlo = std::min(xlo, l.x[i]), xhi = std::max(xhi, l.x[i]), ylo = std::min(ylo, l.y[i]), yhi = std::max(yhi, l.y[i]);
      ++points;
    }
  const double width = 520;
  const double top = p.lines.size() > 1 ? kTop : 16;  // room for a legend
  Frame f{kLeft, width - kRight, top, kHeight - kBottom, make_scale(p.x, xlo, xhi, 6), make_scale(p.y, ylo, yhi, 5)};
  std::string o = open_svg(width, kHeight, p.aria_label, points) + axes(f, p.x, p.y);
  std::vector<LegendEntry> entries;
  for (const Line& l : p.lines) {
    entries.push_back({l.name, l.colour});
    std::string d;
    for (std::size_t i = 0; i < std::min(l.x.size(), l.y.size()); ++i)
      if (std::isfinite(l.x[i]) && std::isfinite(l.y[i])) d += fmt::format("{}{} {} ", d.empty() ? "M" : "L", num(f.px(l.x[i])), num(f.py(l.y[i])));
    if (d.empty()) continue;
    o += fmt::format("<path class=\"series\" d=\"{}\" stroke=\"{}\"{}/>", d, html::escape(l.colour),
                     l.dashed ? " stroke-dasharray=\"5 3\"" : "");
    if (l.x.size() <= 60)
      for (std::size_t i = 0; i < std::min(l.x.size(), l.y.size()); ++i)
        if (std::isfinite(l.x[i]) && std::isfinite(l.y[i]))
          o += fmt::format("<circle cx=\"{}\" cy=\"{}\" r=\"2.5\" fill=\"{}\"/>", num(f.px(l.x[i])), num(f.py(l.y[i])), html::escape(l.colour));
  }
  if (points == 0) o += empty_note(f);
  return o + legend(entries, f.x0 + 4, 16, "") + "</svg>\n";
}

std::string histogram_plot(const HistogramPlot& p) {
  std::size_t points = 0;
  double yhi = 0;
  const std::size_t bins = p.edges.size() > 1 ? p.edges.size() - 1 : 0;
  for (const HistogramSeries& s : p.series)
    for (std::size_t i = 0; i < std::min(bins, s.counts.size()); ++i) yhi = std::max(yhi, s.counts[i]), ++points;
  const double width = 520;
  Axis ay = p.y;
  ay.include_zero = true;
  const double xlo = bins ? p.edges.front() : 0, xhi = bins ? p.edges.back() : 1;
  Axis ax = p.x;
  if (!ax.lo) ax.lo = xlo;
  if (!ax.hi) ax.hi = xhi;
  Frame f{kLeft, width - kRight, kTop, kHeight - kBottom, make_scale(ax, xlo, xhi, 6), make_scale(ay, 0, yhi > 0 ? yhi : 1, 5)};
  std::string o = open_svg(width, kHeight, p.aria_label, points) + axes(f, ax, ay);
  std::vector<LegendEntry> entries;
  for (std::size_t k = 0; k < p.series.size(); ++k) {
    const HistogramSeries& s = p.series[k];
    entries.push_back({s.name, s.colour});
    const std::size_t n = std::min(bins, s.counts.size());
    if (n == 0) continue;
    std::string d = fmt::format("M{} {} ", num(f.px(p.edges[0])), num(f.py(0)));
    for (std::size_t i = 0; i < n; ++i)
      d += fmt::format("L{} {} L{} {} ", num(f.px(p.edges[i])), num(f.py(s.counts[i])), num(f.px(p.edges[i + 1])), num(f.py(s.counts[i])));
    d += fmt::format("L{} {}", num(f.px(p.edges[n])), num(f.py(0)));
    const bool last = k + 1 == p.series.size();
    o += fmt::format("<path class=\"series{}\" d=\"{}\" stroke=\"{}\" fill=\"{}\"/>", last ? " filled" : "", d, html::escape(s.colour),
                     last ? html::escape(s.colour) : "none");
  }
  o += markers(f, p.bounds);
  if (points == 0) o += empty_note(f);
  return o + legend(entries, f.x0 + 4, 16, "") + "</svg>\n";
}

std::string bar_chart(const BarChart& c) {
  constexpr double kLane = 15, kRowGap = 9;
  const double kTopPad = c.legend.empty() || c.markers.empty() ? 30 : 44;
  std::size_t longest = 4, points = 0;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, lanes = 0;
  for (const BarRow& r : c.rows) {
    longest = std::max(longest, r.label.size());
    lanes += static_cast<double>(std::max<std::size_t>(1, r.spans.size()));
    for (const BarSpan& s : r.spans) lo = std::min({lo, s.from, s.to}), hi = std::max({hi, s.from, s.to}), ++points;
  }
  for (const Marker& m : c.markers) lo = std::min(lo, m.x), hi = std::max(hi, m.x);
  const double width = c.width, label_w = std::clamp(7.0 * static_cast<double>(longest) + 12, 50.0, 170.0);
  const double plot_h = lanes * kLane + static_cast<double>(c.rows.size()) * kRowGap;
  const double height = kTopPad + plot_h + kBottom;
  // Room right of the bars for their texts: the scale ends a little past the data.
  Axis ax = c.x;
  Scale sx = make_scale(ax, lo, hi, 5);
  if (!ax.hi) sx = make_scale(ax, lo, sx.lo + (hi - sx.lo) * 1.18, 5);
  Frame f{label_w, width - kRight, kTopPad, kTopPad + plot_h, sx, Scale{}};
  f.sy.lo = 0, f.sy.hi = 1;
  const std::string hatch = plot_id(c.aria_label);
  std::string o = open_svg(width, height, c.aria_label, points);
  o += fmt::format("<defs><pattern id=\"{}\" patternUnits=\"userSpaceOnUse\" width=\"6\" height=\"6\" patternTransform=\"rotate(45)\">"
                   "<rect width=\"6\" height=\"6\" fill=\"#f2b86c\"/><line x1=\"0\" y1=\"0\" x2=\"0\" y2=\"6\" stroke=\"#c9731a\" stroke-width=\"3\"/>"
                   "</pattern></defs>\n",
                   hatch);
  Axis none;
  o += axes(f, c.x, none);
  double y = f.y0 + kRowGap / 2;
  for (const BarRow& r : c.rows) {
    const double lanes_here = static_cast<double>(std::max<std::size_t>(1, r.spans.size()));
    o += text(label_w - 8, y + lanes_here * kLane / 2 + 4, r.label, "end", "row-label");
    for (const BarSpan& s : r.spans) {
      const double a = f.px(std::min(s.from, s.to)), b = f.px(std::max(s.from, s.to));
      const double w = std::max(1.0, b - a);
      o += fmt::format("<rect class=\"bar\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\">", num(a), num(y + 1.5), num(w),
                       num(kLane - 3), s.hatched ? "url(#" + hatch + ")" : html::escape(s.colour));
      if (!s.tooltip.empty()) o += "<title>" + html::escape(s.tooltip) + "</title>";
      o += "</rect>";
      const bool leftwards = s.to < s.from;
      if (!s.text.empty()) o += text(leftwards ? a - 4 : a + w + 4, y + kLane - 3.5, s.text, leftwards ? "end" : "start", "bar-text");
      y += kLane;
    }
    if (r.spans.empty()) y += kLane;
    y += kRowGap;
  }
  if (f.sx.lo < 0 && f.sx.hi > 0)
    o += fmt::format("<line class=\"axis\" x1=\"{}\" x2=\"{}\" y1=\"{}\" y2=\"{}\"/>", num(f.px(0)), num(f.px(0)), num(f.y0), num(f.y1));
  o += markers(f, c.markers);
  if (points == 0) o += empty_note(f);
  return o + legend(c.legend, f.x0, 16, hatch) + "</svg>\n";
}

}  // namespace hewmesh::pipeline::svg
