// tet_submesh: parts of a tet mesh opened on their own, so that quality improvement can run on several
// parts at once (improve_tet_mesh's parts) and the results go back into the whole mesh.
//
// extract_submesh: the given tets (global indices) with their vertices renumbered in order of first use.
// A vertex that also belongs to a tet outside the part is *locked*: its role is Corner (fixed) and it is
// flagged in roles.locked, so no vertex move touches it and no cap removal takes a face on the part's cut
// (remove_cap.h); every other operation already keeps the part's boundary faces, which are boundary faces
// for it (the ring of an edge on them is open, and face swaps need two tets). The roles are the whole mesh's
// restricted to the part: the original positions, surface triangles (the whole input's reference
// surface), curves, shifts and caps, so the deviation gates keep measuring against the whole input. An
// unlocked vertex has all its tets in the part, so its star, curve neighbours and caps are whole.
//
// splice_submeshes: puts improved parts back. The parts' tets must be disjoint. Each part's tets are
// replaced by the part's improved tets, its new vertices (edge splits, always interior) are appended after
// the whole mesh's (parts in order, each in its local order), its unlocked vertices' positions and shifts
// are written back and its new caps appended to the whole mesh's roles. Locked vertices must not have moved.
#pragma once
#include <hewmesh/quality/vertex_roles.h>
#include <hewmesh/tet_mesh.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace hewmesh::quality {

struct TetSubmesh {
  TetMesh mesh;                    // the part (local vertex indices); the caller replaces it by the improved one
  VertexRoles roles;               // local, as described above; the caller replaces it by the improved one
  std::vector<int32_t> to_global;  // local vertex -> global vertex, for the vertices at extraction
  std::vector<int32_t> tets;       // the global tets taken
  std::size_t inherited_caps = 0;  // roles.caps[0, inherited_caps) came from the whole mesh
  int64_t locked = 0;              // locked vertices
};

// Per vertex, the number of tets that use it.
std::vector<int32_t> vertex_tet_counts(const TetMesh& whole);

TetSubmesh extract_submesh(const TetMesh& whole, const VertexRoles& roles, const std::vector<int32_t>& tet_counts,
                           std::vector<int32_t> tets);

void splice_submeshes(TetMesh& whole, VertexRoles& roles, const std::vector<TetSubmesh>& parts);

}  // namespace hewmesh::quality
