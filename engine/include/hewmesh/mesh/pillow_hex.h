// pillow_hex: insert one layer of hexes inside every material boundary (Mitchell & Tautges 1995; the
// paper's section 4 after Qian et al. 2010 and Zhang et al. 2010), so that no hex keeps two faces on its
// material's boundary surface (no doublets) and boundary vertices can later move onto a smooth surface
// without flattening hexes.
//
// For each material R, every vertex v on R's boundary (the faces of R's hexes on the mesh boundary or
// on an interface with another material) gets a copy v_R inside R; R's hexes use v_R instead of v, and
// each boundary quad (a, b, c, d) of R, oriented out of R, gets the pillow hex (a_R, b_R, c_R, d_R, a, b,
// c, d) of material R. The original boundary vertices stay where they are and stay shared by the
// materials on either side, so interfaces remain conforming and volumes are unchanged; pillow hexes of
// neighbouring materials meet back to back on the interface. v_R is placed `thickness` × the mean
// length of v's boundary edges inside R, along the normalised sum of the distinct inward directions of
// R's boundary quads at v (quads within 45° count as one direction; towards the centroids of R's hexes
// at v when those cancel); a copy that leaves a hex with a non-positive corner is moved closer or
// turned towards the centroids, keeping the best of those tries.
//
// Input: a hex mesh that passes check_hex_mesh. The mesh is changed in place; the operation is applied
// to all materials or, when nothing bounds a material, not applicable. O(#H log #H) time.
#pragma once
#include <hewmesh/hex_mesh.h>

#include <cstdint>

namespace hewmesh::mesh {

struct PillowHexParams {
  double thickness = 0.25;  // pillow layer thickness relative to the local boundary edge length, (0, 1)
};

struct PillowHexReport {
  int64_t pillowed_faces = 0;     // boundary quads given a pillow hex (one per material side)
  int64_t new_vertices = 0;       // inner copies
  int64_t doublets_before = 0, doublets_after = 0;
  int64_t adjusted_vertices = 0;  // copies moved closer / turned to keep their hexes positive
  int64_t non_positive_hexes = 0; // hexes left with a non-positive corner after placement
  double seconds = 0;
};

void pillow_hex(HexMesh& mesh, const PillowHexParams& params = {}, PillowHexReport* report = nullptr);

}  // namespace hewmesh::mesh
