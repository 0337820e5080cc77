// report.html's plots: the segmentation's convergence, the quality histograms and the volumes.
#include <fmt/format.h>

#include "html_text.h"
#include "report_sections.h"
#include "svg_plot.h"

using json = nlohmann::json;

namespace hewmesh::pipeline::report {

namespace {

constexpr const char* kBefore = "#9aa3b2";
constexpr const char* kAfter = "#2f6fd0";
constexpr const char* kTet = "#2f6fd0";
constexpr const char* kHex = "#d9822b";

std::vector<double> numbers(const json& v) {
  std::vector<double> out;
  if (v.is_array())
    for (const json& e : v)
      if (e.is_number()) out.push_back(e.get<double>());
  return out;
}

std::vector<double> edges(double lo, double hi, std::size_t bins) {
  std::vector<double> e(bins + 1);
  for (std::size_t i = 0; i <= bins; ++i) e[i] = lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(bins);
  return e;
}

std::string figure(const std::string& id, const std::string& title, const std::string& svg, const std::string& note) {
  return fmt::format("<figure class=\"plot-figure\" id=\"{}\"><figcaption>{}</figcaption>{}{}</figure>\n", id, html::escape(title), svg,
                     note.empty() ? "" : "<p class=\"note\">" + note + "</p>");
}

std::string segmentation_plots(const json& r) {
  const json& s = at(r, {"stages", "segment"});
  const std::vector<double> energy = numbers(at(s, {"energy_history"})), changed = numbers(at(s, {"changed_history"}));
  if (energy.empty() && changed.empty()) return "";
  auto iterations = [](std::size_t n) {
    std::vector<double> x(n);
    for (std::size_t i = 0; i < n; ++i) x[i] = static_cast<double>(i + 1);
    return x;
  };
  svg::LinePlot e;
  e.aria_label = "segmentation energy per iteration";
  e.x.label = "iteration";
  e.y.label = "energy ([0, 1]² intensity units)";
  e.lines.push_back({"energy", kAfter, iterations(energy.size()), energy, false});
  svg::LinePlot c;
  c.aria_label = "voxels changed per iteration";
  c.x.label = "iteration";
  c.y.label = "voxels whose label changed";
  c.y.include_zero = true;
  c.lines.push_back({"changed voxels", kHex, iterations(changed.size()), changed, false});
  std::string note = changed.empty() ? "This report has no changed-voxel counts (an earlier run's)." : "";
  return figure("plot-energy", "Segmentation energy per iteration", svg::line_plot(e), "") +
         figure("plot-changed", "Voxels changed per iteration", svg::line_plot(c), note);
}

// "before" and "after" improvement, or the final mesh alone without an improve stage.
std::vector<std::pair<std::string, const json*>> tet_states(const json& r) {
  const json& imp = at(r, {"stages", "improve"});
  if (at(imp, {"before"}).is_object() && at(imp, {"after"}).is_object())
    return {{"before improvement", &at(imp, {"before"})}, {"after improvement", &at(imp, {"after"})}};
  if (const json& f = at(r, {"stages", "final_tet"}); f.is_object()) return {{"final mesh", &f}};
  return {};
}

std::string dihedral_plot(const json& r, const QualityBounds& b) {
  svg::HistogramPlot p;
  p.aria_label = "tet dihedral angles before and after improvement";
  p.x.label = "per-tet smallest (0–90°) and largest (90–180°) dihedral angle, degrees";
  p.y.label = "tets";
  const char* colours[] = {kBefore, kAfter};
  std::size_t k = 0, bins = 0;
  for (const auto& [name, q] : tet_states(r)) {
    std::vector<double> lo = numbers(at(*q, {"dihedral_min_histogram"})), hi = numbers(at(*q, {"dihedral_max_histogram"}));
    if (lo.empty() || lo.size() != hi.size()) continue;
    lo.insert(lo.end(), hi.begin(), hi.end());
    bins = lo.size();
    p.series.push_back({name, colours[std::min<std::size_t>(k++, 1)], lo});
  }
  p.edges = edges(0, 180, bins ? bins : 1);
  p.bounds = {{b.min_dihedral, html::trimmed(b.min_dihedral) + "°"}, {b.max_dihedral, html::trimmed(b.max_dihedral) + "°"}};
  const std::string note = p.series.empty() ? "This report has no dihedral histograms (an earlier run's)." : "";
  return figure("plot-dihedral", "Tet dihedral angles", svg::histogram_plot(p), note);
}

std::string joe_liu_plot(const json& r, const QualityBounds& b) {
  svg::HistogramPlot p;
  p.aria_label = "tet Joe–Liu quality before and after improvement";
  p.x.label = "per-tet Joe–Liu quality (1 = regular tet)";
  p.y.label = "tets";
  const char* colours[] = {kBefore, kAfter};
  std::size_t k = 0, bins = 0;
  for (const auto& [name, q] : tet_states(r)) {
    const std::vector<double> h = numbers(at(*q, {"joe_liu_histogram"}));
    if (h.empty()) continue;
    bins = h.size();
    p.series.push_back({name, colours[std::min<std::size_t>(k++, 1)], h});
  }
  p.edges = edges(0, 1, bins ? bins : 1);
  p.bounds = {{b.joe_liu, html::trimmed(b.joe_liu)}};
  return figure("plot-joe-liu", "Tet Joe–Liu quality", svg::histogram_plot(p), "");
}

std::string scaled_jacobian_plot(const json& r, const QualityBounds& b) {
  const json& h = at(r, {"stages", "mesh_hex"});
  if (!h.is_object()) return "";
  svg::HistogramPlot p;
  p.aria_label = "hex scaled Jacobian";
  p.x.label = "per-hex scaled Jacobian (1 = cube)";
  p.y.label = "hexes";
  const std::vector<double> counts = numbers(at(h, {"scaled_jacobian_histogram"}));
  p.series.push_back({"final mesh", kHex, counts});
  p.edges = edges(0, 1, counts.empty() ? 1 : counts.size());
  p.bounds = {{b.scaled_jacobian, html::trimmed(b.scaled_jacobian)}};
  std::string note = "The hex stage optimises inside itself and records no histogram before its optimisation";
  if (const auto before = number_at(r, {"stages", "smooth_hex", "hex_scaled_jacobian_min_before_optimisation"}))
    note += fmt::format(" (its minimum went from {} to {})", html::fixed(*before, 3), html::fixed(number_at(h, {"scaled_jacobian_min"}).value_or(0), 3));
  return figure("plot-scaled-jacobian", "Hex scaled Jacobian", svg::histogram_plot(p), note + ".");
}

std::string volume_plot(const Model& m, const QualityBounds& b) {
  svg::BarChart c;
  c.aria_label = "volume deviation of the meshes from the voxels, per tissue";
  c.x.label = "mesh volume − voxel volume, % of the voxel volume";
  bool tet = false, hex = false;
  for (const Tissue& t : m.tissues) {
    if (t.label == 0) continue;
    svg::BarRow row{t.name, {}};
    if (auto d = t.tet_deviation_percent()) {
      row.spans.push_back({0, *d, kTet, html::signed_percent(*d), false, t.name + " tet mesh"});
      tet = true;
    }
    if (auto d = t.hex_deviation_percent()) {
      row.spans.push_back({0, *d, kHex, html::signed_percent(*d), false, t.name + " hex mesh"});
      hex = true;
    }
    if (!row.spans.empty()) c.rows.push_back(row);
  }
  if (c.rows.empty()) return "";
  if (tet) c.legend.push_back({"tet mesh", kTet, false});
  if (hex) c.legend.push_back({"hex mesh", kHex, false});
  c.markers = {{-b.volume_percent, "−" + html::trimmed(b.volume_percent) + "%"}, {b.volume_percent, "+" + html::trimmed(b.volume_percent) + "%"}};
  return figure("plot-volumes", "Volume of each tissue: meshes against voxels", svg::bar_chart(c), "");
}

}  // namespace

std::string plots_section(const Model& m, const json& r) {
  const QualityBounds b = pipeline_bounds();
  std::string o = "<section id=\"plots\"><h2>Plots</h2>\n<div class=\"plots\">\n";
  o += segmentation_plots(r) + dihedral_plot(r, b) + joe_liu_plot(r, b) + scaled_jacobian_plot(r, b) + volume_plot(m, b);
  o += "</div>\n";
  o += fmt::format(
      "<p class=\"note\" id=\"bounds\">The bounds drawn here and checked at the top are the pipeline's own: the tet "
      "improver works until every tet has dihedral angles in [{}°, {}°] and Joe–Liu ≥ {}; the hex stage keeps each "
      "hex corner's min(scaled Jacobian, 3/condition number) ≥ {} (so SJ ≥ {} and condition number ≤ {}) and gives "
      "back moves that change a tissue's volume by more than {}%, the bound applied here to both meshes' volumes "
      "against the segmentation's voxels.</p>\n",
      html::trimmed(b.min_dihedral), html::trimmed(b.max_dihedral), html::trimmed(b.joe_liu), html::trimmed(b.scaled_jacobian),
      html::trimmed(b.scaled_jacobian), html::trimmed(b.condition), html::trimmed(b.volume_percent));
  return o + "</section>\n";
}

}  // namespace hewmesh::pipeline::report
