// check_hex_mesh: the invariants every hewmesh hexahedral mesh keeps, checked without
// assumptions about how the mesh was made. A mesh passes when
//   * every hex has in-range, distinct vertex indices and all eight corner Jacobians > 0;
//   * every face is used by one hex (a boundary face) or by two hexes with the same four vertices in
//     opposite orientations (conforming; a hanging node or a face shared in part shows up as open edges);
//   * for each material, the quads that bound it (faces of its hexes on the mesh boundary or on an
//     interface with another material) form a closed, consistently oriented 2-manifold: every edge has
//     exactly one quad on each side and the quads around each vertex form a single fan;
//   * every vertex has finite coordinates, no vertex is unused and no two vertices coincide (positions
//     equal after rounding to duplicate_tolerance, in mm);
//   * with surface_intersections, no two surface quads (boundary or interface; each split into two
//     triangles along its 0-2 diagonal for the test of surface_intersections.h) cross.
// Violations are counted and the first max_examples listed with a location (mm); nothing is printed.
// O(#H log #H) time.
#pragma once
#include <hewmesh/hex_mesh.h>

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace hewmesh::core {

struct HexMeshCheckParams {
  double duplicate_tolerance = 1e-9;  // mm
  int max_examples = 20;
  bool surface_intersections = false;  // also look for crossing surface quads
};

struct HexMeshIssue {
  std::string kind;  // e.g. "non_positive_hex", "non_manifold_edge"
  int material = -1;
  Eigen::Vector3d location = Eigen::Vector3d::Zero();
  std::string detail;
};

struct HexMeshCheckReport {
  int64_t vertices = 0, hexes = 0, materials = 0;
  int64_t boundary_faces = 0, interface_faces = 0;  // informational
  int64_t doublets = 0;                             // informational (see hex_topology.h)
  // Violations:
  int64_t bad_hexes = 0;              // out-of-range or repeated vertex index, or material array mismatch
  int64_t non_positive_hexes = 0;     // some corner Jacobian <= 0
  int64_t overshared_faces = 0;       // faces used by three or more hexes
  int64_t misoriented_faces = 0;      // faces shared by two hexes with the same orientation
  int64_t open_edges = 0;             // material-surface edges with a quad on one side only
  int64_t non_manifold_edges = 0;     // material-surface edges with more than one quad on a side
  int64_t non_manifold_vertices = 0;  // material-surface vertices whose quads form several fans
  int64_t unused_vertices = 0;
  int64_t duplicate_vertices = 0;
  int64_t non_finite_vertices = 0;    // a NaN or infinite coordinate
  int64_t intersecting_faces = 0;     // pairs of surface triangles that cross (only with surface_intersections)
  std::vector<HexMeshIssue> examples;

  bool ok() const {
    return bad_hexes == 0 && non_positive_hexes == 0 && overshared_faces == 0 && misoriented_faces == 0 &&
           open_edges == 0 && non_manifold_edges == 0 && non_manifold_vertices == 0 && unused_vertices == 0 &&
           duplicate_vertices == 0 && non_finite_vertices == 0 && intersecting_faces == 0;
  }
  // One line per violated invariant with its count ("" when ok()).
  std::string summary() const;
};

HexMeshCheckReport check_hex_mesh(const HexMesh& mesh, const HexMeshCheckParams& params = {});

}  // namespace hewmesh::core
