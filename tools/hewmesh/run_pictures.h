// The pictures of `hewmesh run` (the pipeline's picture hook, report.html shows them): the middle slices
// with the labels, the tet mesh cut open by material and by minimum dihedral angle, the hex mesh cut
// open by scaled Jacobian. They are the viewer's offscreen renders (hewmesh-view --screenshot); without
// the viewer, under --device cpu or without a Vulkan device, the pipeline's CPU slice overlays
// (pipeline::write_slice_pictures) instead, with a notice when a device was wanted but did not open.
#pragma once
#include <hewmesh/pipeline/pictures.h>

#include <filesystem>
#include <vector>

#include "commands.h"

namespace hewmesh::tool {

// Writes the pictures into dir (atomically, each) and returns them for report.json.
std::vector<pipeline::Picture> write_run_pictures(const GlobalOptions& g, const pipeline::PictureSources& src,
                                                  const std::filesystem::path& dir);

}  // namespace hewmesh::tool
