// Puts the vertices near the sharp edges and corners of a smoothed interface back onto them: a feature
// reconstruction from planes fitted over a neighbourhood of radius r (normal clustering, then the
// quadric-error point of dual contouring, Ju et al. 2002 / Kobbelt et al. 2001), run once after the
// anisotropic flow. A smoothing flow cannot restore what the voxel staircase cut off an edge turned off
// the grid (every voxelised edge is rounded by up to ~0.8 voxel); the flow makes the faces flat, and
// their planes then say where the edge was.
//
// Steps (lengths in units of the mesh's mean edge length h̄):
//  1. area-weighted vertex normals; a vertex is a *face sample* when every normal within `flat_radius`
//     of it is within `flat_angle` of its own (flat at a scale above the staircase);
//  2. for every other movable vertex, the face samples within `radius` are clustered by normal (greedy,
//     `cluster_angle` to a cluster's mean normal, ≥ `min_samples` each); each cluster gives a plane
//     (through the samples' centroid, with their mean normal), kept if its samples lie within
//     `plane_tolerance` RMS of it and its normal is at least `min_dihedral` from every larger
//     cluster's and not a bevel between two of them. A vertex that is not a face sample and gets fewer
//     than two planes looks once more within 2 × `radius` (2b): there a cluster whose normals spread
//     beyond `flat_angle` (a curved face) leaves it with no planes, and only planes over which it lies
//     (its foot on the plane within `radius` of one of their samples) count;
//  3. with two or more planes the vertex is a feature candidate: its target is the minimum-norm move
//     onto their intersection (the edge line; with three independent planes the corner), found by the
//     quadric's pseudo-inverse (eigenvalues below 5% of the largest dropped), when that move is at most
//     `snap` long; with three or more planes and the corner out of reach, the nearest edge line of two
//     of them within `snap`. Otherwise the nearest point of the wedge of its two nearest planes (convex
//     edge: the intersection of their inner half-spaces; concave: the union): the projection onto a
//     plane when it lands on the wedge's face, else the edge line (a staircase vertex sticking out past
//     a convex edge or into a concave one). Moves longer than `max_move` are not made;
//  4. all targets are applied together; a triangle that then loses more than 95% of its area or turns
//     its normal over has its moved vertices demoted (edge target → nearest plane → no move), up to ten
//     rounds, so no triangle collapses or flips;
//  5. volumes: the caller restores them (correct_volumes).
// Movable: free vertices, and pinches (non-manifold vertices all of whose triangles carry one
// {inside, outside} pair, such as two voxels touching along an edge); junction vertices of three or more
// materials never move. Input: positions x (#V, updated in place), mesh, its topology. Deterministic
// (no dependence on thread count). Throws nothing.
#pragma once
#include <hewmesh/flow/surface_topology.h>
#include <hewmesh/surface_mesh.h>

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace hewmesh::flow {

struct FeatureParams {
  bool enabled = false;         // run after the gho flow (never after gho-iso, laplace or none)
  double radius = 4.5;          // neighbourhood of the plane fits, h̄
  double flat_radius = 1.6;     // neighbourhood of the flatness test, h̄
  double flat_angle = 15.0;     // degrees
  double cluster_angle = 25.0;  // degrees
  double min_dihedral = 30.0;   // degrees between two planes of one feature
  double plane_tolerance = 0.3;  // RMS distance of a cluster's samples from its plane, h̄
  int min_samples = 4;
  double snap = 0.4;            // largest move onto an edge or corner, h̄
  double max_move = 1.5;        // largest move of any kind, h̄
};

struct FeatureReport {
  std::size_t face_samples = 0;     // flat vertices
  std::size_t edge_vertices = 0;    // moved onto an edge line
  std::size_t corner_vertices = 0;  // moved onto a corner (three planes)
  std::size_t plane_vertices = 0;   // moved onto the nearest plane of a feature
  std::size_t pinch_vertices = 0;   // of the moved ones, non-manifold pinches
  std::size_t demoted = 0;          // targets given up to keep triangles from collapsing or flipping
};

// The vertices that may move (see above): free ones and single-interface pinches.
std::vector<uint8_t> feature_movable(const SurfaceMesh& mesh, const SurfaceTopology& topo);

// kinds, when given: per vertex what was applied (0 no move, 1 nearest plane, 2 edge, 3 corner), #V.
FeatureReport sharpen_features(std::vector<Eigen::Vector3d>& x, const SurfaceMesh& mesh, const SurfaceTopology& topo,
                               const FeatureParams& params = {}, std::vector<uint8_t>* kinds = nullptr);

}  // namespace hewmesh::flow
