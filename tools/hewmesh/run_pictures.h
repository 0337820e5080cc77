// The pictures of a pipeline run (report.html shows them): the middle slices with the labels, the tet
// mesh cut open by material and by minimum dihedral angle, the hex mesh cut open by scaled Jacobian. They
// are the viewer's offscreen renders (hewmesh-view --screenshot); without the viewer or a Vulkan device,
// CPU slice overlays (report/slice_overlay) instead.
#pragma once
#include <hewmesh/hex_mesh.h>
#include <hewmesh/tet_mesh.h>
#include <hewmesh/volume.h>

#include <nlohmann/json.hpp>

#include <filesystem>

#include "commands.h"

namespace hewmesh::tool {

struct PictureSources {
  const Volume* image = nullptr;        // required
  const LabelVolume* labels = nullptr;  // on the image's grid, or null
  const TetMesh* tet = nullptr;         // or null
  const HexMesh* hex = nullptr;         // or null
};

// Writes the pictures into dir (atomically, each) and returns [{file, caption}, ...] for report.json.
nlohmann::json write_run_pictures(const GlobalOptions& g, const PictureSources& src, const std::filesystem::path& dir);

}  // namespace hewmesh::tool
