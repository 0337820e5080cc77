// GHO smoothing of a tet mesh's material interfaces and outer boundary, with the interior following.
//
// 1. Extract the surface network: every tet face between two materials (kept once, oriented out of the
//    larger label) and every boundary face of a non-background tet, on one shared vertex array.
// 2. Run the surface flow (smooth_surface, gho_flow.h); junction curves stay fixed (surface_topology.h).
// 2b. (gate_rounds > 0) The interface vertices go to their flow positions in gate_rounds rounds: each
//    round moves every vertex (in index order) towards its flow position, the step halved up to 3 times
//    until no tet around it has a Joe–Liu below min(the worst around it before the move, gate_joe_liu),
//    and is kept at its position otherwise; gate_sweeps centroid sweeps (step 3's, under the volume
//    floor) follow each round. Where a move would flatten tets (a staircase corner's caps, a thin layer,
//    a face pulled onto its apex) the vertex stops short, so the mesh keeps most of its quality and the
//    improver has a third less work (docs/benchmarks/pipeline.md, 2026-12-25); step 5 then restores the
//    volumes. gate_rounds = 0: the vertices go straight to the flow's positions.
// 3. The interior follows (params.interior). Harmonic: the interior displacements are the
//    harmonic extension of the interface displacement (graph Laplacian, CG), a tet that this would put
//    below its floor min(its volume before, min_volume_fraction · its input volume) getting its interior
//    vertices back; then `relax_sweeps` umbrella sweeps, parallel over a vertex colouring, each move
//    (towards the neighbours' centroid, halved up to 2 times) kept only if no tet falls below its floor
//    and the star's worst Joe–Liu ends at least min(its value before, good_quality). Centroid (default): the
//    earlier Gauss–Seidel sweeps towards the centroid under the volume floor alone, halved up to 4 times.
// 4. Vertices of tets still inverted go back towards their input positions (halvings of the
//    displacement, interior vertices first), and where that cannot fix a tet, exactly to them, until no
//    tet is inverted (always reached: the input is valid).
// 4b. (repair_intersections) Surfaces must stay embedded: where two surface faces now intersect (two
//    sheets of the outer boundary pushed through each other across a thin gap of unmeshed background, which
//    inverts no tet since no tet lies between them), the vertices of both faces have their displacement
//    halved (up to 3 times), then put exactly back at their input positions, the tets this inverts
//    getting their vertices back as in step 4, until no pair intersects; later rounds re-test only the
//    faces around moved vertices (mesh/surface_intersections.h). It ends: the input (a dual-contouring
//    mesh) is embedded, and each round moves at least one vertex closer to or onto its input position.
// 5. The volume-preserving flows only: each material's tet volume is restored after the pull-back by a
//    minimum-norm normal offset per interface patch (volume_correction.h) on moves that keep every tet
//    above its floor, the vertices the intersection repair moved held fixed; faces around the vertices
//    it moves are then re-tested for intersections and repaired as in 4b.
// Topology never changes. The report gives per-material tet volumes before/after and the inverted count.
#pragma once
#include <hewmesh/core/material_volumes.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/flow/gho_flow.h>
#include <hewmesh/quality/optimize_hex.h>
#include <hewmesh/progress.h>
#include <hewmesh/tet_mesh.h>

#include <map>
#include <vector>

