#include "scene.h"

#include <hewmesh/error.h>
#include <hewmesh/core/face_matching.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/core/tet_quality.h>
#include <hewmesh/picture/quality_colour.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <limits>
#include <tuple>

namespace hewmesh::view {

namespace {

double parse_number(std::string_view s, std::string_view what) {
  std::string str(s);
  char* end = nullptr;
  double v = std::strtod(str.c_str(), &end);
  if (str.empty() || end != str.c_str() + str.size() || !std::isfinite(v))
    fail(ErrorKind::InvalidInput, fmt::format("{} '{}': expected a number", what, s));
  return v;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= s.size(); ++i)
    if (i == s.size() || s[i] == sep) {
      out.push_back(s.substr(start, i - start));
      start = i + 1;
    }
  return out;
}

}  // namespace

ViewKind parse_view(std::string_view s) {
  if (s == "axial") return ViewKind::Axial;
  if (s == "coronal") return ViewKind::Coronal;
  if (s == "sagittal") return ViewKind::Sagittal;
  if (s == "3d") return ViewKind::ThreeD;
  fail(ErrorKind::InvalidInput, fmt::format("--view '{}': expected axial, coronal, sagittal or 3d", s));
}

const char* to_string(ViewKind v) noexcept {
  switch (v) {
    case ViewKind::Axial: return "axial";
    case ViewKind::Coronal: return "coronal";
    case ViewKind::Sagittal: return "sagittal";
    case ViewKind::ThreeD: return "3d";
  }
  return "?";
}

picture::SliceAxis slice_axis(ViewKind v) {
  return v == ViewKind::Coronal ? picture::SliceAxis::Coronal : v == ViewKind::Sagittal ? picture::SliceAxis::Sagittal : picture::SliceAxis::Axial;
}

SliceImage extract_slice(const Volume* image, const LabelVolume* labels, picture::SliceAxis axis_kind,
                         std::optional<int64_t> index) {
  if (!image && !labels) fail(ErrorKind::InvalidInput, "a slice view needs an image or a label volume");
  const Grid& g = image ? image->grid : labels->grid;
  if (image && labels && image->grid.dims != labels->grid.dims)
    fail(ErrorKind::InvalidInput,
         fmt::format("the label volume ({}×{}×{}) does not match the image ({}×{}×{})", labels->grid.dims[0],
                     labels->grid.dims[1], labels->grid.dims[2], g.dims[0], g.dims[1], g.dims[2]));
  if (g.voxel_count() == 0) fail(ErrorKind::InvalidInput, "cannot show a slice of an empty volume");
  // Axes as render_slice picks them, so the picture matches the report's.
  const int axis = axis_kind == picture::SliceAxis::Sagittal ? 0 : axis_kind == picture::SliceAxis::Coronal ? 1 : 2;
  const int ua = axis == 0 ? 1 : 0, va = axis == 2 ? 1 : 2;
  SliceImage s;
  s.depth = g.dims[static_cast<std::size_t>(axis)];
  s.index = index.value_or(s.depth / 2);
  if (s.index < 0 || s.index >= s.depth)
    fail(ErrorKind::InvalidInput, fmt::format("--slice {}: the {} axis has slices 0..{}", s.index,
                                              "xyz"[axis], s.depth - 1));
  const int64_t nu = g.dims[static_cast<std::size_t>(ua)], nv = g.dims[static_cast<std::size_t>(va)];
  s.width = static_cast<int>(nu);
  s.height = static_cast<int>(nv);
  s.width_mm = static_cast<double>(nu) * g.spacing[static_cast<std::size_t>(ua)];
  s.height_mm = static_cast<double>(nv) * g.spacing[static_cast<std::size_t>(va)];
  s.grey.assign(static_cast<std::size_t>(nu * nv), 0.0f);
  if (labels) s.labels.assign(s.grey.size(), 0);
  for (int64_t v = 0; v < nv; ++v)
    for (int64_t u = 0; u < nu; ++u) {
      std::array<int64_t, 3> c{};
      c[static_cast<std::size_t>(axis)] = s.index;
      c[static_cast<std::size_t>(ua)] = u;
      c[static_cast<std::size_t>(va)] = v;
      auto src = static_cast<std::size_t>(g.index(c[0], c[1], c[2]));
      auto dst = static_cast<std::size_t>((nv - 1 - v) * nu + u);
      if (image) s.grey[dst] = image->data[src];
      if (labels) s.labels[dst] = labels->data[src];
    }
  return s;
}

