#include <hewmesh/error.h>
#include <hewmesh/mesh/mesh_hex.h>

#include <chrono>

namespace hewmesh::mesh {

HexMesh mesh_hex(const LabelVolume& labels, const MeshHexParams& params, MeshHexReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(params.mass_centre_weight >= 0 && params.mass_centre_weight <= 1))
    fail(ErrorKind::InvalidInput, "hex meshing: mass_centre_weight must be in [0, 1]");
  MeshHexReport r;
  DualContourHexParams contour = params.contour;
  contour.mass_centre_weight = 0;
  std::vector<Eigen::Vector3d> targets;
  HexMesh m = dual_contour_hex(labels, contour, &r.contour, &targets);
  // Without pillowing the boundary vertices cannot move without flattening doublets much; they still go
  // as far as move_towards allows.
  if (params.pillow) pillow_hex(m, params.pillowing, &r.pillowing);
  for (std::size_t v = 0; v < targets.size(); ++v)
    targets[v] = m.vertices[v] + params.mass_centre_weight * (targets[v] - m.vertices[v]);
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
  if (params.mass_centre_weight > 0) quality::move_towards(m, targets, params.move, &r.move);
  if (params.optimize) quality::optimize_hex(m, params.optimization, &r.optimization);
  r.quality = quality::measure_hex_quality(m);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (report) *report = std::move(r);
  return m;
}

}  // namespace hewmesh::mesh
