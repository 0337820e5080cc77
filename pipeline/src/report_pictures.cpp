// report.html's pictures, each with a legend in the colours its renderer used.
#include <hewmesh/picture/quality_colour.h>

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "html_text.h"
#include "report_sections.h"
#include "svg_plot.h"

using json = nlohmann::json;

namespace hewmesh::pipeline::report {

namespace {

// What a picture shows, by the file names the pipeline's picture writers use.
enum class Legend { None, Labels, Materials, Dihedral, ScaledJacobian };

Legend legend_of(const std::string& file) {
  if (file.rfind("labels_", 0) == 0) return Legend::Labels;
  if (file == "tet_cut.png") return Legend::Materials;
  if (file == "tet_dihedral.png") return Legend::Dihedral;
  if (file == "hex_scaled_jacobian.png") return Legend::ScaledJacobian;
  return Legend::None;
}

std::string tissue_legend(const Model& m, bool labels) {
  std::string o = "<ul class=\"legend-list\">";
  for (const Tissue& t : m.tissues) {
    if (t.label == 0) {
      if (labels) o += "<li><span class=\"swatch none\"></span>" + html::escape(t.name) + ": the image's grey levels</li>";
      continue;
    }
    o += fmt::format("<li><span class=\"swatch\" style=\"background:{}\"></span>{} <small>{} mL</small></li>", html::escape(t.colour),
                     html::escape(t.name), html::fixed(t.volume_ml, 4, 1));
  }
  return o + "</ul>";
}

// A horizontal colour bar of picture::quality_colour from lo (red) to hi (blue), with ticks and a bound.
std::string colour_scale(const std::string& id, double lo, double hi, const std::vector<double>& ticks, double bound,
                         const std::string& unit, const std::string& caption) {
  constexpr double kW = 300, kX0 = 10, kX1 = 290;
  auto px = [&](double v) { return kX0 + (v - lo) / (hi - lo) * (kX1 - kX0); };
  std::string o = fmt::format("<svg class=\"legend-scale\" viewBox=\"0 0 {} 58\" role=\"img\" aria-label=\"{}\"><defs><linearGradient id=\"{}\">", kW,
                              html::escape(caption), id);
  constexpr int kStops = 32;
  for (int i = 0; i <= kStops; ++i) {
    const auto c = picture::quality_colour(static_cast<double>(i) / kStops);
    o += fmt::format("<stop offset=\"{:.4f}\" stop-color=\"{}\"/>", static_cast<double>(i) / kStops,
                     html::hex_colour(static_cast<int>(std::lround(c[0] * 255)), static_cast<int>(std::lround(c[1] * 255)),
                                      static_cast<int>(std::lround(c[2] * 255))));
  }
  o += fmt::format("</linearGradient></defs><rect x=\"{}\" y=\"8\" width=\"{}\" height=\"16\" fill=\"url(#{})\"/>", kX0, kX1 - kX0, id);
  for (double t : ticks)
    o += fmt::format("<line class=\"tickmark\" x1=\"{0:.1f}\" x2=\"{0:.1f}\" y1=\"24\" y2=\"29\"/><text class=\"tick\" x=\"{0:.1f}\" y=\"41\" "
                     "text-anchor=\"middle\">{1}</text>",
                     px(t), html::escape(html::trimmed(t, 1) + unit));
  o += fmt::format("<line class=\"bound\" x1=\"{0:.1f}\" x2=\"{0:.1f}\" y1=\"4\" y2=\"28\"/><text class=\"bound-text\" x=\"{0:.1f}\" y=\"55\" "
                   "text-anchor=\"middle\">bound {1}</text>",
                   px(bound), html::escape(html::trimmed(bound) + unit));
  return o + "</svg>";
}

std::string legend_html(Legend kind, const Model& m, const QualityBounds& b) {
  switch (kind) {
    case Legend::Labels: return "<div class=\"legend\"><p>Labels over the image, blended:</p>" + tissue_legend(m, true) + "</div>";
    case Legend::Materials: return "<div class=\"legend\"><p>Tets by tissue:</p>" + tissue_legend(m, false) + "</div>";
    case Legend::Dihedral: {
      const double regular = std::acos(1.0 / 3) * 180 / std::numbers::pi;  // the regular tet's dihedral angle
      return "<div class=\"legend\"><p>Each tet by its smallest dihedral angle (red 0°, blue " + html::trimmed(regular, 1) +
             "°, the regular tet's):</p>" + colour_scale("scale-dihedral", 0, regular, {0, 10, 20, 30, 40, 50, 60, regular}, b.min_dihedral, "°",
                                                         "colour scale: smallest dihedral angle, degrees") +
             "</div>";
    }
    case Legend::ScaledJacobian:
      return "<div class=\"legend\"><p>Each hex by its scaled Jacobian (red 0, blue 1, a cube):</p>" +
             colour_scale("scale-sj", 0, 1, {0, 0.2, 0.4, 0.6, 0.8, 1}, b.scaled_jacobian, "", "colour scale: scaled Jacobian") + "</div>";
    case Legend::None: break;
  }
  return "";
}

}  // namespace

std::string pictures_section(const Model& m, const json& r, const std::filesystem::path& dir) {
  const json& pics = at(r, {"pictures"});
  std::string o = "<section id=\"pictures\"><h2>Pictures</h2>\n";
  if (!pics.is_array() || pics.empty()) return o + "<p>No pictures were made.</p></section>\n";
  const QualityBounds b = pipeline_bounds();
  o += "<div class=\"pictures\">\n";
  for (const json& p : pics) {
    const std::string file = p.value("file", ""), caption = p.value("caption", "");
    const bool present = std::filesystem::exists(dir / file);
    o += "<figure class=\"pic\">";
    if (present) o += "<img src=\"" + html::escape(file) + "\" alt=\"" + html::escape(caption) + "\" loading=\"lazy\">";
    else o += "<p class=\"missing\">" + html::escape(file) + " is missing from this folder.</p>";
    o += "<figcaption>" + html::escape(caption) + " <small><code>" + html::escape(file) + "</code></small></figcaption>";
    o += legend_html(legend_of(file), m, b) + "</figure>\n";
  }
  return o + "</div>\n</section>\n";
}

}  // namespace hewmesh::pipeline::report
