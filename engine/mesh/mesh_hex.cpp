#include <hewmesh/error.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>

#include <algorithm>
#include <cmath>

namespace hewmesh::mesh {

HexMesh mesh_hex(const LabelVolume& labels, const MeshHexParams& params, MeshHexReport* report, const Progress& progress) {
  const core::Stopwatch t0;
  core::ProgressMeter meter(progress);
  if (!(params.mass_centre_weight >= 0 && params.mass_centre_weight <= 1))
    fail(ErrorKind::InvalidInput, "hex meshing: mass_centre_weight must be in [0, 1]");
  MeshHexReport r;
  DualContourHexParams contour = params.contour;
  contour.mass_centre_weight = 0;
  std::vector<Eigen::Vector3d> targets;
  HexMesh m = dual_contour_hex(labels, contour, &r.contour, &targets);
  // Without pillowing the boundary vertices cannot move without flattening doublets much; they still go
  // as far as move_towards allows.
  meter.check_cancelled();
  meter.report(0.05, "contoured");
  if (params.pillow) pillow_hex(m, params.pillowing, &r.pillowing);
  meter.check_cancelled();
  meter.report(0.1, "pillowed");
  for (std::size_t v = 0; v < targets.size(); ++v)
    targets[v] = m.vertices[v] + params.mass_centre_weight * (targets[v] - m.vertices[v]);
  if (params.interface_targets) {
    const core::Stopwatch tt;
    const std::size_t n = targets.size();
    params.interface_targets(m, targets, meter.part(0.1, 0.5));
    if (targets.size() != n) fail(ErrorKind::Internal, "hex meshing: interface_targets changed the number of targets");
    r.targets_seconds = tt.seconds();
  }
  std::vector<Eigen::Vector3d> start(m.vertices.begin(), m.vertices.begin() + static_cast<std::ptrdiff_t>(targets.size()));
  const std::vector<Eigen::Vector3d> goal = targets;
  // Each inner copy follows its boundary vertex (pillow hex corner k is the copy of corner k + 4), so
  // that the thin pillow layer moves with the boundary instead of being squashed by it.
  if (params.pillow && params.move_copies) {
    const std::size_t originals = targets.size();
    targets.resize(m.vertices.size());
    for (std::size_t v = originals; v < targets.size(); ++v) targets[v] = m.vertices[v];
    for (std::size_t h = static_cast<std::size_t>(r.contour.hexes); h < m.hexes.size(); ++h)
      for (int k = 0; k < 4; ++k) {
        const auto c = static_cast<std::size_t>(m.hexes[h][static_cast<std::size_t>(k)]);
        const auto v = static_cast<std::size_t>(m.hexes[h][static_cast<std::size_t>(k + 4)]);
        if (c >= originals && v < originals) targets[c] = m.vertices[c] + (targets[v] - m.vertices[v]);
      }
  }
  if (params.mass_centre_weight > 0 || params.interface_targets)
    quality::move_towards_in_rounds(m, targets, params.move_rounds, params.move, &r.move, meter.part(0.5, 0.75));
  if (params.optimize) quality::optimize_hex(m, params.optimization, &r.optimization, meter.part(0.75, 0.97));
  double d2 = 0, g2 = 0;
  for (std::size_t v = 0; v < goal.size(); ++v) {
    if ((goal[v] - start[v]).squaredNorm() <= 1e-24) continue;
    const double d = (m.vertices[v] - start[v]).norm(), g = (m.vertices[v] - goal[v]).norm();
    ++r.targeted_vertices;
    d2 += d * d, g2 += g * g;
    r.displacement_max = std::max(r.displacement_max, d);
    r.target_gap_max = std::max(r.target_gap_max, g);
  }
  if (r.targeted_vertices > 0) {
    r.displacement_rms = std::sqrt(d2 / double(r.targeted_vertices));
    r.target_gap_rms = std::sqrt(g2 / double(r.targeted_vertices));
  }
  r.quality = core::measure_hex_quality(m);
  r.seconds = t0.seconds();
  meter.report(1, "done");
  if (report) *report = std::move(r);
  return m;
}

}  // namespace hewmesh::mesh
