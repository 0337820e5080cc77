// report.html's stages: in the order they ran, with the numbers a person wants and the rest folded.
#include <fmt/format.h>

#include <cmath>

#include "html_text.h"
#include "report_sections.h"

using json = nlohmann::json;

namespace hewmesh::pipeline::report {

namespace {

std::string num(const json& j, std::initializer_list<const char*> path, int digits = 3, const char* unit = "") {
  const auto v = number_at(j, path);
  return v ? html::fixed(*v, digits) + unit : "–";
}

std::string cnt(const json& j, std::initializer_list<const char*> path) {
  const auto v = number_at(j, path);
  return v ? html::count(static_cast<int64_t>(*v)) : "–";
}

// A relative change (a fraction) as a percentage; below 0.001% as "< 0.001%".
std::string change_percent(const json& j, std::initializer_list<const char*> path) {
  const auto v = number_at(j, path);
  if (!v) return "–";
  const double p = 100 * std::abs(*v);
  return p < 0.001 ? "< 0.001%" : html::fixed(p, 2, 3) + "%";
}

std::string triple(const json& a, const char* unit) {
  if (!a.is_array() || a.size() != 3) return "–";
  auto one = [](const json& v) { return v.is_number_float() ? html::trimmed(v.get<double>()) : html::value(v); };
  return fmt::format("{} × {} × {}{}", one(a[0]), one(a[1]), one(a[2]), unit);
}

std::string files(const json& list) {
  std::string s;
  if (list.is_array())
    for (const json& f : list)
      if (f.is_string()) s += (s.empty() ? "" : ", ") + std::string("<code>") + html::escape(f.get<std::string>()) + "</code>";
  return s;
}

// The few numbers of each stage (already HTML), from its section of report.json.
std::string stage_numbers(const std::string& name, const json& r) {
  const json& st = at(r, {"stages"});
  if (name == "load") {
    const json& in = at(r, {"input"});
    return fmt::format("{} voxels of {}; {} {}, {}", html::escape(triple(at(in, {"dims"}), "")), html::escape(triple(at(in, {"spacing"}), " mm")),
                       html::escape(in.value("format", "")), html::escape(in.value("type", "")), html::escape(in.value("orientation", "")));
  }
  if (name == "segment") {
    const json& s = at(st, {"segment"});
    if (s.contains("reused")) return "reused <code>" + html::escape(s["reused"].get<std::string>()) + "</code>";
    return fmt::format("{}, {} classes, λ = {}; {} iterations{}, {} per iteration; bias field {}; on {} → <code>labels.nii.gz</code>",
                       html::escape(s.value("method", "")), cnt(s, {"classes"}), html::trimmed(number_at(s, {"lambda"}).value_or(0), 4), cnt(s, {"iterations"}),
                       s.value("converged", false) ? " (converged)" : " (not converged)", html::escape(html::seconds(number_at(s, {"seconds_per_iteration"}).value_or(-1))),
                       s.value("bias", false) ? "on" : "off", html::escape(s.value("device", "")));
  }
  if (name == "mesh_grid") {
    const json& g = at(st, {"mesh_grid"});
    return fmt::format("step {}: {} voxels of {}", cnt(g, {"step"}), html::escape(triple(at(g, {"dims"}), "")), html::escape(triple(at(g, {"spacing"}), " mm")));
  }
  if (name == "mesh_tet") {
    const json& t = at(st, {"mesh_tet"});
    if (t.contains("reused")) return "reused <code>" + html::escape(t["reused"].get<std::string>()) + "</code>";
    return fmt::format("{} tets, {} vertices; dihedral {}°–{}°, Joe–Liu ≥ {} {}", cnt(t, {"elements"}), cnt(t, {"vertices"}), num(t, {"dihedral_min"}, 4),
                       num(t, {"dihedral_max"}, 4), num(t, {"joe_liu_min"}), files(at(t, {"outputs"})).empty() ? "" : "→ " + files(at(t, {"outputs"})));
  }
  if (name == "smooth") {
    const json& s = at(st, {"smooth"});
    return fmt::format("{} flow, {} steps on {}; volume change {}; interfaces moved {} mm rms, {} mm at most", html::escape(s.value("flow", "")),
                       cnt(s, {"steps"}), html::escape(s.value("device", "")), html::escape(change_percent(s, {"max_relative_volume_change"})),
                       num(s, {"rms_displacement"}, 2), num(s, {"max_displacement"}, 2));
  }
  if (name == "improve") {
    const json& i = at(st, {"improve"});
    return fmt::format("{} → {} tets; dihedral {}°–{}° → <b>{}°–{}°</b>; Joe–Liu ≥ {} → <b>{}</b>; interfaces kept within {} mm, volume change {}; {} passes",
                       cnt(i, {"before", "elements"}), cnt(i, {"after", "elements"}), num(i, {"before", "dihedral_min"}, 2),
                       num(i, {"before", "dihedral_max"}, 4), num(i, {"after", "dihedral_min"}, 4), num(i, {"after", "dihedral_max"}, 4),
                       num(i, {"before", "joe_liu_min"}, 2), num(i, {"after", "joe_liu_min"}), num(i, {"interface_hausdorff"}, 2),
                       html::escape(change_percent(i, {"max_relative_volume_change"})), cnt(i, {"passes"}));
  }
  if (name == "write_tet") return "→ " + files(at(st, {"final_tet", "outputs"}));
  if (name == "mesh_hex") {
    const json& h = at(st, {"mesh_hex"});
    std::string s = fmt::format("{} hexes, {} vertices; scaled Jacobian ≥ {}, condition number ≤ {}; volumes within {}%", cnt(h, {"elements"}),
                                cnt(h, {"vertices"}), num(h, {"scaled_jacobian_min"}), num(h, {"condition_max"}),
                                num(h, {"volume_deviation_max_percent"}, 2));
    if (const json& sh = at(st, {"smooth_hex"}); sh.is_object())
      s += fmt::format("; {} smoothing, mean interface angle {}° → {}°", html::escape(sh.value("flow", "")), num(sh, {"interface_angle_before"}),
                       num(sh, {"interface_angle_after"}));
    return s + " → " + files(at(h, {"outputs"}));
  }
  if (name == "pictures") {
    const json& p = at(r, {"pictures"});
    return fmt::format("{} pictures (<a href=\"#pictures\">below</a>)", p.is_array() ? p.size() : 0);
  }
  return "";
}

// The report.json sections a stage wrote, for its details.
std::vector<std::pair<std::string, const json*>> stage_sections(const std::string& name, const json& r) {
  std::vector<std::pair<std::string, const json*>> out;
  auto add = [&](const char* title, const json& j) {
    if (j.is_object() && !j.empty()) out.emplace_back(title, &j);
  };
  if (name == "load") add("input", at(r, {"input"}));
  else if (name == "write_tet") add("final_tet", at(r, {"stages", "final_tet"}));
  else if (name == "mesh_hex") {
    add("mesh_hex", at(r, {"stages", "mesh_hex"}));
    add("smooth_hex", at(r, {"stages", "smooth_hex"}));
  } else if (name != "pictures") add(name.c_str(), at(r, {"stages", name.c_str()}));
  return out;
}

bool is_scalar_list(const json& v) {
  if (!v.is_array()) return false;
  for (const json& e : v)
    if (e.is_structured()) return false;
  return true;
}

}  // namespace

std::string details_table(const json& object, int depth) {
  std::string o = "<table class=\"kv\">";
  for (auto it = object.begin(); it != object.end(); ++it) {
    const json& v = *it;
    std::string cell;
    if (v.is_object() && depth < 3) cell = v.empty() ? "none" : details_table(v, depth + 1);
    else if (v.is_array() && !is_scalar_list(v) && depth < 3) {
      json as_object = json::object();
      for (std::size_t i = 0; i < v.size(); ++i) as_object[std::to_string(i + 1)] = v[i];
      cell = details_table(as_object, depth + 1);
    } else cell = html::escape(html::value(v));
    o += "<tr><th>" + html::escape(it.key()) + "</th><td>" + cell + "</td></tr>";
  }
  return o + "</table>";
}

std::string stages_section(const Model& m, const json& r) {
  std::string o = "<section id=\"stages\"><h2>Stages, in the order they ran</h2>\n";
  if (m.stages.empty()) return o + "<p>No stage finished.</p></section>\n";
  o += "<table class=\"stages\"><thead><tr><th class=\"num\">#</th><th>stage</th><th class=\"num\">time</th><th>what it did</th></tr></thead><tbody>\n";
  int index = 0;
  for (const Stage& s : m.stages) {
    std::string details;
    for (const auto& [title, section] : stage_sections(s.name, r))
      details += "<details><summary>all numbers: " + html::escape(title) + "</summary>" + details_table(*section) + "</details>";
    o += fmt::format("<tr data-stage=\"{}\"><td class=\"num\">{}</td><td>{}{}</td><td class=\"num\">{}</td><td>{}{}</td></tr>\n",
                     html::escape(s.name), ++index, html::escape(s.name), s.overlapped ? " <small>(beside the tet stages)</small>" : "",
                     html::escape(html::seconds(s.seconds)), stage_numbers(s.name, r), details);
  }
  o += "</tbody></table>\n";
  if (const json& p = at(r, {"parameters"}); p.is_object())
    o += "<details id=\"parameters\"><summary>the run's parameters</summary>" + details_table(p) + "</details>\n";
  return o + "</section>\n";
}

}  // namespace hewmesh::pipeline::report
