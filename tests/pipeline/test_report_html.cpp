// report.html's writer seen from its output: the plot writer's ticks and shapes, the number formats,
// the page's stages in run order, its checks against the bounds, no table cell of raw JSON, and the
// reports of earlier runs. The browser's view of the page is tests/cli/test_report_html.sh's.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/picture/slice_overlay.h>
#include <hewmesh/pipeline/run_report.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>

#include "html_text.h"     // pipeline/src
#include "report_model.h"  // pipeline/src
#include "svg_plot.h"      // pipeline/src
#include "test_support.h"

using namespace hewmesh;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

std::size_t occurrences(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + what.size())) ++n;
  return n;
}

// A report of a run with both meshes, shaped like run_pipeline's, small enough to read.
json small_report() {
  json r = json::parse(R"({
    "version": "0.1.0", "device": "cpu-reference",
    "input": {"path": "/data/head.nii.gz", "format": "nifti1", "type": "uint8", "dims": [10, 12, 14],
              "spacing": [1.0, 1.0, 2.0], "orientation": "RAS", "checksum": {"crc32": "0000abcd", "bytes": 100}},
    "tissues": [{"label": 0, "name": "background", "colour": "#000000", "voxels": 1000, "volume_ml": 2.0},
                {"label": 1, "name": "CSF", "colour": "#4287f5", "voxels": 300, "volume_ml": 0.6},
                {"label": 2, "name": "GM", "colour": "#f0c83c", "voxels": 200, "volume_ml": 0.4},
                {"label": 3, "name": "WM", "colour": "#e65046", "voxels": 180, "volume_ml": 0.36}],
    "parameters": {"classes": 4, "formats": "", "lambda": null},
    "stages": {
      "segment": {"method": "hewcvt", "classes": 4, "lambda": 0.015, "iterations": 3, "converged": true,
                  "energy_history": [10.0, 9.0, 8.5], "changed_history": [500, 40, 0], "centroids": [0, 1, 2, 3],
                  "class_voxels": [1000, 300, 200, 180], "seconds": 0.1, "seconds_per_iteration": 0.03, "device": "cpu-reference",
                  "bias": true, "output": "labels.nii.gz"},
      "mesh_grid": {"step": 1, "dims": [10, 12, 14], "spacing": [1.0, 1.0, 2.0]},
      "mesh_tet": {"vertices": 50, "elements": 100, "dihedral_min": 9.0, "dihedral_max": 139.0, "joe_liu_min": 0.07, "inverted": 0,
                   "materials": {"1": {"elements": 10, "volume": 600.0, "voxel_volume": 600.0}}, "seconds": 0.01, "outputs": ["tet_raw.vtu"]},
      "improve": {"before": {"elements": 100, "dihedral_min": 9.0, "dihedral_max": 139.0, "joe_liu_min": 0.07,
                             "joe_liu_histogram": [1, 2, 3, 4, 5, 6, 7, 8, 9, 10],
                             "dihedral_min_histogram": [1, 1, 2, 3, 4, 5, 6, 7, 8, 9], "dihedral_max_histogram": [9, 8, 7, 6, 5, 4, 3, 2, 1, 1]},
                  "after": {"elements": 120, "dihedral_min": 21.0, "dihedral_max": 148.0, "joe_liu_min": 0.31,
                            "joe_liu_histogram": [0, 0, 0, 4, 5, 6, 7, 8, 9, 10],
                            "dihedral_min_histogram": [0, 0, 2, 3, 4, 5, 6, 7, 8, 9], "dihedral_max_histogram": [9, 8, 7, 6, 5, 4, 3, 2, 0, 0]},
                  "operations_attempts_successes": {"flip_23": [100, 10]}, "passes": 4, "interface_hausdorff": 0.5,
                  "max_relative_volume_change": 1e-5, "seconds": 1.0},
      "final_tet": {"vertices": 60, "elements": 120, "dihedral_min": 21.0, "dihedral_max": 148.0, "joe_liu_min": 0.31, "inverted": 0,
                    "materials": {"1": {"elements": 50, "volume": 597.0}, "2": {"elements": 40, "volume": 401.0},
                                  "3": {"elements": 30, "volume": 360.0}},
                    "joe_liu_histogram": [0, 0, 0, 4, 5, 6, 7, 8, 9, 10], "outputs": ["tet.vtu"]},
      "mesh_hex": {"vertices": 40, "elements": 30, "scaled_jacobian_min": 0.35, "scaled_jacobian_mean": 0.7, "condition_max": 8.0,
                   "inverted": 0, "volume_deviation_max_percent": 0.5, "scaled_jacobian_histogram": [0, 0, 0, 3, 4, 5, 6, 5, 4, 3],
                   "materials": {"1": {"elements": 10, "volume": 603.0}, "2": {"elements": 10, "volume": 398.0},
                                 "3": {"elements": 10, "volume": 361.0}},
                   "seconds": 0.5, "outputs": ["hex.vtu"]}
    },
    "totals": {"seconds": 2.5, "overlapped_stages": ["mesh_hex"],
               "stage_seconds": {"improve": 1.0, "load": 0.01, "mesh_grid": 0.001, "mesh_hex": 0.5, "mesh_tet": 0.02,
                                 "pictures": 0.3, "segment": 0.1, "write_tet": 0.05},
               "stages": [{"name": "load", "start_seconds": 0.0, "seconds": 0.01, "overlapped": false},
                          {"name": "segment", "start_seconds": 0.01, "seconds": 0.1, "overlapped": false},
                          {"name": "mesh_grid", "start_seconds": 0.11, "seconds": 0.001, "overlapped": false},
                          {"name": "mesh_tet", "start_seconds": 0.12, "seconds": 0.02, "overlapped": false},
                          {"name": "improve", "start_seconds": 0.14, "seconds": 1.0, "overlapped": false},
                          {"name": "write_tet", "start_seconds": 1.14, "seconds": 0.05, "overlapped": false},
                          {"name": "mesh_hex", "start_seconds": 0.115, "seconds": 0.5, "overlapped": true},
                          {"name": "pictures", "start_seconds": 1.2, "seconds": 0.3, "overlapped": false}]},
    "outputs": ["report.json", "report.html"],
    "pictures": [{"file": "labels_axial.png", "caption": "axial middle slice with labels"},
                 {"file": "tet_dihedral.png", "caption": "tet mesh by minimum dihedral angle"}]
  })");
  return r;
}

