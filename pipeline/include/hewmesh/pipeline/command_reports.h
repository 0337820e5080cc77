// The report sections of the single-stage commands (hewmesh segment --report, hewmesh mesh --report,
// hewmesh quality --json, hewmesh check --json) and their one-line failure messages, shared by the CLI
// and the Python module so that both return the same keys and say the same thing. No algorithms here.
#pragma once
#include <hewmesh/core/check_hex_mesh.h>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/core/surface_intersections.h>
#include <hewmesh/core/tissue_table.h>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/quality/improve_tet_mesh.h>
#include <hewmesh/quality/repair_surface_crossings.h>
#include <hewmesh/segment/segment.h>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace hewmesh::pipeline {

// Every field of a segmentation report: method, λ, iterations, energies, centroids, class voxels,
// merging, bias field range, seconds and per-kernel seconds, device.
nlohmann::json segment_report_json(const segment::SegmentReport& r);

// The invariant checker's counts, ok and its first examples (kind, material, location in mm, detail).
nlohmann::json tet_check_report_json(const core::TetMeshCheckReport& c);
nlohmann::json hex_check_report_json(const core::HexMeshCheckReport& c);

// "<what>: the mesh breaks its invariants: <summary>first: <kind> (material m) at (x, y, z) mm, <detail>"
// (the hex form says "the hex mesh").
std::string tet_check_failure(const std::string& what, const core::TetMeshCheckReport& c);
std::string hex_check_failure(const std::string& what, const core::HexMeshCheckReport& c);

// Intersecting surface faces of a tet mesh: pair counts by kind, faces searched, seconds and the first
// 20 pairs (their faces' vertex indices and a point of the intersection).
nlohmann::json tet_intersections_report_json(const core::TetSurfaceIntersectionReport& x);
// "<what>: N pairs of surface faces intersect (...), the first near (x, y, z) mm: the mesh overlaps
// itself"; x must have at least one pair.
std::string tet_intersections_failure(const std::string& what, const core::TetSurfaceIntersectionReport& x);

// The quality improvement's crossing repair (repair_surface_crossings.h): pairs found and left, moves,
// seconds (the improve section of hewmesh improve --report and of a run's report.json).
nlohmann::json surface_crossings_json(const quality::RepairSurfaceCrossingsReport& r);
// The cleanup after the crossing repair (ImproveTetMeshReport::repair_*): vertices the repair moved, tets
// past the bounds after the repair and at the end, whether the cleanup's result was kept, seconds.
nlohmann::json after_repair_json(const quality::ImproveTetMeshReport& r);

// Hex quality: per-material elements and volumes, scaled Jacobian min/mean, condition number max/mean
// (null when infinite), inverted, the scaled-Jacobian histogram over [0, 1].
nlohmann::json hex_quality_report_json(const core::HexQualityReport& q);

// The adaptive tet mesh's per-tissue sizes (dual_contour_tet_adaptive.h): one object per material with
// material, name (by the table; omitted without one), size_asked_mm (null when none was asked),
// level_cap, leaf_edge_mm (the size got), clamped, coarsest_level, tets, mean_edge_mm, max_edge_mm.
nlohmann::json tissue_sizes_json(const std::vector<mesh::TissueSizeStats>& sizes, const core::TissueTable& table);

// One line per size asked below one voxel of the meshing grid ("--size GM=0.5 mm is below one voxel
// (1.2 mm): meshed at one voxel"); none when no size was clamped.
std::vector<std::string> clamped_size_notes(const std::vector<mesh::TissueSizeStats>& sizes, const core::TissueTable& table);

}  // namespace hewmesh::pipeline
