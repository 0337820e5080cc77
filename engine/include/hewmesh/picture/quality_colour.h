// The colour map of the quality pictures (the viewer's tet meshes by dihedral angle or Joe–Liu and hex
// meshes by scaled Jacobian, and the colour scales report.html draws beside them): bad (red) to good
// (blue) through orange, yellow and green, linear in RGB between five stops.
#pragma once
#include <array>

namespace hewmesh::picture {

// RGB in [0, 1] of t in [0, 1] (clamped; NaN and ±inf as 0).
std::array<float, 3> quality_colour(double t);

}  // namespace hewmesh::picture