std::string page_of(const json& r, const std::string& name) {
  const fs::path file = test::scratch_dir(name) / "report.html";
  pipeline::write_report_html(r, file);
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> stage_rows(const std::string& page) {
  std::vector<std::string> out;
  const std::regex row("<tr data-stage=\"([a-z_]+)\">");
  for (auto it = std::sregex_iterator(page.begin(), page.end(), row); it != std::sregex_iterator(); ++it) out.push_back((*it)[1]);
  return out;
}

// Plots whose data-points attribute is above 0.
int plots_with_data(const std::string& page) {
  const std::regex plot("<svg class=\"plot\"[^>]* data-points=\"([0-9]+)\"");
  int n = 0;
  for (auto it = std::sregex_iterator(page.begin(), page.end(), plot); it != std::sregex_iterator(); ++it) n += std::stoi((*it)[1]) > 0;
  return n;
}

}  // namespace

TEST_CASE("nice ticks cover their range in steps of 1, 2 or 5 times a power of ten", "[report_html]") {
  for (auto [lo, hi] : std::vector<std::pair<double, double>>{{0, 1}, {36613, 37409}, {-2, 2}, {0, 85545}, {0, 180}, {1, 11}}) {
    INFO(lo << " .. " << hi);
    const pipeline::svg::Ticks t = pipeline::svg::nice_ticks(lo, hi, 5);
    const double mantissa = t.step / std::pow(10.0, std::floor(std::log10(t.step)));
    CHECK((std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 || std::abs(mantissa - 5) < 1e-9));
    REQUIRE(t.values.size() >= 2);
    CHECK(t.values.size() <= 12);
    for (std::size_t i = 1; i < t.values.size(); ++i) CHECK(t.values[i] - t.values[i - 1] == Approx(t.step));
    CHECK(t.values.front() >= std::min(lo, hi) - t.step);
    CHECK(t.values.back() <= std::max(lo, hi) + t.step);
  }
  // A single value gets a range round it.
  const pipeline::svg::Ticks one = pipeline::svg::nice_ticks(0.3, 0.3, 5);
  REQUIRE(one.values.size() >= 2);
  CHECK((one.values.front() <= 0.3 && one.values.back() >= 0.3));
  CHECK(pipeline::svg::tick_label(36600, 200, 37400) == "36.6k");
  CHECK(pipeline::svg::tick_label(2e6, 5e5, 3e6) == "2.0M");
  CHECK(pipeline::svg::tick_label(0.25, 0.05, 1) == "0.25");
  CHECK(pipeline::svg::tick_label(-1, 1, 2) == "\u22121");
  CHECK(pipeline::svg::tick_label(0, 0.2, 1) == "0.0");
}

