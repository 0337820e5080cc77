// The pictures of a pipeline run (report.html shows them). The renderer is the caller's (the viewer's
// offscreen renderer lives above the pipeline) through a PictureWriter; write_slice_pictures is the
// fallback the pipeline uses without one: the image's three middle slices with the labels over them, as
// CPU overlays (engine/picture: slice_overlay), labels_axial.png, labels_coronal.png, labels_sagittal.png.
#pragma once
#include <hewmesh/hex_mesh.h>
#include <hewmesh/tet_mesh.h>
#include <hewmesh/volume.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace hewmesh::pipeline {

struct PictureSources {
  const Volume* image = nullptr;        // required
  const LabelVolume* labels = nullptr;  // on the image's grid, or null
  const TetMesh* tet = nullptr;         // or null
  const HexMesh* hex = nullptr;         // or null
};

// One picture written: its file name inside the output folder and a caption for the report.
struct Picture {
  std::string file;
  std::string caption;
};

// Writes pictures of src into dir (each atomically) and returns them in the order to show.
using PictureWriter = std::function<std::vector<Picture>(const PictureSources& src, const std::filesystem::path& dir)>;

// The CPU slice overlays described above. Throws Error(Internal) without src.image, Error(Io) when a
// file cannot be written.
std::vector<Picture> write_slice_pictures(const PictureSources& src, const std::filesystem::path& dir);

}  // namespace hewmesh::pipeline