std::vector<std::array<float, 4>> label_palette(uint16_t max_label) {
  std::vector<std::array<float, 4>> p(static_cast<std::size_t>(max_label) + 1);
  for (std::size_t l = 0; l < p.size(); ++l) {
    auto c = picture::label_colour(static_cast<uint16_t>(l));
    p[l] = {c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f, l == 0 ? 0.0f : 1.0f};
  }
  return p;
}

ColourBy parse_colour_by(std::string_view s) {
  if (s == "material") return ColourBy::Material;
  if (s == "dihedral") return ColourBy::MinDihedral;
  if (s == "joe-liu") return ColourBy::JoeLiu;
  if (s == "scaled-jacobian") return ColourBy::ScaledJacobian;
  fail(ErrorKind::InvalidInput,
       fmt::format("--colour '{}': expected material, dihedral, joe-liu (tets) or scaled-jacobian (hexes)", s));
}

const char* to_string(ColourBy c) noexcept {
  switch (c) {
    case ColourBy::Material: return "material";
    case ColourBy::MinDihedral: return "dihedral";
    case ColourBy::JoeLiu: return "joe-liu";
    case ColourBy::ScaledJacobian: return "scaled-jacobian";
  }
  return "?";
}

CutPlane parse_cut(std::string_view s) {
  auto colon = s.find(':');
  if (colon != 1 || (s[0] != 'x' && s[0] != 'y' && s[0] != 'z'))
    fail(ErrorKind::InvalidInput, fmt::format("--cut '{}': expected x:POS, y:POS or z:POS (mm)", s));
  return {s[0] - 'x', parse_number(s.substr(2), "--cut position")};
}

std::array<float, 3> quality_colour(double t) { return picture::quality_colour(t); }

namespace {

// The regular tetrahedron's dihedral angle, acos(1/3): the best minimum dihedral angle.
constexpr double kRegularDihedral = 70.528779365509308;

double tet_value(const TetMesh& m, std::size_t t, ColourBy c) {
  const auto& tv = m.tets[t];
  const auto& a = m.vertices[static_cast<std::size_t>(tv[0])];
  const auto& b = m.vertices[static_cast<std::size_t>(tv[1])];
  const auto& cc = m.vertices[static_cast<std::size_t>(tv[2])];
  const auto& d = m.vertices[static_cast<std::size_t>(tv[3])];
  if (c == ColourBy::JoeLiu) return core::joe_liu(a, b, cc, d);
  auto ang = core::dihedral_angles(a, b, cc, d);
  return *std::min_element(ang.begin(), ang.end());
}

// The faces of the kept elements that no other kept element shares, as codes element * F + local face,
// ascending (core::match_faces over the kept elements; F = local_faces.size()).
template <std::size_t K, class Elements, class LocalFaces>
std::vector<uint32_t> visible_faces(std::size_t vertex_count, const Elements& elements, const LocalFaces& local_faces,
                                    const std::vector<char>& kept) {
  constexpr std::size_t F = std::tuple_size_v<LocalFaces>;
  if (elements.size() * F >= std::numeric_limits<uint32_t>::max())
    fail(ErrorKind::InvalidInput, fmt::format("mesh too large to draw ({} elements)", elements.size()));
  struct KeptElements {
    const Elements& all;
    std::vector<uint32_t> index;  // kept element → element
    std::size_t size() const { return index.size(); }
    const auto& operator[](std::size_t c) const { return all[index[c]]; }
  } view{elements, {}};
  for (std::size_t e = 0; e < elements.size(); ++e)
    if (kept[e]) view.index.push_back(static_cast<uint32_t>(e));
  std::vector<uint32_t> out;
  core::match_faces<K>(vertex_count, view, local_faces, [&](int64_t first, int64_t second) {
    if (second < 0) out.push_back(view.index[static_cast<std::size_t>(first) / F] * static_cast<uint32_t>(F) +
                                  static_cast<uint32_t>(static_cast<std::size_t>(first) % F));
  });
  std::sort(out.begin(), out.end());  // deterministic order
  return out;
}

// Corner barycentrics that darken a triangle's edges: the three edges of a tet face; for the two
// triangles (a, b, c) and (a, c, d) of a quad, only the quad's own edges (the diagonal a–c stays clean: no
// coordinate vanishes at both a and c).
constexpr float kTriBary[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
constexpr float kQuadBary[2][3][3] = {{{0, 1, 1}, {0, 0, 1}, {1, 0, 1}}, {{1, 0, 1}, {0, 1, 1}, {0, 0, 1}}};

void emit_triangle(MeshDraw& out, const Eigen::Vector3d (&p)[3], const std::array<float, 3>& colour,
                   const float (&bary)[3][3]) {
  Eigen::Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]);
  if (n.norm() > 0) n.normalize();
  for (int i = 0; i < 3; ++i) {
    MeshVertex mv{};
    for (int k = 0; k < 3; ++k) {
      mv.position[k] = static_cast<float>(p[i][k]);
      mv.normal[k] = static_cast<float>(n[k]);
      mv.colour[k] = colour[static_cast<std::size_t>(k)];
      mv.bary[k] = bary[i][k];
    }
    out.vertices.push_back(mv);
  }
}

