// surface_deviation: how far the material interfaces (and boundary) of an improved mesh are from the
// input's. Vertex moves never change which triangles make up the surface (the topological operations
// touch no surface face), so triangle i of the output and of the input have the same vertices; distances
// are measured from sample points of a triangle (its vertices, edge midpoints and centroid) to the union
// of the other geometry's triangles around the same three vertices. That local distance bounds the true
// distance to the whole other surface from above at the samples, and it is symmetric (both directions,
// which is the Hausdorff distance between the sampled surfaces).
//   fan_within: the gate for moving one vertex v to x (its star, both directions).
//   measure_surface_deviation: the whole surface, for the report.
// Removed boundary caps (remove_cap.h) expose faces that are not reference triangles: those are measured
// separately (cap_deviation), in fan_within for the caps around v and in the report's Hausdorff distance.
#pragma once
#include <hewmesh/quality/vertex_roles.h>

#include <Eigen/Core>
#include <vector>

namespace hewmesh::quality {

// Whether every sample of v's star with v at x (the other vertices at `current`) is within `tolerance`
// (mm) of the original surface, and every sample of v's original star within `tolerance` of the moved
// surface. True for an interior vertex.
bool fan_within(const VertexRoles& roles, const std::vector<Eigen::Vector3d>& current, int32_t v,
                const Eigen::Vector3d& x, double tolerance);

// Max distance (mm) between cap `c`'s exposed faces at `current` (v, if >= 0, at x) and the reference
// surface: exposed-face samples to the original stars of their vertices, and the removed faces' original
// samples to the exposed faces.
double cap_deviation(const VertexRoles& roles, const std::vector<Eigen::Vector3d>& current, std::size_t c,
                     int32_t v = -1, const Eigen::Vector3d& x = Eigen::Vector3d::Zero());

struct SurfaceDeviation {
  double hausdorff = 0;  // mm, max over both directions
  double mean = 0;       // mm, mean over output samples
  int64_t triangles = 0;
};

// progress: only its cancellation is used (Error(Cancelled)).
SurfaceDeviation measure_surface_deviation(const VertexRoles& roles, const std::vector<Eigen::Vector3d>& after,
                                           const Progress& progress = {});

}  // namespace hewmesh::quality
