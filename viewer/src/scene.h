// What the viewer draws, prepared on the CPU from the engine's data (no Vulkan here): the texels of one
// slice, the label palette, the triangles of a tet mesh's visible faces with their colours, the quality
// legend and the camera. The GPU side (renderer.h) only uploads and draws these.
#pragma once
#include <hewmesh/picture/slice_overlay.h>
#include <hewmesh/hex_mesh.h>
#include <hewmesh/tet_mesh.h>
#include <hewmesh/volume.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hewmesh::view {

enum class ViewKind { Axial, Coronal, Sagittal, ThreeD };
ViewKind parse_view(std::string_view s);  // axial|coronal|sagittal|3d; throws Error(InvalidInput)
const char* to_string(ViewKind v) noexcept;
picture::SliceAxis slice_axis(ViewKind v);         // the slice axis of a 2D view

// One slice as texels, row 0 at the top, oriented as render_slice draws it (axial: x right, y up; coronal:
// x right, z up; sagittal: y right, z up). grey is 0 where there is no image; labels empty without labels.
struct SliceImage {
  int width = 0, height = 0;
  std::vector<float> grey;        // width * height
  std::vector<uint16_t> labels;   // width * height, or empty
  double width_mm = 0, height_mm = 0;  // physical extent, for the aspect ratio
  int64_t index = 0, depth = 0;   // slice index and the number of slices along the axis
};
// image and/or labels (at least one; same dims when both). index: default the middle slice.
SliceImage extract_slice(const Volume* image, const LabelVolume* labels, picture::SliceAxis axis, std::optional<int64_t> index);

// Palette as RGBA floats (label_colour / 255, alpha 1 = shown) for labels 0..max_label.
std::vector<std::array<float, 4>> label_palette(uint16_t max_label);

// Tets: material, minimum dihedral angle or Joe–Liu; hexes: material or scaled Jacobian (0..1, red to blue).
enum class ColourBy { Material, MinDihedral, JoeLiu, ScaledJacobian };
ColourBy parse_colour_by(std::string_view s);  // material|dihedral|joe-liu|scaled-jacobian; throws Error(InvalidInput)
const char* to_string(ColourBy c) noexcept;

// The cut plane: keep the tets whose centroid has coordinate[axis] <= position (axis -1: no cut).
struct CutPlane {
  int axis = -1;
  double position = 0;
};
CutPlane parse_cut(std::string_view s);  // "x:POS", "y:POS", "z:POS" (mm); throws Error(InvalidInput)

struct MeshVertex {  // layout of viewer/shaders/mesh.vert's storage buffer: 12 floats
  float position[3];
  float normal[3];
  float colour[3];
  float bary[3];
};

struct MeshDraw {
  std::vector<MeshVertex> vertices;  // 3 per visible face
  Eigen::AlignedBox3d bounds;        // of the whole mesh (the camera does not move with the cut)
  std::size_t kept_tets = 0, faces = 0;  // kept elements (tets or hexes), visible faces
  ColourBy colour_by = ColourBy::Material;
  double value_lo = 0, value_hi = 1;  // the legend's range for quality colours
};
// The faces seen from outside the kept tets: the faces of the kept set that no other kept tet shares
// (the outer boundary and, where the cut opened the mesh, the faces of the cut elements), each with its
// tet's colour: the material palette, or a quality value through quality_colour.
MeshDraw build_mesh_draw(const TetMesh& mesh, const CutPlane& cut, ColourBy colour_by,
                         const std::vector<bool>& hidden_materials = {});
// The same for a hex mesh: each visible quad as two triangles (edges drawn on the quad's sides only);
// kept_tets counts the kept hexes.
MeshDraw build_mesh_draw(const HexMesh& mesh, const CutPlane& cut, ColourBy colour_by,
                         const std::vector<bool>& hidden_materials = {});

// Bad (red) to good (blue) through yellow and green, t in [0, 1]: picture::quality_colour, the map
// report.html draws its colour scales with.
std::array<float, 3> quality_colour(double t);
// A vertical colour bar at the right edge, in clip space (mesh.vert with mvp = identity): 2 triangles
// per band; empty for ColourBy::Material.
std::vector<MeshVertex> legend_bar(ColourBy colour_by);

struct Camera {
  double azimuth_deg = 30, elevation_deg = 20;  // az 0, el 0: looking from anterior (+y) with z up
  double distance = 0;                          // mm from the target; 0: fit the bounds
  double pan_x = 0, pan_y = 0;                  // target offset in screen units of the bounds' radius
};
Camera parse_camera(std::string_view s);  // "az,el,dist" (degrees, degrees, mm; dist 0 = fit)
// Vulkan clip-space transform (y down, depth 0..1) and the unit direction from the target to the eye.
Eigen::Matrix4f view_projection(const Camera& camera, const Eigen::AlignedBox3d& bounds, double aspect,
                                Eigen::Vector3f* towards_eye = nullptr);

// The rectangle (x0, y0, x1, y1 in NDC, y0 at the top) that fits a w_mm × h_mm slice into a viewport of
// the given aspect (width / height), centred, scaled by zoom and shifted by pan (NDC units).
std::array<float, 4> slice_rect(double w_mm, double h_mm, double aspect, double zoom = 1, double pan_x = 0,
                                double pan_y = 0);

std::array<int, 2> parse_size(std::string_view s);      // "WxH", 16..8192; throws Error(InvalidInput)
std::array<float, 2> parse_window(std::string_view s);  // "LO,HI" with HI > LO

}  // namespace hewmesh::view