// Which elements are drawn: not of a hidden material, and with the centroid on the kept side of the cut.
// Checks the vertex indices on the way.
template <std::size_t N>
std::vector<char> kept_elements(const std::vector<Eigen::Vector3d>& vertices, const std::vector<std::array<int32_t, N>>& elements,
                                const std::vector<uint16_t>& materials, const CutPlane& cut,
                                const std::vector<bool>& hidden_materials, const char* what, std::size_t* count) {
  const auto nv = static_cast<int32_t>(vertices.size());
  std::vector<char> kept(elements.size(), 0);
  *count = 0;
  for (std::size_t e = 0; e < elements.size(); ++e) {
    for (int32_t v : elements[e])
      if (v < 0 || v >= nv) fail(ErrorKind::InvalidInput, fmt::format("{} {} has vertex index {} (of {})", what, e, v, nv));
    uint16_t mat = materials[e];
    if (mat < hidden_materials.size() && hidden_materials[mat]) continue;
    if (cut.axis >= 0) {
      double c = 0;
      for (int32_t v : elements[e]) c += vertices[static_cast<std::size_t>(v)][cut.axis] / static_cast<double>(N);
      if (c > cut.position) continue;
    }
    kept[e] = 1;
    ++*count;
  }
  return kept;
}

std::array<float, 3> material_colour(uint16_t m) {
  auto c = picture::label_colour(m);
  return {c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f};
}

}  // namespace

MeshDraw build_mesh_draw(const TetMesh& mesh, const CutPlane& cut, ColourBy colour_by,
                         const std::vector<bool>& hidden_materials) {
  if (mesh.tets.size() != mesh.materials.size())
    fail(ErrorKind::InvalidInput, fmt::format("mesh has {} tets but {} materials", mesh.tets.size(), mesh.materials.size()));
  if (colour_by == ColourBy::ScaledJacobian)
    fail(ErrorKind::InvalidInput, "--colour scaled-jacobian is for hex meshes; use dihedral or joe-liu for tets");
  MeshDraw out;
  out.colour_by = colour_by;
  if (colour_by == ColourBy::MinDihedral) out.value_hi = kRegularDihedral;
  for (const auto& p : mesh.vertices) out.bounds.extend(p);
  auto kept = kept_elements(mesh.vertices, mesh.tets, mesh.materials, cut, hidden_materials, "tet", &out.kept_tets);
  auto face = [&](std::size_t t, int f) {
    const auto& tv = mesh.tets[t];
    return std::array<int32_t, 3>{tv[static_cast<std::size_t>(kTetFaces[f][0])], tv[static_cast<std::size_t>(kTetFaces[f][1])],
                                  tv[static_cast<std::size_t>(kTetFaces[f][2])]};
  };
  auto visible = visible_faces<3>(mesh.vertices.size(), mesh.tets, kTetFaces, kept);
  out.faces = visible.size();
  out.vertices.reserve(visible.size() * 3);
  for (uint32_t code : visible) {
    auto t = static_cast<std::size_t>(code / 4);
    auto fv = face(t, static_cast<int>(code % 4));
    std::array<float, 3> colour = colour_by == ColourBy::Material
                                      ? material_colour(mesh.materials[t])
                                      : quality_colour((tet_value(mesh, t, colour_by) - out.value_lo) / (out.value_hi - out.value_lo));
    Eigen::Vector3d p[3];
    for (int i = 0; i < 3; ++i) p[i] = mesh.vertices[static_cast<std::size_t>(fv[static_cast<std::size_t>(i)])];
    emit_triangle(out, p, colour, kTriBary);
  }
  return out;
}