namespace hewmesh::flow {

struct InterfaceSurface {
  SurfaceMesh surface;
  std::vector<int32_t> tet_vertex;  // surface vertex → tet-mesh vertex
};
// progress: only its cancellation is used (Error(Cancelled)).
InterfaceSurface extract_interfaces(const TetMesh& mesh, const Progress& progress = {});

// How the interior follows the moved interfaces (step 3). Harmonic leaves fewer bad tets after the
// smoothing, but the improver ends worse after it than after Centroid (docs/method/gho_flow.md, History
// and measurements), so Centroid is the default.
enum class InteriorRelax {
  Centroid,  // Gauss–Seidel sweeps towards the neighbours' centroid under a volume floor
  Harmonic,  // harmonic extension of the interface displacement, then quality-gated umbrella sweeps
};

// Where a quality-gated umbrella sweep moves an interior vertex towards.
enum class UmbrellaTarget {
  Centroid,   // its edge neighbours' centroid
  IdealApex,  // the mean over its tets of the apex that makes each regular on its opposite face
};

// The part of the interface smoothing shared by tet meshes (SmoothInterfacesParams) and hex meshes
// (smooth_hex_interfaces.h: SmoothHexInterfacesParams).
struct InterfaceSmoothingParams {
  GhoFlowParams flow{};
  int relax_sweeps = 10;              // interior relaxation sweeps (step 3)
  double min_volume_fraction = 0.05;  // an element's floor: this fraction of its input volume (or Jacobian)
};

struct SmoothInterfacesParams : InterfaceSmoothingParams {
  InteriorRelax interior = InteriorRelax::Centroid;
  int harmonic_max_iterations = 500;  // CG iterations of the harmonic extension
  double harmonic_tolerance = 1e-6;   // relative residual at which CG stops
  int quality_sweeps = 0;      // quality-gated umbrella sweeps after either relaxation
  UmbrellaTarget umbrella_target = UmbrellaTarget::Centroid;
  double good_quality = 0.25;  // umbrella sweeps: a move may lower a star's worst Joe–Liu down to this, no further
  bool repair_intersections = true;  // step 4b
  int gate_rounds = 4;         // step 2b (0: off)
  double gate_joe_liu = 0.2;   // step 2b: a move may lower a star's worst Joe–Liu down to this, no further
  int gate_sweeps = 3;         // step 2b: centroid sweeps after each round
};

// What the tet and hex smoothing both report.
struct InterfaceSmoothingReport {
  GhoFlowReport surface;
  std::map<uint16_t, double> volume_before, volume_after;  // Σ element volumes per material, mm³
  std::size_t interior_moves = 0, interior_rejected = 0, pulled_back = 0;
  std::size_t volume_restored = 0;  // surface vertex moves that restored the volumes after the pull-back
  std::size_t inverted = 0;  // elements with volume ≤ 0 (tets) or a corner Jacobian ≤ 0 (hexes) at the end (must be 0)
  double seconds = 0, extract_seconds = 0, interior_seconds = 0;  // whole smoothing; its extraction and interior parts
  double max_relative_volume_change() const;
};

struct SmoothInterfacesReport : InterfaceSmoothingReport {
  int harmonic_iterations = 0;         // CG iterations of the harmonic extension
  std::size_t harmonic_reverted = 0;   // interior vertices the extension would have put on a tet below its floor
  std::size_t reverted = 0;  // vertices put exactly back at their input positions by the repair
  // Step 4b: intersecting surface face pairs after the flow and relaxation (before any repair), the
  // repair's rounds, displacement halvings and exact reverts (vertices of intersecting faces and of tets
  // their moves inverted), the pairs left at the end (must be 0) and the seconds it took.
  std::size_t intersections_found = 0, intersection_rounds = 0, intersection_halvings = 0, intersection_reverted = 0;
  std::size_t surface_intersections = 0;
  double intersection_seconds = 0;
  // Step 2b: the interface vertices left short of their flow positions, and their distance to them (mm).
  std::size_t gate_short = 0;
  double gate_gap_rms = 0, gate_gap_max = 0;
};

// Signed volume of every tet.
double tet_volume(const TetMesh& mesh, std::size_t t);

// progress: the flow's steps (most of the work), then the interior's sweeps; cancellation is checked at
// each step and sweep (Error(Cancelled), the mesh then partly moved).
SmoothInterfacesReport smooth_interfaces(TetMesh& mesh, const SmoothInterfacesParams& params = {},
                                         const Progress& progress = {});
// The same with a ready-made surface flow, called as flow(SurfaceMesh&, const GhoFlowParams&, const
// Progress&) (smooth_hex_interfaces.h: SurfaceFlowFn; the GPU driver plugs in here).
template <class SurfaceFlow>
SmoothInterfacesReport smooth_interfaces_with(TetMesh& mesh, const SmoothInterfacesParams& params, SurfaceFlow&& flow,
                                              const Progress& progress = {});

// Step 2b alone: moves tet-mesh vertex tet_vertex[i] towards target[i] for every i as described above
// (on_surface marks the vertices the sweeps leave alone, `input` the positions the volume floor is taken
// from); fills the report's gate fields.
void gated_interface_moves(TetMesh& mesh, const std::vector<Eigen::Vector3d>& input, const std::vector<int32_t>& tet_vertex,
                           const std::vector<Eigen::Vector3d>& target, const std::vector<uint8_t>& on_surface,
                           const SmoothInterfacesParams& params, SmoothInterfacesReport& report, const Progress& progress = {});

// Steps 3–4 alone, after the surface vertices have been moved; `input` is the tet mesh's positions before.
// progress: the sweeps done; cancellation checked at each sweep.
void relax_interior(TetMesh& mesh, const std::vector<Eigen::Vector3d>& input, const std::vector<uint8_t>& on_surface,
                    const SmoothInterfacesParams& params, SmoothInterfacesReport& report, const Progress& progress = {});

// Step 5 alone: moves free surface vertices of s (s.tet_vertex maps them into the mesh) along their
// normals until the per-material tet volumes are `target` again (a few Newton rounds); no tet ends at or
// below min(its volume now, min_volume_fraction × its `input` volume) or 0. Returns the moves made.
// `frozen` (optional, one per tet-mesh vertex): vertices held where they are. progress: cancellation
// checked at each round.
std::size_t restore_tet_volumes(TetMesh& mesh, const InterfaceSurface& s, const std::vector<Eigen::Vector3d>& input,
                                const SmoothInterfacesParams& params, const std::map<uint16_t, double>& target,
                                const std::vector<uint8_t>* frozen = nullptr, const Progress& progress = {});

// Step 4b alone: repairs intersecting faces of s (s.tet_vertex maps them into the mesh), testing all faces
// or, with `moved` (one per tet-mesh vertex), the faces with a moved vertex first. Adds to the report's
// intersection counters; `touched` (optional) gets 1 for every vertex it moved. Returns the moves made.
// progress: cancellation checked at each round.
std::size_t repair_surface_intersections(TetMesh& mesh, const InterfaceSurface& s, const std::vector<Eigen::Vector3d>& input,
                                         const std::vector<uint8_t>* moved, SmoothInterfacesReport& report,
                                         std::vector<uint8_t>* touched = nullptr, const Progress& progress = {});

template <class SurfaceFlow>
SmoothInterfacesReport smooth_interfaces_with(TetMesh& mesh, const SmoothInterfacesParams& p, SurfaceFlow&& flow,
                                              const Progress& progress) {
  const core::Stopwatch t0;
  core::ProgressMeter meter(progress);
  SmoothInterfacesReport r;
  r.volume_before = core::tet_material_volume_map(mesh);
  const std::vector<Eigen::Vector3d> input = mesh.vertices;
  InterfaceSurface s = extract_interfaces(mesh, meter.cancellation());
  r.extract_seconds = t0.seconds();
  meter.check_cancelled();
  r.surface = flow(s.surface, p.flow, meter.part(0, 0.85));
  meter.check_cancelled();
  const core::Stopwatch t1;
  std::vector<uint8_t> on_surface(mesh.vertices.size(), 0);
  for (std::size_t i = 0; i < s.tet_vertex.size(); ++i) {
    if (p.gate_rounds <= 0) mesh.vertices[static_cast<std::size_t>(s.tet_vertex[i])] = s.surface.vertices[i];
    on_surface[static_cast<std::size_t>(s.tet_vertex[i])] = 1;
  }
  if (p.gate_rounds > 0) gated_interface_moves(mesh, input, s.tet_vertex, s.surface.vertices, on_surface, p, r, meter.part(0.85, 0.9));
  relax_interior(mesh, input, on_surface, p, r, meter.part(0.9, 0.97));
  meter.check_cancelled();
  std::vector<uint8_t> held;
  std::size_t untangled = 0;
  if (p.repair_intersections) untangled = repair_surface_intersections(mesh, s, input, nullptr, r, &held, meter.cancellation());
  const bool keeps_volume = p.flow.flow == FlowKind::Gho || p.flow.flow == FlowKind::GhoIso;
  if (keeps_volume && p.flow.preserve_volume && r.pulled_back + r.reverted + untangled + r.gate_short > 0) {
    const std::vector<Eigen::Vector3d> before = mesh.vertices;
    r.volume_restored = restore_tet_volumes(mesh, s, input, p, flow_final_volumes(p.flow, r.volume_before), untangled ? &held : nullptr, meter.cancellation());
    if (p.repair_intersections && r.volume_restored > 0) {
      std::vector<uint8_t> moved(mesh.vertices.size(), 0);
      for (std::size_t i = 0; i < moved.size(); ++i) moved[i] = mesh.vertices[i] != before[i];
      repair_surface_intersections(mesh, s, input, &moved, r, nullptr, meter.cancellation());
    }
  }
  r.volume_after = core::tet_material_volume_map(mesh);
  r.interior_seconds = t1.seconds();
  r.seconds = t0.seconds();
  meter.report(1, "done");
  return r;
}

}  // namespace hewmesh::flow
