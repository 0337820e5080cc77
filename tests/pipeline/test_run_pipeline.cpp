// run_pipeline on a small generated volume, with hooks that record what a caller sees: the stages in
// their documented order, each observed from start to finish, the outputs and report.json, the live
// views and a picture hook, cancellation after a finished stage, and parameters refused before any stage.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/pipeline/run_pipeline.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <set>

#include "test_support.h"

using namespace hewmesh;
namespace fs = std::filesystem;

namespace {

// 40³ voxels of 1.2 mm: a bright core, a mid shell and a dark shell (nested spheres) on a zero
// background, with Gaussian noise inside.
fs::path write_spheres(const fs::path& dir) {
  const int n = 40;
  Volume v(Grid::axis_aligned({n, n, n}, {1.2, 1.2, 1.2}, {-24, -24, -24}));
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 4.0);
  const double c = (n - 1) / 2.0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double r = std::sqrt((x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c));
        const double mean = r < 6 ? 150 : r < 11 ? 100 : r < 17 ? 50 : 0;
        v.at(x, y, z) = mean == 0 ? 0.0f : static_cast<float>(mean + noise(rng));
      }
  const fs::path file = dir / "spheres.nii.gz";
  io::write_volume(v, file);
  return file;
}

// What the hooks saw, in order: "started:<stage>", "progress:<stage>", "finished:<stage>", "notice".
struct Recorder {
  std::mutex mu;
  std::vector<std::string> events;
  std::vector<std::pair<std::string, double>> fractions;
  std::vector<std::string> notices;

  void add(const std::string& e) {
    std::lock_guard lock(mu);
    events.push_back(e);
  }
  pipeline::PipelineHooks hooks() {
    pipeline::PipelineHooks h;
    h.stage_started = [this](const std::string& stage) {
      add("started:" + stage);
      pipeline::StageObserver o;
      o.progress = [this, stage](double f, const std::string&) {
        std::lock_guard lock(mu);
        fractions.emplace_back(stage, f);
      };
      o.finished = [this, stage](const std::string&, double seconds) {
        CHECK(seconds >= 0);
        add("finished:" + stage);
      };
      return o;
    };
    h.notice = [this](const std::string& line) {
      std::lock_guard lock(mu);
      notices.push_back(line);
    };
    return h;
  }
  // The stages in the order they started.
  std::vector<std::string> started() {
    std::vector<std::string> out;
    for (const auto& e : events)
      if (e.rfind("started:", 0) == 0) out.push_back(e.substr(8));
    return out;
  }
};

pipeline::PipelineParams small_run(const fs::path& input, const fs::path& out) {
  pipeline::PipelineParams p;
  p.input = input;
  p.output_dir = out;
  p.mesh_step = 2;
  p.flow_steps = 5;
  p.formats = {"msh"};
  p.device = gpu::DeviceChoice::Cpu;
  return p;
}