MeshDraw build_mesh_draw(const HexMesh& mesh, const CutPlane& cut, ColourBy colour_by,
                         const std::vector<bool>& hidden_materials) {
  if (mesh.hexes.size() != mesh.materials.size())
    fail(ErrorKind::InvalidInput, fmt::format("mesh has {} hexes but {} materials", mesh.hexes.size(), mesh.materials.size()));
  if (colour_by == ColourBy::MinDihedral || colour_by == ColourBy::JoeLiu)
    fail(ErrorKind::InvalidInput, fmt::format("--colour {} is for tet meshes; use scaled-jacobian for hexes", to_string(colour_by)));
  MeshDraw out;
  out.colour_by = colour_by;
  for (const auto& p : mesh.vertices) out.bounds.extend(p);
  auto kept = kept_elements(mesh.vertices, mesh.hexes, mesh.materials, cut, hidden_materials, "hex", &out.kept_tets);
  auto face = [&](std::size_t h, int f) {
    const auto& hv = mesh.hexes[h];
    std::array<int32_t, 4> q{};
    for (int i = 0; i < 4; ++i) q[static_cast<std::size_t>(i)] = hv[static_cast<std::size_t>(kHexFaces[static_cast<std::size_t>(f)][static_cast<std::size_t>(i)])];
    return q;
  };
  auto visible = visible_faces<4>(mesh.vertices.size(), mesh.hexes, kHexFaces, kept);
  out.faces = visible.size();
  out.vertices.reserve(visible.size() * 6);
  for (uint32_t code : visible) {
    auto h = static_cast<std::size_t>(code / 6);
    auto q = face(h, static_cast<int>(code % 6));
    std::array<float, 3> colour = colour_by == ColourBy::Material
                                      ? material_colour(mesh.materials[h])
                                      : quality_colour(core::hex_scaled_jacobian(core::hex_points(mesh, h)));
    Eigen::Vector3d p[4];
    for (int i = 0; i < 4; ++i) p[i] = mesh.vertices[static_cast<std::size_t>(q[static_cast<std::size_t>(i)])];
    Eigen::Vector3d t0[3] = {p[0], p[1], p[2]}, t1[3] = {p[0], p[2], p[3]};
    emit_triangle(out, t0, colour, kQuadBary[0]);
    emit_triangle(out, t1, colour, kQuadBary[1]);
  }
  return out;
}

std::vector<MeshVertex> legend_bar(ColourBy colour_by) {
  std::vector<MeshVertex> out;
  if (colour_by == ColourBy::Material) return out;
  // x in [0.86, 0.92], y from 0.7 (bottom, value_lo) to -0.7 (top, value_hi); normal faces the light.
  const int bands = 32;
  const float x0 = 0.86f, x1 = 0.92f, yb = 0.7f, yt = -0.7f;
  for (int i = 0; i < bands; ++i) {
    auto c = quality_colour((i + 0.5) / bands);
    float y0 = yb + (yt - yb) * static_cast<float>(i) / bands, y1 = yb + (yt - yb) * static_cast<float>(i + 1) / bands;
    const float quad[6][2] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y0}, {x1, y1}, {x0, y1}};
    for (const auto& q : quad) {
      MeshVertex v{};
      v.position[0] = q[0];
      v.position[1] = q[1];
      v.position[2] = 0.0f;
      v.normal[2] = 1.0f;
      for (int k = 0; k < 3; ++k) v.colour[k] = c[static_cast<std::size_t>(k)];
      v.bary[0] = v.bary[1] = v.bary[2] = 1.0f;  // no edges
      out.push_back(v);
    }
  }
  return out;
}

Camera parse_camera(std::string_view s) {
  auto parts = split(s, ',');
  if (parts.size() != 3) fail(ErrorKind::InvalidInput, fmt::format("--camera '{}': expected az,el,dist", s));
  Camera c;
  c.azimuth_deg = parse_number(parts[0], "--camera azimuth");
  c.elevation_deg = parse_number(parts[1], "--camera elevation");
  c.distance = parse_number(parts[2], "--camera distance");
  if (c.distance < 0 || std::abs(c.elevation_deg) > 90)
    fail(ErrorKind::InvalidInput, fmt::format("--camera '{}': elevation must be within ±90 and distance >= 0", s));
  return c;
}

