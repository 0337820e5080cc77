// repair_surface_crossings: undo, locally, the vertex moves that made a tet mesh's surfaces cross. After
// the quality improvement's surface moves (smoothing along the boundary, surface offsets, volume
// restoration; improve_tet_mesh.h), two sheets of the outer boundary that face each other across a thin gap
// of unmeshed background can be pushed through each other: every tet stays positive, yet the mesh
// overlaps itself (surface_intersections.h). This finds the intersecting pairs among the surface faces
// (tet_surface_faces: boundary and interface faces), leaves alone those whose faces cross at their
// reference positions too (the moves did not make them), and parts each of the others by moving its
// vertices back towards their reference positions (the improver's input). First by the least harmful
// single move: for each vertex of the two faces, the smallest of the fractions 1/8, 1/4, 1/2, 3/4, 7/8, 1
// of the way back that parts the pair; of those, the move that leaves the best worst Joe–Liu round its
// vertex. When no single move parts the pair, every vertex of both faces steps back: its displacement
// from the reference is halved up to `halvings` times, then undone, the interface smoothing's schedule
// (smooth_interfaces.h). A move is kept only if every tet round the vertex stays positively oriented;
// a vertex whose move would invert a tet asks the other vertices of that tet to move back in the next
// round (so the mesh is untangled from the outside in, never inverted on the way). Rounds re-test only
// the faces round the vertices that moved, and stop when no pair intersects, nothing more can move, or
// max_rounds have run. Where the surface's faces are those of the reference mesh (the improver only
// changes them by cap removal) and every vertex can reach its reference, the result is the reference's
// surface there, which was embedded.
//
// Input: mesh (positive tets; connectivity is not changed), reference: #R ≤ #V positions (mm) of the
// vertices 0..#R−1 (the vertices after them, appended by edge splits, have none and stay put), moved
// (optional, #V): only the faces with a vertex marked are tested in the first round (nullptr: the faces
// with a vertex away from its reference, or appended). Output: mesh's vertices moved; the report.
#pragma once
#include <hewmesh/tet_mesh.h>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace hewmesh::quality {

struct RepairSurfaceCrossingsParams {
  int halvings = 3;      // halvings of a vertex's displacement before it is undone
  int max_rounds = 100;  // search-and-move rounds at most
};

struct RepairSurfaceCrossingsReport {
  int64_t found = 0;      // intersecting surface face pairs before the repair that the moves made
  int64_t left = 0;       // ... and after it (0 unless the repair was blocked)
  int64_t inherited = 0;  // pairs that cross at the reference positions too (left alone)
  int64_t rounds = 0;     // rounds that moved something
  int64_t parted = 0;     // pairs parted by one vertex's move part of the way back
  int64_t halved = 0;     // vertex moves that halved a displacement
  int64_t reverted = 0;   // vertex moves back to the reference
  int64_t blocked = 0;    // moves refused because a tet would have inverted
  int64_t tested_faces = 0;  // surface faces in the first search
  double seconds = 0;
};

RepairSurfaceCrossingsReport repair_surface_crossings(TetMesh& mesh, const std::vector<Eigen::Vector3d>& reference,
                                                      const RepairSurfaceCrossingsParams& params = {},
                                                      const std::vector<uint8_t>* moved = nullptr);

}  // namespace hewmesh::quality