bool has_temporaries(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".hewmesh-tmp-") != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("the pipeline runs its stages in the documented order, each observed from start to finish, and writes every output",
          "[pipeline]") {
  const fs::path dir = test::scratch_dir("pipeline_order");
  const fs::path out = dir / "out";
  Recorder rec;
  pipeline::PipelineReport report;
  pipeline::run_pipeline(small_run(write_spheres(dir), out), &report, rec.hooks());

  const std::vector<std::string> order = {"load", "segment", "mesh_grid", "mesh_tet", "smooth", "improve", "write_tet", "mesh_hex", "pictures"};
  CHECK(rec.started() == order);
  // Each stage finishes before the next one starts.
  std::vector<std::string> expected;
  for (const auto& s : order) {
    expected.push_back("started:" + s);
    expected.push_back("finished:" + s);
  }
  CHECK(rec.events == expected);
  // The segmentation reports its iterations as fractions in [0, 1], never going back.
  std::vector<double> seg;
  for (const auto& [stage, f] : rec.fractions)
    if (stage == "segment") seg.push_back(f);
  REQUIRE_FALSE(seg.empty());
  CHECK(std::is_sorted(seg.begin(), seg.end()));
  CHECK(seg.front() >= 0);
  CHECK(seg.back() <= 1);
  // Both meshes: the hex stage ran beside the tet stages and said so.
  CHECK(std::count(rec.notices.begin(), rec.notices.end(), "[mesh-hex] started beside the tet stages") == 1);

  for (const char* f : {"labels.nii.gz", "tet_raw.vtu", "tet.vtu", "tet.msh", "hex.vtu", "hex.msh", "report.json", "report.html",
                        "labels_axial.png", "labels_coronal.png", "labels_sagittal.png"}) {
    INFO(f);
    CHECK(fs::file_size(out / f) > 0);
  }
  CHECK_FALSE(has_temporaries(out));

  std::ifstream in(out / "report.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  CHECK(j["device"] == "cpu-reference");
  CHECK(j["parameters"]["mesh"] == "tet,hex");
  CHECK(j["parameters"]["formats"] == "msh");
  CHECK(j["parameters"]["from"] == "segment");
  CHECK(j["totals"]["overlapped_stages"] == nlohmann::json{"mesh_hex"});
  CHECK(j["stages"]["final_tet"]["inverted"] == 0);
  CHECK(j["stages"]["mesh_hex"]["inverted"] == 0);
  CHECK(j["stages"]["segment"]["classes"] == 4);
  CHECK(j["pictures"].size() == 3);
  // The typed report agrees with the file.
  REQUIRE(report.stages.size() == order.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    INFO(order[i]);
    CHECK(report.stages[i].stage == order[i]);
    CHECK(report.stages[i].overlapped == (order[i] == "mesh_hex"));
    CHECK(j["totals"]["stage_seconds"][order[i]].get<double>() == report.stages[i].seconds);
    // totals.stages: the same stages in run order, each starting after the one before it ended, except
    // the hex stage, which started beside the tet stages right after mesh_grid.
    const nlohmann::json& st = j["totals"]["stages"][i];
    CHECK(st["name"] == order[i]);
    CHECK(st["seconds"].get<double>() == report.stages[i].seconds);
    CHECK(st["overlapped"] == report.stages[i].overlapped);
    if (i > 0 && order[i] != "mesh_hex") {
      const nlohmann::json& prev = j["totals"]["stages"][order[i - 1] == "mesh_hex" ? i - 2 : i - 1];
      CHECK(st["start_seconds"].get<double>() >= prev["start_seconds"].get<double>() + prev["seconds"].get<double>() - 1e-3);
    }
  }
  CHECK(j["totals"]["stages"][7]["start_seconds"].get<double>() <= j["totals"]["stages"][3]["start_seconds"].get<double>());
  // The tissues: the four classes by name, their voxels adding up to the image, the volumes in mL.
  REQUIRE(j["tissues"].size() == 4);
  int64_t voxels = 0;
  for (int l = 0; l < 4; ++l) {
    const nlohmann::json& t = j["tissues"][static_cast<std::size_t>(l)];
    CHECK(t["label"] == l);
    CHECK(t["name"] == std::vector<std::string>{"background", "CSF", "GM", "WM"}[static_cast<std::size_t>(l)]);
    CHECK(t["voxels"] == j["stages"]["segment"]["class_voxels"][static_cast<std::size_t>(l)]);
    CHECK(t["volume_ml"].get<double>() == Approx(t["voxels"].get<double>() * 1.2 * 1.2 * 1.2 / 1000));
    voxels += t["voxels"].get<int64_t>();
  }
  CHECK(voxels == 40 * 40 * 40);
  CHECK(j["stages"]["segment"]["changed_history"].size() == j["stages"]["segment"]["energy_history"].size());
  CHECK(j["outputs"].get<std::vector<std::string>>() == report.outputs);
  const std::set<std::string> outputs(report.outputs.begin(), report.outputs.end());
  CHECK(outputs.count("tet.msh") == 1);
  CHECK(outputs.count("report.html") == 1);
  CHECK(report.device == "cpu-reference");
  CHECK(report.seconds > 0);
}

TEST_CASE("with live mesh views the hex stage runs after the tet stages, and a picture hook replaces the CPU slices", "[pipeline]") {
  const fs::path dir = test::scratch_dir("pipeline_live");
  const fs::path out = dir / "out";
  const fs::path input = write_spheres(dir);
  pipeline::PipelineParams p = small_run(input, out);
  p.formats = {};
  p.flow = flow::FlowKind::None;
  p.improve = false;
  Recorder rec;
  pipeline::PipelineHooks h = rec.hooks();
  int images = 0, labels = 0, tets = 0, hexes = 0;
  h.show_image = [&](const Volume& v) { images += v.grid.voxel_count() == 40 * 40 * 40; };
  h.show_labels = [&](const LabelVolume&) { ++labels; };
  h.show_tet = [&](const TetMesh& m) { tets += !m.tets.empty(); };
  h.show_hex = [&](const HexMesh& m) { hexes += !m.hexes.empty(); };
  h.write_pictures = [](const pipeline::PictureSources& src, const fs::path& folder) {
    CHECK(src.image != nullptr);
    CHECK(src.labels != nullptr);
    CHECK(src.tet != nullptr);
    CHECK(src.hex != nullptr);
    std::ofstream(folder / "own.png") << "picture";
    return std::vector<pipeline::Picture>{{"own.png", "the caller's picture"}};
  };
  pipeline::PipelineReport report;
  pipeline::run_pipeline(p, &report, h);

  CHECK(rec.started() == std::vector<std::string>{"load", "segment", "mesh_grid", "mesh_tet", "write_tet", "mesh_hex", "pictures"});
  CHECK(rec.notices.empty());  // no hex stage beside the tet stages, no device notice under Cpu
  CHECK(images == 1);
  CHECK(labels >= 2);  // the partition while it iterates, and the result
  CHECK(tets == 1);
  CHECK(hexes == 1);
  CHECK_FALSE(report.stages.back().overlapped);
  CHECK_FALSE(fs::exists(out / "tet_raw.vtu"));  // no later stage changes the tet mesh
  CHECK_FALSE(fs::exists(out / "labels_axial.png"));
  std::ifstream in(out / "report.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  CHECK(j["pictures"] == nlohmann::json::parse(R"([{"file": "own.png", "caption": "the caller's picture"}])"));
  CHECK_FALSE(j["totals"].contains("overlapped_stages"));
}

TEST_CASE("a cancellation after the segment stage stops the run with Error(Cancelled) and keeps the finished labels",
          "[pipeline]") {
  const fs::path dir = test::scratch_dir("pipeline_cancel");
  const fs::path out = dir / "out";
  Recorder rec;
  pipeline::PipelineHooks h = rec.hooks();
  std::atomic<bool> stop{false};
  auto started = h.stage_started;
  h.stage_started = [&](const std::string& stage) {
    pipeline::StageObserver o = started(stage);
    if (stage == "segment") {
      auto finished = o.finished;
      o.finished = [&stop, finished](const std::string& summary, double seconds) {
        finished(summary, seconds);
        stop = true;
      };
    }
    return o;
  };
  h.cancel_requested = [&] { return stop.load(); };
  pipeline::PipelineReport report;
  try {
    pipeline::run_pipeline(small_run(write_spheres(dir), out), &report, h);
    FAIL("run_pipeline returned although cancelled");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::Cancelled);
    CHECK(std::string(e.what()).find("mesh_grid") != std::string::npos);
  }
  CHECK(rec.started() == std::vector<std::string>{"load", "segment"});
  CHECK(report.stages.size() == 2);
  // The finished stage's file is complete; nothing of the stages after it, no temporary.
  const LabelVolume labels = io::read_labels(out / "labels.nii.gz");
  CHECK(labels.grid.voxel_count() == 40 * 40 * 40);
  CHECK(*std::max_element(labels.data.begin(), labels.data.end()) == 3);
  CHECK_FALSE(fs::exists(out / "tet_raw.vtu"));
  CHECK_FALSE(fs::exists(out / "report.json"));
  CHECK_FALSE(has_temporaries(out));
}

TEST_CASE("bad parameters are refused before any stage runs, and a stage's error names the stage", "[pipeline]") {
  const fs::path dir = test::scratch_dir("pipeline_refused");
  const fs::path input = write_spheres(dir);
  Recorder rec;
  auto refused = [&](pipeline::PipelineParams p, ErrorKind kind, const std::string& says) {
    try {
      pipeline::run_pipeline(p, nullptr, rec.hooks());
      FAIL("accepted: " << says);
    } catch (const Error& e) {
      CHECK(e.kind() == kind);
      CHECK_THAT(e.what(), Catch::Contains(says));
    }
  };
  pipeline::PipelineParams p = small_run(input, dir / "out");
  p.tet = p.hex = false;
  refused(p, ErrorKind::InvalidInput, "no mesh");
  p = small_run(input, dir / "out");
  p.formats = {"stl"};
  refused(p, ErrorKind::InvalidInput, "stl");
  p = small_run(input, dir / "out");
  p.classes = 1;
  refused(p, ErrorKind::InvalidInput, "2..255");
  p = small_run("", dir / "out");
  refused(p, ErrorKind::InvalidInput, "no input");
  CHECK(rec.events.empty());
  // Resuming from the mesh stage without labels: the segment stage fails, named.
  p = small_run(input, dir / "empty");
  p.from = pipeline::ResumeFrom::Mesh;
  refused(p, ErrorKind::InvalidInput, "stage segment:");
  CHECK(rec.started() == std::vector<std::string>{"load", "segment"});
}

TEST_CASE("resume stages parse from their names and back", "[pipeline]") {
  for (auto f : {pipeline::ResumeFrom::Segment, pipeline::ResumeFrom::Mesh, pipeline::ResumeFrom::Smooth})
    CHECK(pipeline::parse_resume_from(pipeline::to_string(f)) == f);
  CHECK_THROWS_AS(pipeline::parse_resume_from("pictures"), Error);
}

TEST_CASE("the auto mesh step is 3 voxels, and with a head the step whose cells are nearest 3 mm", "[pipeline]") {
  pipeline::PipelineParams p;
  const auto grid = [](double x, double y, double z) { return Grid::axis_aligned({64, 64, 64}, {x, y, z}); };
  REQUIRE(p.mesh_step == 0);  // the default is auto
  CHECK(pipeline::resolve_mesh_step(p, grid(1, 1, 1)) == 3);
  CHECK(pipeline::resolve_mesh_step(p, grid(2, 2, 2)) == 3);  // no head: voxels, as before
  p.head = segment::HeadParams{};
  CHECK(pipeline::resolve_mesh_step(p, grid(1, 1, 1)) == 3);
  CHECK(pipeline::resolve_mesh_step(p, grid(0.9570312, 0.9570312, 1.5)) == 3);  // the head CT: finest axis
  CHECK(pipeline::resolve_mesh_step(p, grid(1, 1, 3)) == 3);                   // the 3 mm BrainWeb head's slices
  CHECK(pipeline::resolve_mesh_step(p, grid(2, 2, 2)) == 2);
  CHECK(pipeline::resolve_mesh_step(p, grid(1.5, 1.5, 1.5)) == 2);
  CHECK(pipeline::resolve_mesh_step(p, grid(3, 3, 3)) == 1);
  CHECK(pipeline::resolve_mesh_step(p, grid(0.5, 0.5, 0.5)) == 6);
  CHECK(pipeline::resolve_mesh_step(p, grid(0.1, 0.1, 0.1)) == 16);  // at most 16
  p.mesh_step = 4;  // given: kept
  CHECK(pipeline::resolve_mesh_step(p, grid(2, 2, 2)) == 4);
}
