// --view: what a running command shows besides the terminal. The hooks are empty unless a live window
// is attached (viewer/src/live.h); commands call them when a stage has something to show, and
// StageProgress forwards its progress lines and checks stop_requested with the interrupt flag.
#pragma once
#include <hewmesh/hex_mesh.h>
#include <hewmesh/tet_mesh.h>
#include <hewmesh/volume.h>

#include <functional>
#include <string>

#include "commands.h"

namespace hewmesh::tool {

struct LiveHooks {
  std::function<void(const std::string&)> status;
  std::function<void(const Volume&)> image;
  std::function<void(const LabelVolume&)> labels;
  std::function<void(const TetMesh&)> tet;
  std::function<void(const HexMesh&)> hex;
  std::function<bool()> stop_requested;
};
LiveHooks& live_hooks();

// True when this hewmesh was built with the viewer (HEWMESH_BUILD_VIEWER).
bool viewer_built();
// Runs job on a worker thread with a live window attached to live_hooks(); returns when the job has
// ended and the window is closed. Closing the window early lets the job finish. Throws Error(Device)
// without a display (before the job starts) and Error(Unsupported) when built without the viewer; the
// job's own errors are re-thrown.
void run_with_live_view(const GlobalOptions& g, const std::function<void()>& job, bool close_when_done = false);

}  // namespace hewmesh::tool
