// vertex_roles: where each vertex of a multi-material tet mesh may move without changing the material
// interfaces, and the original geometry it must stay on. Surface faces are the boundary faces (one tet)
// and interface faces (two tets of different materials), each labelled with its unordered material pair
// (kOutside for the boundary). A surface edge is a feature edge when its surface faces carry two or more
// pairs or it is non-manifold within one pair (three or more materials meet, or boundary meets interface).
//   Interior: on no surface face; moves freely.
//   Surface:  on surface faces of one pair and no feature edge; moves along the surface, projected back
//             onto its original star (the surface triangles around it, at the input positions).
//   Curve:    on exactly two feature edges; moves along the curve, projected back onto the two original
//             feature segments.
//   Corner:   anything else (curve ends and junctions, pair changes at a single vertex); fixed.
// Surface triangles are recorded once, oriented outwards from the lower-material side. Topological
// operations that only touch faces and edges interior to one material keep all of this valid.
#pragma once
#include <hewmesh/progress.h>
#include <hewmesh/core/tet_connectivity.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace hewmesh::quality {

enum class VertexRole : uint8_t { Interior, Surface, Curve, Corner };

struct SurfaceTriangle {
  std::array<int32_t, 3> v{};
  int32_t material_a = 0, material_b = core::kOutside;  // material_a < material_b, or material_b = kOutside
};

struct VertexRoles {
  std::vector<VertexRole> role;                // #V
  std::vector<Eigen::Vector3d> original;       // #V input positions
  std::vector<SurfaceTriangle> triangles;      // surface faces
  std::vector<int32_t> star_offsets, star;     // CSR: surface triangles around each vertex
  std::vector<std::array<int32_t, 2>> curve;   // #V: the two feature-edge neighbours of a Curve vertex, else {-1,-1}
  int64_t counts[4] = {0, 0, 0, 0};            // vertices per role
  // Boundary caps removed (remove_cap.h): the two surface faces each removal took away (`removed`, still
  // in `triangles`, which stay the reference surface) and the two it exposed (`exposed`), so the deviation
  // gates and the report also measure the exposed faces against the reference surface.
  struct Cap {
    std::array<std::array<int32_t, 3>, 2> removed, exposed;
  };
  std::vector<Cap> caps;
  std::vector<std::pair<int32_t, int32_t>> cap_vertices;  // (vertex, cap index), sorted by vertex
  // Volume restoration (restore_volumes.h) and surface offsets (offset_surface_vertex.h) move surface and
  // curve vertices off their original star or segments: such a vertex then slides on its star (segments)
  // translated by shift[v] (constrain_position), so later moves keep the offset instead of projecting it
  // away. Empty (no offsets) or #V; the deviation
  // gates and the report still measure against the original star.
  std::vector<Eigen::Vector3d> shift;
  // Empty, or #V flags: vertices of a part of a mesh (tet_submesh.h) that also belong to tets outside it.
  // They are Corner (fixed), and no cap removal takes a face whose three vertices are locked (a face on the
  // part's cut looks like boundary from inside the part). Vertices added later are never locked.
  std::vector<char> locked;
  bool is_locked(int32_t v) const {
    return static_cast<std::size_t>(v) < locked.size() && locked[static_cast<std::size_t>(v)];
  }

  std::pair<const int32_t*, const int32_t*> star_of(int32_t v) const {
    return {star.data() + star_offsets[static_cast<std::size_t>(v)],
            star.data() + star_offsets[static_cast<std::size_t>(v) + 1]};
  }
};

// progress: only its cancellation is used, checked between the steps (Error(Cancelled)).
VertexRoles classify_vertices(const core::TetConnectivity& mesh, const Progress& progress = {});

// (Re)build the star CSR (star_offsets, star) of nv vertices from the triangles.
void build_stars(VertexRoles& roles, std::size_t nv);

// Σ over v's surface star of the triangles' (unnormalised) normals at the positions x: the star's area
// normal, zero for an interior vertex or a degenerate star.
Eigen::Vector3d star_normal(const VertexRoles& roles, const std::vector<Eigen::Vector3d>& x, int32_t v);

// Record a vertex added inside one material (edge splitting): Interior, on no surface face. Its index must
// be the next one (roles.role.size()); remove_last_interior undoes it.
void add_interior_vertex(VertexRoles& roles, const Eigen::Vector3d& x);
void remove_last_interior(VertexRoles& roles);

// The closest point to x on triangle abc.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& x, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c);

// Where vertex v may go when asked to go to x: x itself for an interior vertex, the closest point of the
// original star (surface) or original feature segments (curve), the original position for a corner.
Eigen::Vector3d constrain_position(const VertexRoles& roles, int32_t v, const Eigen::Vector3d& x);

}  // namespace hewmesh::quality
