// check_tet_mesh: the invariants every hewmesh tetrahedral mesh keeps, checked without
// assumptions about how the mesh was made. A mesh passes when
//   * every tet has in-range, distinct vertex indices and positive signed volume;
//   * every face is used by one tet (a boundary face) or two tets with opposite orientations (an
//     internal face; when the two materials differ it is an interface face, and sharing the face means
//     both sides use the same three vertices — a T-junction shows up as open edges below);
//   * for each material, the faces that bound it (faces of its tets that are on the mesh boundary or on
//     an interface with another material) form a closed, consistently oriented 2-manifold: every edge
//     has exactly one face on each side, and the faces around each vertex form a single fan;
//   * every vertex has finite coordinates, no vertex is unused and no two vertices coincide (positions
//     equal after rounding to duplicate_tolerance, in mm);
//   * with surface_intersections, no two surface faces (boundary or interface, surface_intersections.h)
//     cross: a mesh can pass every test above and still overlap itself (two sheets pushed through each
//     other, or a crack where a face meets two faces split along a hanging vertex).
// Violations are counted and the first max_examples are listed with a location (mm) for the report;
// nothing is printed. O(#T log) time, about 40 bytes per tet of scratch memory (the intersection search,
// off by default, is also O(#F) but costs several times the rest).
#pragma once
#include <hewmesh/tet_mesh.h>

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace hewmesh::core {

struct TetMeshCheckParams {
  double duplicate_tolerance = 1e-9;  // mm; vertices whose rounded positions agree are duplicates
  int max_examples = 20;              // listed issues (all are counted)
  bool surface_intersections = false;  // also look for crossing surface faces
};

struct TetMeshIssue {
  std::string kind;        // e.g. "non_positive_tet", "non_manifold_edge"
  int material = -1;       // the material whose surface is affected, -1 when not material-specific
  Eigen::Vector3d location = Eigen::Vector3d::Zero();  // a point of the offending element, mm
  std::string detail;      // vertex / tet indices
};

struct TetMeshCheckReport {
  int64_t vertices = 0, tets = 0, materials = 0;
  int64_t boundary_faces = 0, interface_faces = 0;  // informational
  // Violations:
  int64_t bad_tets = 0;               // out-of-range or repeated vertex index, or material array mismatch
  int64_t non_positive_tets = 0;      // signed volume <= 0
  int64_t overshared_faces = 0;       // faces used by three or more tets
  int64_t misoriented_faces = 0;      // faces shared by two tets with the same orientation (overlap)
  int64_t open_edges = 0;             // material-surface edges with a face on one side only
  int64_t non_manifold_edges = 0;     // material-surface edges with more than one face on a side
  int64_t non_manifold_vertices = 0;  // material-surface vertices whose faces form several fans
  int64_t unused_vertices = 0;
  int64_t duplicate_vertices = 0;
  int64_t non_finite_vertices = 0;    // a NaN or infinite coordinate
  int64_t intersecting_faces = 0;     // pairs of surface faces that cross (only with surface_intersections)
  std::vector<TetMeshIssue> examples;

  bool ok() const {
    return bad_tets == 0 && non_positive_tets == 0 && overshared_faces == 0 && misoriented_faces == 0 &&
           open_edges == 0 && non_manifold_edges == 0 && non_manifold_vertices == 0 && unused_vertices == 0 &&
           duplicate_vertices == 0 && non_finite_vertices == 0 && intersecting_faces == 0;
  }
  // One line per violated invariant with its count ("" when ok()).
  std::string summary() const;
};

TetMeshCheckReport check_tet_mesh(const TetMesh& mesh, const TetMeshCheckParams& params = {});

}  // namespace hewmesh::core
