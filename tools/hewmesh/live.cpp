#include "live.h"

#include <hewmesh/error.h>

#include <cstdlib>

#include "device.h"
#include "terminal.h"

#if HEWMESH_HAVE_VIEWER
#include <live_feed.h>  // viewer/src (hewmesh::view)
#endif

namespace hewmesh::tool {

LiveHooks& live_hooks() {
  static LiveHooks hooks;
  return hooks;
}

bool viewer_built() { return HEWMESH_HAVE_VIEWER != 0; }

void run_with_live_view(const GlobalOptions& g, const std::function<void()>& job, bool close_when_done) {
#if HEWMESH_HAVE_VIEWER
  const char* x11 = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  if ((!x11 || !*x11) && (!wayland || !*wayland))
    fail(ErrorKind::Device, "--view needs a display (DISPLAY and WAYLAND_DISPLAY are unset); run without --view");
  view::ViewOptions vo;
  view::WindowOptions wo;
  wo.width = 1100;
  wo.height = 800;
  wo.close_when_done = close_when_done;
  if (g.device == "gpu") wo.device = gpu::DeviceChoice::Gpu;
  view::run_live(
      [&](view::LiveFeed& feed) {
        auto& h = live_hooks();
        h.status = [&feed](const std::string& s) { feed.status(s); };
        h.image = [&feed](const Volume& v) { feed.image(v); };
        h.labels = [&feed](const LabelVolume& l) { feed.labels(l); };
        h.tet = [&feed](const TetMesh& m) { feed.tet(m); };
        h.hex = [&feed](const HexMesh& m) { feed.hex(m); };
        h.stop_requested = [&feed] { return feed.stop_requested(); };
        struct Detach {
          ~Detach() { live_hooks() = LiveHooks{}; }
        } detach;
        job();
      },
      vo, wo, [&g] { notice(g, "hewmesh: the window was closed; the job goes on (Ctrl-C stops it)"); });
#else
  (void)g;
  (void)job;
  (void)close_when_done;
  fail(ErrorKind::Unsupported, "--view: this hewmesh was built without the viewer (HEWMESH_BUILD_VIEWER=OFF)");
#endif
}

}  // namespace hewmesh::tool
