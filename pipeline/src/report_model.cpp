#include "report_model.h"

#include <hewmesh/picture/slice_overlay.h>
#include <hewmesh/pipeline/run_report.h>
#include <hewmesh/quality/improve_tet_mesh.h>
#include <hewmesh/quality/optimize_hex.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "html_text.h"

using json = nlohmann::json;

namespace hewmesh::pipeline::report {

namespace {

const json kNull;

std::optional<int64_t> integer_at(const json& j, std::initializer_list<const char*> path) {
  const json& v = at(j, path);
  if (v.is_number_integer() || v.is_number_unsigned()) return v.get<int64_t>();
  return std::nullopt;
}

std::vector<std::string> strings(const json& v) {
  std::vector<std::string> out;
  if (v.is_array())
    for (const json& s : v)
      if (s.is_string()) out.push_back(s.get<std::string>());
  return out;
}

void read_input(const json& r, Model& m) {
  const json& in = at(r, {"input"});
  if (!in.is_object()) return;
  m.input_path = in.value("path", std::string());
  m.input_name = std::filesystem::path(m.input_path).filename().string();
  m.input_format = in.value("format", std::string());
  m.input_type = in.value("type", std::string());
  const json& d = at(in, {"dims"});
  if (d.is_array() && d.size() == 3) m.dims = std::array<int64_t, 3>{d[0].get<int64_t>(), d[1].get<int64_t>(), d[2].get<int64_t>()};
  const json& s = at(in, {"spacing"});
  if (s.is_array() && s.size() == 3) m.spacing = std::array<double, 3>{s[0].get<double>(), s[1].get<double>(), s[2].get<double>()};
}

// From report.json's "tissues", or for an earlier report from the segmentation's class sizes.
void read_tissues(const json& r, Model& m) {
  const json& t = at(r, {"tissues"});
  if (t.is_array()) {
    for (const json& e : t)
      m.tissues.push_back({e.value("label", 0), e.value("name", std::string()), e.value("colour", std::string("#888888")),
                           e.value("voxels", int64_t{0}), e.value("volume_ml", 0.0), std::nullopt, std::nullopt});
  } else if (const json& cv = at(r, {"stages", "segment", "class_voxels"}); cv.is_array()) {
    const double voxel_ml = m.spacing ? (*m.spacing)[0] * (*m.spacing)[1] * (*m.spacing)[2] / 1000 : 0;
    const int classes = static_cast<int>(cv.size());
    for (int l = 0; l < classes; ++l) {
      const auto c = picture::label_colour(static_cast<uint16_t>(l));
      const int64_t n = cv[static_cast<std::size_t>(l)].get<int64_t>();
      m.tissues.push_back({l, tissue_name(l, classes), html::hex_colour(c[0], c[1], c[2]), n, static_cast<double>(n) * voxel_ml,
                           std::nullopt, std::nullopt});
    }
  }
  for (Tissue& tissue : m.tissues) {
    const std::string key = std::to_string(tissue.label);
    const json& final_tet = at(r, {"stages", "final_tet", "materials"});
    if (const json& v = at(final_tet, {key.c_str(), "volume"}); v.is_number()) tissue.tet_ml = v.get<double>() / 1000;
    if (const json& v = at(r, {"stages", "mesh_hex", "materials", key.c_str(), "volume"}); v.is_number()) tissue.hex_ml = v.get<double>() / 1000;
  }
}

void read_meshes(const json& r, Model& m) {
  const char* tet = at(r, {"stages", "final_tet"}).is_object() ? "final_tet" : "mesh_tet";
  m.tets = integer_at(r, {"stages", tet, "elements"});
  m.tet_vertices = integer_at(r, {"stages", tet, "vertices"});
  m.tet_files = strings(at(r, {"stages", "final_tet", "outputs"}));
  m.hexes = integer_at(r, {"stages", "mesh_hex", "elements"});
  m.hex_vertices = integer_at(r, {"stages", "mesh_hex", "vertices"});
  m.hex_files = strings(at(r, {"stages", "mesh_hex", "outputs"}));
}

// The tissue with the largest |deviation| of one mesh, as "−1.09% (CSF)", and that |deviation|.
std::optional<std::pair<double, std::string>> worst_deviation(const Model& m, bool tet) {
  std::optional<std::pair<double, std::string>> worst;
  for (const Tissue& t : m.tissues) {
    if (t.label == 0) continue;
    const std::optional<double> d = tet ? t.tet_deviation_percent() : t.hex_deviation_percent();
    if (d && (!worst || std::abs(*d) > worst->first)) worst = {{std::abs(*d), html::signed_percent(*d) + " " + t.name}};
  }
  return worst;
}

void add_check(Model& m, const char* mesh, const char* measure, std::optional<double> v, std::string text, std::string bound, bool pass) {
  if (v) m.checks.push_back({mesh, measure, std::move(text), std::move(bound), pass});
}

void read_checks(const json& r, Model& m, const QualityBounds& b) {
  const json& t = at(r, {"stages", "final_tet"});
  if (t.is_object()) {
    const auto lo = number_at(t, {"dihedral_min"}), hi = number_at(t, {"dihedral_max"}), jl = number_at(t, {"joe_liu_min"});
    const auto inv = number_at(t, {"inverted"});
    add_check(m, "tet", "min dihedral", lo, html::fixed(lo.value_or(0), 4) + "°", "≥\u00a0" + html::trimmed(b.min_dihedral) + "°", lo >= b.min_dihedral);
    add_check(m, "tet", "max dihedral", hi, html::fixed(hi.value_or(0), 4) + "°", "≤\u00a0" + html::trimmed(b.max_dihedral) + "°", hi <= b.max_dihedral);
    add_check(m, "tet", "min Joe–Liu", jl, html::fixed(jl.value_or(0), 3), "≥\u00a0" + html::trimmed(b.joe_liu), jl >= b.joe_liu);
    add_check(m, "tet", "inverted", inv, html::count(static_cast<int64_t>(inv.value_or(0))), "0", inv == 0.0);
    if (auto w = worst_deviation(m, true))
      add_check(m, "tet", "volume deviation", w->first, w->second, "±" + html::trimmed(b.volume_percent) + "%", w->first <= b.volume_percent);
  }
  const json& h = at(r, {"stages", "mesh_hex"});
  if (h.is_object()) {
    const auto sj = number_at(h, {"scaled_jacobian_min"}), k = number_at(h, {"condition_max"}), inv = number_at(h, {"inverted"});
    add_check(m, "hex", "min scaled Jacobian", sj, html::fixed(sj.value_or(0), 3), "≥\u00a0" + html::trimmed(b.scaled_jacobian), sj >= b.scaled_jacobian);
    add_check(m, "hex", "max condition no.", k, html::fixed(k.value_or(0), 3), "≤\u00a0" + html::trimmed(b.condition), k <= b.condition);
    add_check(m, "hex", "inverted", inv, html::count(static_cast<int64_t>(inv.value_or(0))), "0", inv == 0.0);
    if (auto w = worst_deviation(m, false))
      add_check(m, "hex", "volume deviation", w->first, w->second, "±" + html::trimmed(b.volume_percent) + "%", w->first <= b.volume_percent);
  }
}

// totals.stages (run order, starts); for an earlier report, the documented order of the stages in
// stage_seconds, one after the other, a stage that ran beside others from the end of mesh_grid on.
void read_stages(const json& r, Model& m) {
  const json& list = at(r, {"totals", "stages"});
  if (list.is_array()) {
    for (const json& s : list)
      m.stages.push_back({s.value("name", std::string()), s.value("start_seconds", 0.0), s.value("seconds", 0.0), s.value("overlapped", false)});
    return;
  }
  const json& secs = at(r, {"totals", "stage_seconds"});
  if (!secs.is_object()) return;
  std::vector<std::string> beside = strings(at(r, {"totals", "overlapped_stages"}));
  double clock = 0, grid_end = 0;
  for (const std::string& name : stage_order()) {
    if (!secs.contains(name) || !secs[name].is_number()) continue;
    const double s = secs[name].get<double>();
    const bool overlapped = std::find(beside.begin(), beside.end(), name) != beside.end();
    m.stages.push_back({name, overlapped ? grid_end : clock, s, overlapped});
    if (!overlapped) clock += s;
    if (name == "mesh_grid") grid_end = clock;
  }
}

}  // namespace

QualityBounds pipeline_bounds() {
  const quality::ImproveTetMeshParams tet;
  const quality::MoveTowardsParams hex;
  return {tet.rescue_min_dihedral, tet.rescue_max_dihedral, tet.rescue_joe_liu, hex.min_quality, 3 / hex.min_quality,
          100 * hex.max_volume_change};
}

std::optional<double> Tissue::tet_deviation_percent() const {
  if (!tet_ml || volume_ml <= 0) return std::nullopt;
  return 100 * (*tet_ml - volume_ml) / volume_ml;
}

std::optional<double> Tissue::hex_deviation_percent() const {
  if (!hex_ml || volume_ml <= 0) return std::nullopt;
  return 100 * (*hex_ml - volume_ml) / volume_ml;
}

int Model::short_checks() const {
  return static_cast<int>(std::count_if(checks.begin(), checks.end(), [](const Check& c) { return !c.pass; }));
}

const std::vector<std::string>& stage_order() {
  static const std::vector<std::string> order = {"load",   "segment",   "mesh_grid", "mesh_tet", "smooth",
                                                 "improve", "write_tet", "mesh_hex",  "pictures"};
  return order;
}

const json& at(const json& j, std::initializer_list<const char*> path) {
  const json* v = &j;
  for (const char* key : path) {
    if (!v->is_object()) return kNull;
    auto it = v->find(key);
    if (it == v->end()) return kNull;
    v = &*it;
  }
  return *v;
}

std::optional<double> number_at(const json& j, std::initializer_list<const char*> path) {
  const json& v = at(j, path);
  if (v.is_number()) return v.get<double>();
  return std::nullopt;
}

Model read_model(const json& r) {
  Model m;
  read_input(r, m);
  read_tissues(r, m);
  read_meshes(r, m);
  read_checks(r, m, pipeline_bounds());
  read_stages(r, m);
  m.total_seconds = number_at(r, {"totals", "seconds"});
  m.device = r.value("device", std::string());
  m.version = r.value("version", std::string());
  return m;
}

}  // namespace hewmesh::pipeline::report
