// run_pipeline with tissue tables: a segmentation's classes merged and named by a table (labels.nii.gz,
// report.json and the mesh files follow it), another tool's labels meshed from mesh, and the parameters
// that cannot go together refused before any stage.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/io/tissue_table_io.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/pipeline/run_pipeline.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "test_support.h"

using namespace hewmesh;
namespace fs = std::filesystem;

namespace {

// 32³ voxels: a bright core, a mid shell and a dark shell on a zero background (no noise).
Volume spheres() {
  const int n = 32;
  Volume v(Grid::axis_aligned({n, n, n}, {1.5, 1.5, 1.5}));
  const double c = (n - 1) / 2.0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double r = std::sqrt((x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c));
        v.at(x, y, z) = r < 5 ? 150.0f : r < 9 ? 100.0f : r < 13 ? 50.0f : 0.0f;
      }
  return v;
}

pipeline::PipelineParams quick(const fs::path& input, const fs::path& out) {
  pipeline::PipelineParams p;
  p.input = input;
  p.output_dir = out;
  p.hex = false;
  p.mesh_step = 2;
  p.flow = flow::FlowKind::None;
  p.improve = false;
  p.formats = {"msh"};
  p.device = gpu::DeviceChoice::Cpu;
  return p;
}

nlohmann::json report(const fs::path& dir) {
  std::ifstream in(dir / "report.json");
  return nlohmann::json::parse(in);
}

std::set<uint16_t> values(const LabelVolume& l) { return {l.data.begin(), l.data.end()}; }

std::string slurp(const fs::path& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

TEST_CASE("a tissue table merges and names a segmentation's classes in the labels, the report and the meshes", "[pipeline][tissues]") {
  const fs::path dir = test::scratch_dir("pipeline_tissue_classes");
  io::write_volume(spheres(), dir / "spheres.nii.gz");
  pipeline::PipelineParams p = quick(dir / "spheres.nii.gz", dir / "out");
  p.tissues = io::parse_tissue_table("0 background\n1 shell merge: 1\n5 brain #ff0000 merge: 2, 3\n", "classes.txt");
  pipeline::run_pipeline(p, nullptr);
  CHECK(values(io::read_labels(dir / "out" / "labels.nii.gz")) == std::set<uint16_t>{0, 1, 5});
  const auto r = report(dir / "out");
  REQUIRE(r["tissues"].size() == 3);
  CHECK(r["tissues"][1]["name"] == "shell");
  CHECK(r["tissues"][2]["name"] == "brain");
  CHECK(r["tissues"][2]["sources"] == nlohmann::json({2, 3}));
  CHECK(r["tissues"][2]["table_colour"] == "#ff0000");
  CHECK(r["stages"]["mesh_tet"]["materials"]["5"]["name"] == "brain");
  const std::string msh = slurp(dir / "out" / "tet.msh");
  CHECK(msh.find("3 5 \"brain\"") != std::string::npos);
  CHECK(msh.find("2 1 \"shell|brain\"") != std::string::npos);
  CHECK(io::read_tet_mesh(dir / "out" / "tet.vtu").material_list() == std::vector<uint16_t>{1, 5});
}

TEST_CASE("another tool's labels are meshed from mesh, relabelled by the table, on the input's grid", "[pipeline][tissues]") {
  const fs::path dir = test::scratch_dir("pipeline_tissue_foreign");
  const Volume image = spheres();
  io::write_volume(image, dir / "t1.nii.gz");
  LabelVolume aseg(image.grid);
  for (std::size_t i = 0; i < image.data.size(); ++i)
    aseg.data[i] = image.data[i] > 120 ? 41 : image.data[i] > 70 ? 42 : image.data[i] > 20 ? 24 : 0;
  io::write_labels(aseg, dir / "aseg.nii.gz");
  pipeline::PipelineParams p = quick(dir / "t1.nii.gz", dir / "out");
  p.from = pipeline::ResumeFrom::Mesh;
  p.labels_from.labels = dir / "aseg.nii.gz";
  p.tissues = io::parse_tissue_table("1 WM merge: 2, 41\n2 GM merge: 3, 42\n3 CSF merge: 24\n", "t.txt");
  p.tags = io::MeshTags::SimNIBS;
  pipeline::run_pipeline(p, nullptr);
  CHECK(values(io::read_labels(dir / "out" / "labels.nii.gz")) == std::set<uint16_t>{0, 1, 2, 3});
  const auto r = report(dir / "out");
  CHECK(r["stages"]["segment"]["reused"] == (dir / "aseg.nii.gz").string());
  CHECK(r["stages"]["segment"]["labels_from"]["unlisted_voxels"] == 0);
  const std::string msh = slurp(dir / "out" / "tet.msh");
  CHECK(msh.find("2 1001 \"WM_surface\"") != std::string::npos);
  CHECK(msh.find("2 1003 \"CSF_surface\"") != std::string::npos);

  // Unlisted labels: an error naming them, or background.
  p.tissues = io::parse_tissue_table("1 WM merge: 41\n2 GM merge: 42\n", "t.txt");
  CHECK_THROWS_WITH(pipeline::run_pipeline(p, nullptr), Catch::Contains("label 24") && Catch::Contains("t.txt"));
  p.labels_from.unlisted = core::UnlistedLabels::Background;
  pipeline::run_pipeline(p, nullptr);
  CHECK(values(io::read_labels(dir / "out" / "labels.nii.gz")) == std::set<uint16_t>{0, 1, 2});

  // Another grid than the input image's, and labels from elsewhere without --from mesh, are refused.
  LabelVolume small(Grid::axis_aligned({8, 8, 8}, {1, 1, 1}));
  small.data.assign(small.data.size(), 41);
  io::write_labels(small, dir / "small.nii.gz");
  p.labels_from.labels = dir / "small.nii.gz";
  CHECK_THROWS_WITH(pipeline::run_pipeline(p, nullptr), Catch::Contains("its grid differs from the input image's"));
  p.from = pipeline::ResumeFrom::Segment;
  CHECK_THROWS_WITH(pipeline::run_pipeline(p, nullptr), Catch::Contains("--from mesh"));
}