TEST_CASE("numbers read as a person writes them: grouped counts, sensible digits, signed percentages", "[report_html]") {
  using namespace pipeline::html;
  CHECK(count(2175023) == "2\u202f175\u202f023");
  CHECK(count(912) == "912");
  CHECK(fixed(21.0702, 4) == "21.07");
  CHECK(fixed(0.31426, 3) == "0.314");
  CHECK(fixed(926364.66, 4) == "926\u202f365");
  CHECK(fixed(-3.2e-6, 2) == "\u22120.000003");  // at most 6 decimals
  CHECK(fixed(-3.2e-6, 2, 8) == "\u22120.0000032");
  CHECK(trimmed(20) == "20");
  CHECK(trimmed(0.3) == "0.3");
  CHECK(signed_percent(-0.6017) == "\u22120.60%");
  CHECK(signed_percent(0.1877) == "+0.19%");
  CHECK(seconds(38.89) == "38.9\u00a0s");
  CHECK(seconds(0.0244) == "0.02\u00a0s");
  CHECK(seconds(0.001) == "<\u00a00.01\u00a0s");
  CHECK(seconds(125) == "2\u00a0min 5\u00a0s");
  CHECK(escape("<a href=\"x\">&'") == "&lt;a href=&quot;x&quot;&gt;&amp;&#39;");
  // Table text never looks like JSON.
  CHECK(value(json::parse("[0, 0, 37327, 487498]")) == "0, 0, 37\u202f327, 487\u202f498");
  CHECK(value(json::parse("[3588722, 13622]")) == "3\u202f588\u202f722 / 13\u202f622");
  CHECK(value(json::parse(R"({"a": 1})")) == "1 entries");
  CHECK(value(json::parse("[]")) == "none");
  CHECK(value(json()) == "\u2013");
  CHECK(value(json::array({1, 2, 3, 4, 5}), 3) == "1, 2, 3, … (5 values)");
}

TEST_CASE("plots draw one shape per bar and one path per histogram series, and say so when empty", "[report_html]") {
  pipeline::svg::BarChart c;
  c.aria_label = "times";
  c.x.label = "seconds";
  c.rows = {{"a", {{0, 1, "#123456", "1 s"}}}, {"b", {{1, 3, "#123456", "2 s", true}}}, {"c", {{0, -0.5, "#654321", "-0.5"}, {0, 0.2, "#654321", "0.2"}}}};
  const std::string bars = pipeline::svg::bar_chart(c);
  CHECK(occurrences(bars, "<rect class=\"bar\"") == 4);
  CHECK(bars.find("data-points=\"4\"") != std::string::npos);
  CHECK(bars.find("url(#") != std::string::npos);  // the hatched span

  pipeline::svg::HistogramPlot h;
  h.aria_label = "histogram";
  h.edges = {0, 0.5, 1};
  h.series = {{"before", "#999999", {3, 4}}, {"after", "#2f6fd0", {1, 6}}};
  h.bounds = {{0.3, "0.3"}};
  const std::string hist = pipeline::svg::histogram_plot(h);
  CHECK(occurrences(hist, "<path class=\"series") == 2);
  CHECK(occurrences(hist, "class=\"bound\"") == 1);
  CHECK(hist.find("before") != std::string::npos);  // the legend

  pipeline::svg::LinePlot empty;
  empty.aria_label = "nothing";
  const std::string none = pipeline::svg::line_plot(empty);
  CHECK(none.find("data-points=\"0\"") != std::string::npos);
  CHECK(none.find("no data") != std::string::npos);
}

TEST_CASE("the report page shows its stages in run order, the plots, the checks, and no table cell of raw JSON", "[report_html]") {
  const json r = small_report();
  const std::string page = page_of(r, "report_html_small");
  CHECK(stage_rows(page) == std::vector<std::string>{"load", "segment", "mesh_grid", "mesh_tet", "improve", "write_tet", "mesh_hex", "pictures"});
  CHECK(plots_with_data(page) >= 6);  // time, energy, changed, dihedral, Joe–Liu, scaled Jacobian, volumes
  CHECK(std::regex_search(page, std::regex("<td[^>]*>\\s*[\\[{]")) == false);
  CHECK(std::regex_search(page, std::regex("<th[^>]*>\\s*[\\[{]")) == false);
  CHECK(page.find("All 9 quality bounds met") != std::string::npos);
  // The tissues with their colours and volumes, the meshes, the total.
  CHECK(page.find("background:#4287f5") != std::string::npos);
  CHECK(page.find("0.6 mL") != std::string::npos);
  CHECK(page.find("120 tets") != std::string::npos);
  CHECK(page.find("30 hexes") != std::string::npos);
  CHECK(page.find("in <b>2.50\u00a0s</b>") != std::string::npos);
  // Every picture has its legend: the tissue swatches, the dihedral colour scale with numbers.
  CHECK(page.find("<svg class=\"legend-scale\"") != std::string::npos);
  CHECK(page.find("bound 20°") != std::string::npos);
  CHECK(page.find("is missing from this folder") != std::string::npos);  // the PNGs are not in the scratch folder
  // Nothing is fetched at view time.
  CHECK(page.find("http://") == std::string::npos);
  CHECK(page.find("https://") == std::string::npos);
}

