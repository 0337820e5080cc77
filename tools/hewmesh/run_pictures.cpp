#include "run_pictures.h"

#include <hewmesh/error.h>
#include <hewmesh/picture/png_image.h>
#include <hewmesh/picture/slice_overlay.h>
#include <hewmesh/pipeline/pictures.h>

#include <fmt/format.h>

#include <cmath>

#include "terminal.h"

#if HEWMESH_HAVE_VIEWER
#include <session.h>  // viewer/src (hewmesh::view)
#endif

namespace fs = std::filesystem;

namespace hewmesh::tool {

namespace {

#if HEWMESH_HAVE_VIEWER
const std::pair<picture::SliceAxis, const char*> kSlices[] = {
    {picture::SliceAxis::Axial, "axial"}, {picture::SliceAxis::Coronal, "coronal"}, {picture::SliceAxis::Sagittal, "sagittal"}};

std::vector<pipeline::Picture> viewer_pictures(gpu::Context& ctx, const pipeline::PictureSources& src, const fs::path& dir) {
  std::vector<pipeline::Picture> pics;
  view::Inputs slices;
  slices.image = *src.image;
  if (src.labels) slices.labels = *src.labels;
  for (const auto& [axis, name] : kSlices) {
    view::ViewOptions o;
    o.view = axis == picture::SliceAxis::Axial ? view::ViewKind::Axial : axis == picture::SliceAxis::Coronal ? view::ViewKind::Coronal
                                                                                           : view::ViewKind::Sagittal;
    std::string file = fmt::format("labels_{}.png", name);
    picture::write_png(view::render_offscreen(ctx, slices, o, 640, 640), dir / file);
    pics.push_back({file, fmt::format("{} middle slice with labels", name)});
  }
  slices = {};
  // Meshes cut open across y (a coronal cut through the middle), seen from the front and a little above.
  auto cut_view = [](const Eigen::AlignedBox3d& b, view::ColourBy c) {
    view::ViewOptions o;
    o.view = view::ViewKind::ThreeD;
    o.camera.azimuth_deg = 25;
    o.camera.elevation_deg = 25;
    o.cut = {1, b.center()[1]};
    // Closer than "fit the bounding sphere" (which leaves the cut half small in the frame).
    o.camera.distance = 0.62 * 0.5 * b.diagonal().norm() / std::sin(17.5 * 3.14159265358979 / 180) * 1.1;
    o.colour_by = c;
    o.edges = 0.35f;
    return o;
  };
  if (src.tet) {
    view::Inputs in;
    in.mesh = *src.tet;
    auto b = in.mesh_bounds();
    picture::write_png(view::render_offscreen(ctx, in, cut_view(b, view::ColourBy::Material), 960, 720), dir / "tet_cut.png");
    pics.push_back({"tet_cut.png", "tet mesh cut open at the middle coronal plane, by material"});
    picture::write_png(view::render_offscreen(ctx, in, cut_view(b, view::ColourBy::MinDihedral), 960, 720),
              dir / "tet_dihedral.png");
    pics.push_back({"tet_dihedral.png", "tet mesh cut open, by minimum dihedral angle (red 0°, blue 70.5°)"});
  }
  if (src.hex) {
    view::Inputs in;
    in.hex = *src.hex;
    auto b = in.mesh_bounds();
    picture::write_png(view::render_offscreen(ctx, in, cut_view(b, view::ColourBy::ScaledJacobian), 960, 720),
              dir / "hex_scaled_jacobian.png");
    pics.push_back({"hex_scaled_jacobian.png", "hex mesh cut open at the middle coronal plane, by scaled Jacobian (red 0, blue 1)"});
  }
  return pics;
}
#endif

}  // namespace

std::vector<pipeline::Picture> write_run_pictures(const GlobalOptions& g, const pipeline::PictureSources& src, const fs::path& dir) {
  if (!src.image) fail(ErrorKind::Internal, "internal error: pictures without an image");
#if HEWMESH_HAVE_VIEWER
  if (g.device != "cpu") {
    std::unique_ptr<gpu::Context> ctx;
    try {
      ctx = view::open_graphics(g.device == "gpu" ? gpu::DeviceChoice::Gpu : gpu::DeviceChoice::Auto, false);
    } catch (const Error& e) {
      if (e.kind() != ErrorKind::Device) throw;
      notice(g, std::string("hewmesh: pictures: ") + e.what() + "; writing CPU slice pictures only");
    }
    if (ctx) return viewer_pictures(*ctx, src, dir);
  }
#else
  (void)g;
#endif
  return pipeline::write_slice_pictures(src, dir);
}

}  // namespace hewmesh::tool
