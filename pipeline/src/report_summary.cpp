// report.html's top: the answer on the first screen.
#include <fmt/format.h>

#include "html_text.h"
#include "report_sections.h"
#include "svg_plot.h"

namespace hewmesh::pipeline::report {

namespace {

std::string dims_text(const Model& m) {
  if (!m.dims) return "";
  std::string s = fmt::format("{} × {} × {} voxels", (*m.dims)[0], (*m.dims)[1], (*m.dims)[2]);
  if (m.spacing)
    s += fmt::format(" of {} × {} × {} mm", html::trimmed((*m.spacing)[0]), html::trimmed((*m.spacing)[1]), html::trimmed((*m.spacing)[2]));
  return s;
}

std::string lede(const Model& m) {
  std::string out = html::escape(dims_text(m));
  if (!m.input_format.empty()) out += html::escape(fmt::format(" ({}{}{})", m.input_format, m.input_type.empty() ? "" : ", ", m.input_type));
  std::string made;
  if (m.tets) made += "<b>" + html::count(*m.tets) + " tets</b>";
  if (m.hexes) made += (made.empty() ? "" : " and ") + std::string("<b>") + html::count(*m.hexes) + " hexes</b>";
  if (!made.empty()) out += " → " + made;
  if (m.total_seconds) out += " in <b>" + html::escape(html::seconds(*m.total_seconds)) + "</b>";
  return out;
}

std::string verdict(const Model& m) {
  const int n = static_cast<int>(m.checks.size()), shorts = m.short_checks();
  if (n == 0) return "<p class=\"verdict\" id=\"verdict\">No mesh quality was recorded.</p>\n";
  if (shorts == 0)
    return fmt::format("<p class=\"verdict pass\" id=\"verdict\"><span class=\"mark\">✓</span> All {} quality bounds met</p>\n", n);
  std::string which;
  for (const Check& c : m.checks)
    if (!c.pass) which += (which.empty() ? "" : ", ") + c.mesh + " " + c.measure + " " + c.value;
  return fmt::format("<p class=\"verdict short\" id=\"verdict\"><span class=\"mark\">✗</span> {} of {} quality bounds short: {}</p>\n",
                     shorts, n, html::escape(which));
}

std::string swatch(const std::string& colour) {
  return "<span class=\"swatch\" style=\"background:" + html::escape(colour) + "\"></span>";
}

std::string mesh_line(const char* what, std::optional<int64_t> elements, const char* unit, std::optional<int64_t> vertices,
                      const std::vector<std::string>& files) {
  if (!elements) return "";
  std::string s = fmt::format("<li><b>{}</b>: {} {}", what, html::count(*elements), unit);
  if (vertices) s += ", " + html::count(*vertices) + " vertices";
  if (!files.empty()) {
    s += " → ";
    for (std::size_t i = 0; i < files.size(); ++i) s += (i ? ", " : "") + std::string("<code>") + html::escape(files[i]) + "</code>";
  }
  return s + "</li>";
}

std::string outputs_card(const Model& m) {
  std::string o = "<div class=\"card\" id=\"outputs\"><h2>What came out</h2>\n";
  if (!m.tissues.empty()) {
    o += "<table class=\"tissues\"><thead><tr><th>tissue</th><th class=\"num\">voxels</th><th class=\"num\">volume</th></tr></thead><tbody>\n";
    for (const Tissue& t : m.tissues) {
      const bool background = t.label == 0;
      o += fmt::format("<tr{}><td>{}{}</td><td class=\"num\">{}</td><td class=\"num\">{} mL</td></tr>\n",
                       background ? " class=\"background\" title=\"not meshed\"" : "",
                       background ? "<span class=\"swatch none\"></span>" : swatch(t.colour), html::escape(t.name), html::count(t.voxels),
                       html::fixed(t.volume_ml, 4, 1));
    }
    o += "</tbody></table>\n";
  }
  o += "<ul class=\"meshes\">" + mesh_line("tet mesh", m.tets, "tets", m.tet_vertices, m.tet_files) +
       mesh_line("hex mesh", m.hexes, "hexes", m.hex_vertices, m.hex_files) + "</ul>\n";
  return o + "</div>\n";
}

std::string quality_card(const Model& m) {
  std::string o = "<div class=\"card\" id=\"quality\"><h2>How good</h2>\n";
  if (m.checks.empty()) return o + "<p>No mesh was measured.</p></div>\n";
  o += "<table class=\"checks\"><thead><tr><th>measure</th><th class=\"num\">value</th><th class=\"num\">bound</th><th></th></tr></thead><tbody>\n";
  std::string mesh;
  for (const Check& c : m.checks) {
    if (c.mesh != mesh) {
      mesh = c.mesh;
      o += fmt::format("<tr class=\"group\"><th colspan=\"4\">{} mesh</th></tr>\n", html::escape(mesh));
    }
    o += fmt::format("<tr class=\"{}\"><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"mark\">{}</td></tr>\n",
                     c.pass ? "pass" : "short", html::escape(c.measure), html::escape(c.value), html::escape(c.bound),
                     c.pass ? "✓ pass" : "✗ short");
  }
  o += "</tbody></table>\n<p class=\"note\">Bounds: the tet improver's and the hex stage's targets "
       "(<a href=\"#bounds\">where they come from</a>); volumes against the segmentation's voxels.</p>\n";
  return o + "</div>\n";
}

std::string time_card(const Model& m) {
  std::string o = "<div class=\"card\" id=\"time\"><h2>How long</h2>\n";
  if (m.total_seconds) o += "<p class=\"total\">" + html::escape(html::seconds(*m.total_seconds)) + " <small>in all</small></p>\n";
  if (!m.device.empty()) o += "<p class=\"note\">on " + html::escape(m.device) + "</p>\n";
  const Stage* longest = nullptr;
  for (const Stage& s : m.stages)
    if (!longest || s.seconds > longest->seconds) longest = &s;
  if (longest && m.total_seconds && *m.total_seconds > 0)
    o += fmt::format("<p class=\"note\">longest stage: {}, {} ({:.0f}% of the run)</p>\n", html::escape(longest->name), html::escape(html::seconds(longest->seconds)),
                     100 * longest->seconds / *m.total_seconds);
  o += stage_time_chart(m, 400);
  return o + "</div>\n";
}

}  // namespace

std::string stage_time_chart(const Model& m, int width) {
  svg::BarChart c;
  c.aria_label = "time per stage, in the order they ran";
  c.x.label = "seconds since the start";
  c.width = width;
  bool any_beside = false;
  for (const Stage& s : m.stages) {
    any_beside = any_beside || s.overlapped;
    c.rows.push_back({s.name, {{s.start, s.start + s.seconds, "#4a7bd0", html::seconds(s.seconds), s.overlapped,
                                fmt::format("{}: {} from {} s", s.name, html::seconds(s.seconds), html::fixed(s.start, 3))}}});
  }
  if (any_beside) c.legend = {{"in turn", "#4a7bd0", false}, {"beside the others", "", true}};
  return "<figure class=\"chart\" id=\"time-chart\">" + svg::bar_chart(c) + "</figure>\n";
}

std::string summary_section(const Model& m) {
  std::string o = "<header class=\"top\" id=\"summary\">\n<h1>hewmesh report";
  if (!m.input_name.empty()) o += ": <span class=\"input-name\">" + html::escape(m.input_name) + "</span>";
  o += "</h1>\n<p class=\"lede\">" + lede(m) + "</p>\n" + verdict(m) + "</header>\n";
  o += "<section class=\"cards\">\n" + outputs_card(m) + quality_card(m) + time_card(m) + "</section>\n";
  return o;
}

}  // namespace hewmesh::pipeline::report