TEST_CASE("a bound that is missed is marked short in the verdict and its row", "[report_html]") {
  json r = small_report();
  r["stages"]["final_tet"]["dihedral_min"] = 19.5;
  r["stages"]["mesh_hex"]["materials"]["1"]["volume"] = 590.0;  // −1.7% of 600 mm³
  const std::string page = page_of(r, "report_html_short");
  CHECK(page.find("2 of 9 quality bounds short") != std::string::npos);
  CHECK(occurrences(page, "✗ short") == 2);
  CHECK(page.find("\u22121.67% CSF") != std::string::npos);
}

TEST_CASE("the bounds are the pipeline's: the improver's rescue bounds and the hex stage's quality floor and volume guard", "[report_html]") {
  const pipeline::report::QualityBounds b = pipeline::report::pipeline_bounds();
  CHECK(b.min_dihedral == 20);
  CHECK(b.max_dihedral == 150);
  CHECK(b.joe_liu == 0.3);
  CHECK(b.scaled_jacobian == 0.3);
  CHECK(b.condition == Approx(10));
  CHECK(b.volume_percent == Approx(1));
}

TEST_CASE("an earlier run's report (no tissues, no totals.stages) shows its stages in the documented order and its classes", "[report_html]") {
  json r = small_report();
  r.erase("tissues");
  r["totals"].erase("stages");
  const pipeline::report::Model m = pipeline::report::read_model(r);
  std::vector<std::string> names;
  for (const auto& s : m.stages) names.push_back(s.name);
  CHECK(names == std::vector<std::string>{"load", "segment", "mesh_grid", "mesh_tet", "improve", "write_tet", "mesh_hex", "pictures"});
  // The hex stage ran beside the tet stages from the end of mesh_grid on.
  CHECK(m.stages[6].overlapped);
  CHECK(m.stages[6].start == Approx(0.111));
  CHECK(m.stages[7].start == Approx(0.01 + 0.1 + 0.001 + 0.02 + 1.0 + 0.05));
  REQUIRE(m.tissues.size() == 4);
  CHECK(m.tissues[1].name == "CSF");
  CHECK(m.tissues[1].volume_ml == Approx(0.6));  // 300 voxels of 2 mm³
  CHECK(*m.tissues[1].tet_deviation_percent() == Approx(-0.5));
  const std::string page = page_of(r, "report_html_old");
  CHECK(stage_rows(page).size() == 8);
}

TEST_CASE("tissues are named by class and coloured like the label pictures, with their voxels and volumes", "[report_html]") {
  LabelVolume labels(Grid::axis_aligned({4, 2, 1}, {2, 1, 1}));
  labels.data = {0, 1, 1, 2, 3, 3, 3, 0};
  const json t = pipeline::tissues_json(labels, 4);
  REQUIRE(t.size() == 4);
  CHECK(t[3]["name"] == "WM");
  CHECK(t[3]["voxels"] == 3);
  CHECK(t[3]["volume_ml"].get<double>() == Approx(0.006));
  const auto c = picture::label_colour(1);
  CHECK(t[1]["colour"] == pipeline::html::hex_colour(c[0], c[1], c[2]));
  CHECK(pipeline::tissue_name(0, 3) == "background");
  CHECK(pipeline::tissue_name(2, 3) == "class 2");
  CHECK(pipeline::tissue_name(5, 4) == "class 5");
  // More labels than classes (a reused labels file): every label present is listed.
  CHECK(pipeline::tissues_json(labels, 2).size() == 4);
}

TEST_CASE("hewmesh report's rebuild refuses a folder without a report and a report that is not an object", "[report_html]") {
  const fs::path dir = test::scratch_dir("report_html_rebuild");
  CHECK_THROWS_AS(pipeline::rebuild_report_html(dir), Error);
  std::ofstream(dir / "report.json") << "[1, 2]";
  try {
    pipeline::rebuild_report_html(dir);
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidInput);
  }
  std::ofstream(dir / "report.json") << small_report().dump();
  pipeline::rebuild_report_html(dir);
  CHECK(fs::file_size(dir / "report.html") > 10000);
}