Eigen::Matrix4f view_projection(const Camera& cam, const Eigen::AlignedBox3d& bounds, double aspect,
                                Eigen::Vector3f* towards_eye) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  if (!bounds.isEmpty()) centre = bounds.center();
  double radius = bounds.isEmpty() ? 1.0 : std::max(0.5 * bounds.diagonal().norm(), 1e-6);
  const double fov = 35.0 * std::numbers::pi / 180.0;
  double dist = cam.distance > 0 ? cam.distance : radius / std::sin(fov / 2) * 1.1;
  double az = cam.azimuth_deg * std::numbers::pi / 180.0, el = std::clamp(cam.elevation_deg, -89.9, 89.9) * std::numbers::pi / 180.0;
  Eigen::Vector3d dir(std::cos(el) * std::sin(az), std::cos(el) * std::cos(az), std::sin(el));  // target -> eye
  Eigen::Vector3d up(0, 0, 1);
  Eigen::Vector3d right = (-dir).cross(up).normalized();
  Eigen::Vector3d true_up = right.cross(-dir);
  centre += (cam.pan_x * right + cam.pan_y * true_up) * radius;
  Eigen::Vector3d eye = centre + dir * dist;
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
  // Camera frame: x right, y down (Vulkan), z forward (into the screen).
  Eigen::Vector3d fwd = -dir, down = -true_up;
  view.block<1, 3>(0, 0) = right.transpose();
  view.block<1, 3>(1, 0) = down.transpose();
  view.block<1, 3>(2, 0) = fwd.transpose();
  view(0, 3) = -right.dot(eye);
  view(1, 3) = -down.dot(eye);
  view(2, 3) = -fwd.dot(eye);
  double near = std::max(dist - radius * 1.5, dist * 1e-3), far = dist + radius * 1.5;
  double f = 1.0 / std::tan(fov / 2);
  Eigen::Matrix4d proj = Eigen::Matrix4d::Zero();
  proj(0, 0) = f / std::max(aspect, 1e-6);
  proj(1, 1) = f;
  proj(2, 2) = far / (far - near);  // z_view = near -> 0, far -> 1
  proj(2, 3) = -far * near / (far - near);
  proj(3, 2) = 1.0;
  if (towards_eye) *towards_eye = dir.cast<float>();
  return (proj * view).cast<float>();
}

std::array<float, 4> slice_rect(double w_mm, double h_mm, double aspect, double zoom, double pan_x, double pan_y) {
  // In NDC a unit is half the viewport; fit the slice's aspect into the viewport's.
  double slice_aspect = w_mm / std::max(h_mm, 1e-9);
  double sx = 1, sy = 1;
  if (slice_aspect > aspect) sy = aspect / slice_aspect;
  else sx = slice_aspect / aspect;
  sx *= zoom;
  sy *= zoom;
  return {static_cast<float>(pan_x - sx), static_cast<float>(pan_y - sy), static_cast<float>(pan_x + sx),
          static_cast<float>(pan_y + sy)};
}

std::array<int, 2> parse_size(std::string_view s) {
  auto x = s.find('x');
  int w = 0, h = 0;
  bool ok = x != std::string_view::npos;
  if (ok) {
    auto r1 = std::from_chars(s.data(), s.data() + x, w);
    auto r2 = std::from_chars(s.data() + x + 1, s.data() + s.size(), h);
    ok = r1.ec == std::errc() && r1.ptr == s.data() + x && r2.ec == std::errc() && r2.ptr == s.data() + s.size();
  }
  if (!ok || w < 16 || h < 16 || w > 8192 || h > 8192)
    fail(ErrorKind::InvalidInput, fmt::format("--size '{}': expected WxH with 16..8192 pixels each", s));
  return {w, h};
}

std::array<float, 2> parse_window(std::string_view s) {
  auto parts = split(s, ',');
  if (parts.size() != 2) fail(ErrorKind::InvalidInput, fmt::format("--window '{}': expected LO,HI", s));
  double lo = parse_number(parts[0], "--window low"), hi = parse_number(parts[1], "--window high");
  if (!(hi > lo)) fail(ErrorKind::InvalidInput, fmt::format("--window '{}': HI must be above LO", s));
  return {static_cast<float>(lo), static_cast<float>(hi)};
}

}  // namespace hewmesh::view
