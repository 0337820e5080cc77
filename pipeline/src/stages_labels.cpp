// The stages up to the meshing grid: load, segment (or reuse the labels), mesh_grid.
#include <hewmesh/error.h>
#include <hewmesh/gpu/segment_gpu.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/mesh/downsample_labels.h>
#include <hewmesh/pipeline/device_policy.h>
#include <hewmesh/pipeline/head_report.h>
#include <hewmesh/pipeline/mesh_postprocess.h>
#include <hewmesh/pipeline/run_report.h>
#include <hewmesh/pipeline/tissue_labels.h>
#include <hewmesh/segment/head_tissues.h>
#include <hewmesh/segment/head_topology.h>
#include <hewmesh/segment/segment.h>

#include <fmt/format.h>

#include <algorithm>
#include <memory>

#include "run_state.h"

namespace fs = std::filesystem;

namespace hewmesh::pipeline::detail {

namespace {

// The image given in memory, checked as read_volume checks a file's voxels.
nlohmann::json given_image(const RunState& s) {
  const Volume& v = s.image;
  const std::string name = s.p.input.empty() ? std::string("<memory>") : s.p.input.string();
  if (v.grid.voxel_count() <= 0 || v.data.size() != static_cast<std::size_t>(v.grid.voxel_count()))
    fail(ErrorKind::InvalidInput, name + ": the image has no voxels or its data does not match its dims");
  if (const int64_t bad = io::count_nonfinite(v); bad > 0)
    fail(ErrorKind::InvalidInput, fmt::format("{}: {} NaN/Inf voxels; expected finite intensities", name, bad));
  return {{"path", name},
          {"format", "memory"},
          {"type", to_string(v.source_type)},
          {"dims", v.grid.dims},
          {"spacing", v.grid.spacing},
          {"orientation", io::orientation_codes(v.grid.voxel_to_world)},
          {"checksum", memory_checksum(v.data.data(), v.data.size() * sizeof(float))}};
}

// The run's tissue table once its labels are known (relabelling them by params.tissues when `relabel`),
// and how the mesh files name them: by the table, or with SimNIBS tags and no table by the
// segmentation's class names. Returns the relabelling's report ({} without a table).
nlohmann::json adopt_tissues(RunState& s, bool relabel, const std::string& what) {
  nlohmann::json j = nlohmann::json::object();
  if (s.p.tissues) {
    if (relabel) s.labels = relabel_by_table(s.labels, *s.p.tissues, s.p.labels_from.unlisted, what, &j);
    s.tissues = *s.p.tissues;
  }
  const bool class_names = s.tissues.empty() && s.p.tags == io::MeshTags::SimNIBS && !s.p.labels_from.given();
  s.write.tissues = class_names ? segmentation_tissue_table(s.p.classes) : s.tissues;
  s.write.tags = s.p.tags;
  s.write.msh = s.p.msh_version;
  return j;
}

nlohmann::json report_tissues(const RunState& s) {
  return s.tissues.empty() ? tissues_json(s.labels, s.p.classes) : tissues_json(s.labels, s.tissues);
}

// From Mesh with labels_from: another tool's labels (or probability maps) as the run's labels, on the
// input image's grid, written to labels.nii.gz as they are meshed.
StageEnd labels_from_elsewhere(RunState& s) {
  const TissueSource& src = s.p.labels_from;
  nlohmann::json j = nlohmann::json::object();
  core::TissueTable table = s.p.tissues.value_or(core::TissueTable{});
  s.labels = read_tissue_labels(src, table, s.p.read, &j);
  const std::string what = src.labels.empty() ? "--prob " + src.prob : src.labels.string();
  if (!s.labels.grid.same_geometry(s.image.grid))
    fail(ErrorKind::InvalidInput, what + ": its grid differs from the input image's; give the image the labels were made "
                                         "on, or none (the labels are then their own image)");
  s.tissues = table;
  adopt_tissues(s, false, what);
  s.writes.add("segment", [copy = std::make_shared<const LabelVolume>(s.labels), path = s.dir / "labels.nii.gz"] {
    io::write_labels(*copy, path);
  });
  s.json()["stages"]["segment"] = {{"reused", what}, {"labels_from", j}, {"output", "labels.nii.gz"}};
  s.json()["tissues"] = report_tissues(s);
  if (s.hooks.show_labels) s.hooks.show_labels(s.labels);
  return {fmt::format("{} -> labels.nii.gz ({} tissues)", what, table.tissues.size())};
}

// The head tissue table for the run's head labels (made here or reused). SimNIBS has no air tissue: its
// head models leave the cavities out of the mesh, and so does this.
void adopt_head_tissues(RunState& s) {
  s.tissues = head_tissue_table();
  if (s.p.tags == io::MeshTags::SimNIBS) {
    for (uint16_t& l : s.labels.data)
      if (l == segment::kHeadAir) l = segment::kHeadBackground;
    std::erase_if(s.tissues.tissues, [](const core::Tissue& t) { return t.label == segment::kHeadAir; });
  }
  adopt_tissues(s, false, "the head model");
}

// The head model's tissues (segment_head) as the run's labels, named by the head tissue table.
StageEnd segment_head_image(RunState& s, const Progress& progress) {
  segment::HeadParams hp = *s.p.head;
  hp.intensity.method = s.p.method;
  hp.intensity.lambda = s.p.lambda;
  hp.intensity.bias = s.p.bias;
  hp.intensity.bias_select = s.p.bias_select;
  hp.intensity.seed = s.p.seed;
  hp.intensity.max_iterations = s.p.max_iterations;
  hp.intensity.progress = [&](const segment::SegmentIteration& it) {
    progress.check_cancelled();
    progress.report(std::min(1.0, double(it.iteration) / s.p.max_iterations),
                    fmt::format("iteration {}: energy {:.6g}, {} voxels moved", it.iteration, it.energy, it.changed));
  };
  segment::HeadResult r = segment::segment_head(s.image, hp);
  s.labels = std::move(r.labels);
  adopt_head_tissues(s);
  s.writes.add("segment", [copy = std::make_shared<const LabelVolume>(s.labels), path = s.dir / "labels.nii.gz"] {
    io::write_labels(*copy, path);
  });
  if (s.hooks.show_labels) s.hooks.show_labels(s.labels);
  s.json()["tissues"] = report_tissues(s);
  s.json()["stages"]["segment"] = {{"method", "head model"}, {"output", "labels.nii.gz"}};
  s.json()["head"] = head_report_json(r.report);
  const segment::HeadReport& rep = r.report;
  return {fmt::format("head model from a {}{}: {} forbidden contact pairs before, {} after; skull {} -> labels.nii.gz",
                      rep.modality == segment::HeadModality::CT ? "CT" : "T1", rep.brain_extracted ? " (brain only)" : "",
                      rep.topology.forbidden_before.size(), rep.topology.forbidden_after.size(),
                      rep.topology.skull_closed ? "closed" : "open")};
}

}  // namespace

StageEnd load_input(RunState& s, const Progress&) {
  io::VolumeFileInfo info;
  if (s.image_given) {
    s.json()["input"] = given_image(s);
    info.format = "memory";
    info.type = s.image.source_type;
  } else {
    s.image = io::read_volume(s.p.input, s.p.read, &info);
    s.json()["input"] = {{"path", fs::absolute(s.p.input).string()},
                         {"format", info.format},
                         {"type", to_string(info.type)},
                         {"dims", s.image.grid.dims},
                         {"spacing", s.image.grid.spacing},
                         {"orientation", info.orientation},
                         {"checksum", file_checksum(s.p.input)}};
  }
  const auto& g = s.image.grid;
  s.mesh_step = resolve_mesh_step(s.p, g);
  if (s.hooks.show_image) s.hooks.show_image(s.image);
  return {fmt::format("{}x{}x{} voxels of {:.4g}x{:.4g}x{:.4g} mm ({}, {})", g.dims[0], g.dims[1], g.dims[2], g.spacing[0],
                      g.spacing[1], g.spacing[2], info.format, to_string(info.type))};
}

StageEnd segment_image(RunState& s, const Progress& progress) {
  if (s.p.head) return segment_head_image(s, progress);
  segment::SegmentParams p;
  p.method = s.p.method;
  p.classes = s.p.classes;
  p.lambda = s.p.lambda;
  p.bias = s.p.bias;
  p.bias_select = s.p.bias_select;
  p.seed = s.p.seed;
  p.max_iterations = s.p.max_iterations;
  p.progress = [&](const segment::SegmentIteration& it) {
    progress.check_cancelled();
    if (s.hooks.show_labels && it.snapshot) s.hooks.show_labels(it.snapshot());
    progress.report(std::min(1.0, double(it.iteration) / p.max_iterations),
                    fmt::format("iteration {}: energy {:.6g}, change {:.2e}, {} voxels moved", it.iteration, it.energy,
                                it.relative_change, it.changed));
  };
  gpu::Context* dev = segmentation_device(s.p.device, s.ctx.get());
  segment::SegmentResult r = dev ? gpu::segment_volume_gpu(*dev, s.image, nullptr, p) : segment::segment_volume(s.image, nullptr, p);
  s.labels = std::move(r.labels);
  const nlohmann::json relabelled = adopt_tissues(s, true, "the segmentation");
  // Written beside the meshing stages from a copy (the hex stage and the live view read s.labels).
  s.writes.add("segment", [copy = std::make_shared<const LabelVolume>(s.labels), path = s.dir / "labels.nii.gz"] {
    io::write_labels(*copy, path);
  });
  if (s.hooks.show_labels) s.hooks.show_labels(s.labels);
  s.json()["tissues"] = report_tissues(s);
  const segment::SegmentReport& rep = r.report;
  s.json()["stages"]["segment"] = {{"method", to_string(rep.method)},
                                   {"classes", rep.classes},
                                   {"lambda", rep.lambda},
                                   {"omega", rep.omega},
                                   {"bias", rep.bias},
                                   {"bias_mode", rep.bias_mode},
                                   {"bias_degree", rep.bias_degree},
                                   {"bias_log_sd", rep.bias_log_sd},
                                   {"bias_reason", rep.bias_reason},
                                   {"class_volumes_mm3", rep.class_volumes_mm3},
                                   {"iterations", rep.iterations},
                                   {"converged", rep.converged},
                                   {"energy_history", rep.energy_history},
                                   {"changed_history", rep.changed_history},
                                   {"centroids", rep.centroids},
                                   {"class_voxels", rep.class_voxels},
                                   {"merged_segments", rep.merged_segments},
                                   {"seconds", rep.seconds},
                                   {"seconds_per_iteration", rep.seconds_per_iteration},
                                   {"device", rep.device},
                                   {"output", "labels.nii.gz"}};
  if (!relabelled.empty()) s.json()["stages"]["segment"]["tissue_table"] = relabelled;
  return {fmt::format("{} iterations, {} classes -> labels.nii.gz", rep.iterations, rep.classes)};
}

StageEnd reuse_labels(RunState& s, const Progress&) {
  if (s.p.labels_from.given()) return labels_from_elsewhere(s);
  fs::path f = s.dir / "labels.nii.gz";
  if (!fs::exists(f)) fail(ErrorKind::InvalidInput, f.string() + ": not found; --from mesh needs a finished segment stage");
  s.labels = io::read_labels(f);
  if (!s.labels.grid.same_geometry(s.image.grid))
    fail(ErrorKind::InvalidInput, f.string() + ": its grid differs from the input's; rerun from segment");
  s.json()["stages"]["segment"] = {{"reused", "labels.nii.gz"}};
  if (s.p.head) adopt_head_tissues(s);  // a head run's labels keep their head tissue table
  else if (const nlohmann::json j = adopt_tissues(s, true, f.string()); !j.empty()) s.json()["stages"]["segment"]["tissue_table"] = j;
  s.json()["tissues"] = report_tissues(s);
  if (s.hooks.show_labels) s.hooks.show_labels(s.labels);
  return {"reused labels.nii.gz"};
}

StageEnd make_mesh_grid(RunState& s, const Progress&) {
  const std::array<int, 3> steps = mesh::isotropic_steps(s.labels.grid, s.mesh_step);
  nlohmann::json grid_report;
  if (s.p.head) {
    // A layer thinner than a cell of the meshing grid can vanish in the majority vote: the head's rules
    // are enforced again at the meshing resolution, and the tissues' volumes balanced back to the labels'
    // under them (head_meshing_grid; not on a brain-only model).
    segment::HeadTopologyParams tp = s.p.head->topology_params;
    tp.allow_openings = s.p.head->allow_openings;
    s.mesh_labels = head_meshing_grid(s.labels, s.mesh_step, tp, &grid_report);
  } else {
    s.mesh_labels = mesh::downsample_labels(s.labels, steps);
  }
  const auto& g = s.mesh_labels.grid;
  s.json()["stages"]["mesh_grid"] = {
      {"step", s.mesh_step}, {"step_auto", s.p.mesh_step == 0}, {"steps", steps}, {"dims", g.dims}, {"spacing", g.spacing}};
  for (const auto& [k, v] : grid_report.items()) s.json()["stages"]["mesh_grid"][k] = v;
  return {fmt::format("step {}{}: {}x{}x{} voxels", s.mesh_step, s.p.mesh_step == 0 ? " (auto)" : "", g.dims[0], g.dims[1], g.dims[2])};
}

}  // namespace hewmesh::pipeline::detail
