// mesh_hex_adaptive: 3-refinement of a voxel lattice by sheet insertion (pillowing each slab of the
// refined set, one axis at a time), then the uniform pipeline's pillowing, move and optimisation. Why
// this scheme and not the hybrid octree dual: see the header (in short, pillowing cannot break
// conformity, so no transition template table is needed, and every interface stays among voxel cubes).
// The refinement machinery is shared with mesh_hex_octree (2-refinement): hex_sheet_refinement.h.
#include "hex_sheet_refinement.h"

#include <hewmesh/error.h>
#include <hewmesh/mesh/mesh_hex_adaptive.h>
#include <hewmesh/core/stopwatch.h>


namespace hewmesh::mesh {

HexMesh mesh_hex_adaptive(const LabelVolume& labels, const MeshHexAdaptiveParams& params, MeshHexAdaptiveReport* report,
                          const Progress& progress) {
  const core::Stopwatch t0;
  if (params.levels < 0 || params.levels > 4)
    fail(ErrorKind::InvalidInput, "adaptive hex meshing: levels must be in [0, 4] (coarsest cube 3^levels voxels)");
  if (params.hex.contour.mesh_background)
    fail(ErrorKind::InvalidInput, "adaptive hex meshing: mesh_background is not supported (label 0 is the outside)");
  const auto& tr = params.transition;
  if (!(tr[0] < 0.6 && tr[0] > tr[1] && tr[1] > tr[2] && tr[2] > 0))
    fail(ErrorKind::InvalidInput, "adaptive hex meshing: transition thicknesses must decrease (x > y > z > 0) and x < 0.6");
  if (params.relax_iterations < 0) fail(ErrorKind::InvalidInput, "adaptive hex meshing: relax_iterations must be >= 0");
  if (!(params.hex.mass_centre_weight >= 0 && params.hex.mass_centre_weight <= 1))
    fail(ErrorKind::InvalidInput, "adaptive hex meshing: mass_centre_weight must be in [0, 1]");
  MeshHexAdaptiveReport r;
  const LabelVolume repaired = repair_hex_labels(labels, params.hex.contour, &r.contour);
  detail::SheetScheme scheme;
  scheme.ratio = 3;
  scheme.slabs_per_group = 1;
  scheme.margin = 1;
  // Every slab one cube thick needs a manifold boundary (close_edges), and one-cube gaps are filled.
  scheme.close = [](detail::CubeSet& s) {
    detail::close_edges(s);
    detail::fill_gaps(s);
  };
  detail::SheetMeshStats st;
  HexMesh m = detail::sheet_refined_hex_mesh(repaired, params.levels, scheme, params.transition, params.relax_iterations,
                                             params.untangle, params.untangling, params.hex, st, progress);
  r.refined_cubes = std::move(st.refined_cubes);
  r.cube_size = std::move(st.cube_size);
  r.lattice_hexes = st.lattice_hexes;
  r.hexes_before_pillow = st.hexes_before_pillow;
  r.voxel_hexes = st.voxel_hexes;
  r.untangling = st.untangling;
  r.pillowing = st.pillowing;
  r.move = st.move;
  r.optimization = st.optimization;
  r.quality = std::move(st.quality);
  r.refine_seconds = st.refine_seconds + r.contour.seconds;
  r.seconds = t0.seconds();
  if (report) *report = std::move(r);
  return m;
}

}  // namespace hewmesh::mesh
