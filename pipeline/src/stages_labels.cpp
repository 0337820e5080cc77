// The stages up to the meshing grid: load, segment (or reuse the labels), mesh_grid.
#include <hewmesh/error.h>
#include <hewmesh/gpu/segment_gpu.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/mesh/downsample_labels.h>
#include <hewmesh/pipeline/device_policy.h>
#include <hewmesh/pipeline/run_report.h>
#include <hewmesh/segment/segment.h>

#include <fmt/format.h>

#include <algorithm>
#include <memory>

#include "run_state.h"

namespace fs = std::filesystem;

namespace hewmesh::pipeline::detail {

StageEnd load_input(RunState& s, const Progress&) {
  io::VolumeFileInfo info;
  s.image = io::read_volume(s.p.input, s.p.read, &info);
  const auto& g = s.image.grid;
  if (s.hooks.show_image) s.hooks.show_image(s.image);
  s.json()["input"] = {{"path", fs::absolute(s.p.input).string()},
                       {"format", info.format},
                       {"type", to_string(info.type)},
                       {"dims", g.dims},
                       {"spacing", g.spacing},
                       {"orientation", info.orientation},
                       {"checksum", file_checksum(s.p.input)}};
  return {fmt::format("{}x{}x{} voxels of {:.4g}x{:.4g}x{:.4g} mm ({}, {})", g.dims[0], g.dims[1], g.dims[2], g.spacing[0],
                      g.spacing[1], g.spacing[2], info.format, to_string(info.type))};
}

StageEnd segment_image(RunState& s, const Progress& progress) {
  segment::SegmentParams p;
  p.method = s.p.method;
  p.classes = s.p.classes;
  p.lambda = s.p.lambda;
  p.bias = s.p.bias;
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
  // Written beside the meshing stages from a copy (the hex stage and the live view read s.labels).
  s.writes.add("segment", [copy = std::make_shared<const LabelVolume>(s.labels), path = s.dir / "labels.nii.gz"] {
    io::write_labels(*copy, path);
  });
  if (s.hooks.show_labels) s.hooks.show_labels(s.labels);
  const segment::SegmentReport& rep = r.report;
  s.json()["stages"]["segment"] = {{"method", to_string(rep.method)},
                                   {"classes", rep.classes},
                                   {"lambda", rep.lambda},
                                   {"omega", rep.omega},
                                   {"bias", rep.bias},
                                   {"iterations", rep.iterations},
                                   {"converged", rep.converged},
                                   {"energy_history", rep.energy_history},
                                   {"centroids", rep.centroids},
                                   {"class_voxels", rep.class_voxels},
                                   {"merged_segments", rep.merged_segments},
                                   {"seconds", rep.seconds},
                                   {"seconds_per_iteration", rep.seconds_per_iteration},
                                   {"device", rep.device},
                                   {"output", "labels.nii.gz"}};
  return {fmt::format("{} iterations, {} classes -> labels.nii.gz", rep.iterations, rep.classes)};
}

StageEnd reuse_labels(RunState& s, const Progress&) {
  fs::path f = s.dir / "labels.nii.gz";
  if (!fs::exists(f)) fail(ErrorKind::InvalidInput, f.string() + ": not found; --from mesh needs a finished segment stage");
  s.labels = io::read_labels(f);
  if (!s.labels.grid.same_geometry(s.image.grid))
    fail(ErrorKind::InvalidInput, f.string() + ": its grid differs from the input's; rerun from segment");
  s.json()["stages"]["segment"] = {{"reused", "labels.nii.gz"}};
  if (s.hooks.show_labels) s.hooks.show_labels(s.labels);
  return {"reused labels.nii.gz"};
}

StageEnd make_mesh_grid(RunState& s, const Progress&) {
  s.mesh_labels = mesh::downsample_labels(s.labels, s.p.mesh_step);
  const auto& g = s.mesh_labels.grid;
  s.json()["stages"]["mesh_grid"] = {{"step", s.p.mesh_step}, {"dims", g.dims}, {"spacing", g.spacing}};
  return {fmt::format("step {}: {}x{}x{} voxels", s.p.mesh_step, g.dims[0], g.dims[1], g.dims[2])};
}

}  // namespace hewmesh::pipeline::detail
