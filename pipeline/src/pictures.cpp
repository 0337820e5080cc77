#include <hewmesh/pipeline/pictures.h>

#include <hewmesh/error.h>
#include <hewmesh/picture/png_image.h>
#include <hewmesh/picture/slice_overlay.h>

#include <fmt/format.h>

#include <utility>

namespace hewmesh::pipeline {

std::vector<Picture> write_slice_pictures(const PictureSources& src, const std::filesystem::path& dir) {
  if (!src.image) fail(ErrorKind::Internal, "internal error: pictures without an image");
  const std::pair<picture::SliceAxis, const char*> slices[] = {
      {picture::SliceAxis::Axial, "axial"}, {picture::SliceAxis::Coronal, "coronal"}, {picture::SliceAxis::Sagittal, "sagittal"}};
  std::vector<Picture> pics;
  for (const auto& [axis, name] : slices) {
    picture::SliceOverlayParams p;
    p.axis = axis;
    std::string file = fmt::format("labels_{}.png", name);
    picture::write_png(picture::render_slice(*src.image, src.labels, p), dir / file);
    pics.push_back({file, fmt::format("{} middle slice with labels", name)});
  }
  return pics;
}

}  // namespace hewmesh::pipeline
