// Window mode under a real X server (ctest runs these under xvfb-run): the window opens on the Vulkan
// device, draws frames that are not blank, follows a resize with a new swapchain of the new size, and
// closes when asked. Skipped without a display.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>

#include "live_feed.h"
#include "window.h"
#include "view_test_support.h"

#include <cstdlib>
#include <atomic>
#include <chrono>
#include <set>
#include <string>
#include <thread>

using namespace hewmesh;
using namespace hewmesh::test;

namespace {

bool have_display() {
  const char* d = std::getenv("DISPLAY");
  return d && *d;
}

view::Inputs window_inputs() {
  view::Inputs in;
  Grid g = Grid::axis_aligned({24, 16, 8}, {1, 1, 1});
  in.image = Volume(g);
  in.labels = LabelVolume(g);
  for (int64_t z = 0; z < 8; ++z)
    for (int64_t y = 0; y < 16; ++y)
      for (int64_t x = 0; x < 24; ++x) {
        in.image->at(x, y, z) = static_cast<float>(x + y);
        in.labels->at(x, y, z) = x < 8 ? 1 : x >= 16 ? 2 : 0;
      }
  in.mesh = box_mesh(4, 2, 2, 0.5, [](const Eigen::Vector3d& c) { return uint16_t(c.x() < 1 ? 1 : 2); });
  in.image_name = "generated";
  return in;
}

std::size_t distinct_colours(const picture::RgbImage& img) {
  std::set<uint32_t> s;
  for (int y = 0; y < img.height; y += 3)
    for (int x = 0; x < img.width; x += 3) {
      const uint8_t* p = img.pixel(x, y);
      s.insert(uint32_t(p[0]) << 16 | uint32_t(p[1]) << 8 | p[2]);
    }
  return s.size();
}

}  // namespace

TEST_CASE("a window draws non-blank frames, follows a resize and closes", "[window]") {
  if (!have_display()) HEWMESH_SKIP("no X display (run under xvfb-run)");
  if (!graphics_context()) HEWMESH_SKIP_NO_DEVICE("no Vulkan device (install mesa-vulkan-drivers)");
  view::ViewOptions vo;  // axial slice with labels
  view::WindowOptions wo;
  wo.width = 320;
  wo.height = 240;
  wo.validation = true;
  view::Window w(window_inputs(), vo, wo);
  for (int i = 0; i < 3; ++i) REQUIRE(w.frame());
  CHECK(w.extent().width == 320);
  CHECK(w.extent().height == 240);
  picture::RgbImage a = w.capture();
  REQUIRE(a.width == 320);
  REQUIRE(a.height == 240);
  // The slice (grey ramp and both label colours) and the panels: many colours, not one clear colour.
  CHECK(distinct_colours(a) > 20);
  w.resize(400, 300);
  for (int i = 0; i < 50 && w.extent().width != 400; ++i) {
    REQUIRE(w.frame());
  }
  CHECK(w.extent().width == 400);
  CHECK(w.extent().height == 300);
  CHECK(w.swapchain_rebuilds() >= 1);
  picture::RgbImage b = w.capture();
  CHECK(b.width == 400);
  CHECK(b.height == 300);
  CHECK(distinct_colours(b) > 20);
  INFO("frames drawn: " << w.frames_drawn());
  w.request_close();
  CHECK_FALSE(w.frame());
  auto msgs = w.context().validation_messages();
  std::string all;
  for (const auto& m : msgs) all += m + "\n";
  INFO(all);
  CHECK(w.context().validation_enabled());
  CHECK(msgs.empty());
}

TEST_CASE("the 3D view in a window shows both materials of a generated mesh", "[window]") {
  if (!have_display()) HEWMESH_SKIP("no X display (run under xvfb-run)");
  if (!graphics_context()) HEWMESH_SKIP_NO_DEVICE("no Vulkan device (install mesa-vulkan-drivers)");
  view::ViewOptions vo;
  vo.view = view::ViewKind::ThreeD;
  vo.camera.azimuth_deg = 0;
  vo.camera.elevation_deg = 0;
  vo.edges = 0;
  view::WindowOptions wo;
  wo.width = 320;
  wo.height = 240;
  wo.validation = true;
  wo.panels = false;  // the picture alone
  view::Window w(window_inputs(), vo, wo);
  REQUIRE(w.frame());
  picture::RgbImage img = w.capture();
  // Front view: material 2 (x > 1) on the left half of the screen, material 1 on the right.
  CHECK(fraction_near(img, 100, 110, 150, 130, picture::label_colour(2), 2) > 0.95);
  CHECK(fraction_near(img, 170, 110, 220, 130, picture::label_colour(1), 2) > 0.95);
  CHECK(w.context().validation_messages().empty());
}

TEST_CASE("live mode: the window follows the job's posts, and closing it early lets the job finish", "[window]") {
  if (!have_display()) HEWMESH_SKIP("no X display (run under xvfb-run)");
  if (!graphics_context()) HEWMESH_SKIP_NO_DEVICE("no Vulkan device (install mesa-vulkan-drivers)");
  view::WindowOptions wo;
  wo.width = 320;
  wo.height = 240;
  wo.frames = 4;  // the "person" closes the window after 4 frames, long before the job ends
  std::atomic<bool> job_finished{false};
  std::atomic<int> posts{0};
  bool told = false, finished_when_told = true;
  view::run_live(
      [&](view::LiveFeed& feed) {
        auto in = window_inputs();
        feed.image(*in.image);
        for (int i = 0; i < 40 && !feed.stop_requested(); ++i) {
          feed.status("step " + std::to_string(i));
          feed.labels(*in.labels);
          ++posts;
          std::this_thread::sleep_for(std::chrono::milliseconds(25));
        }
        feed.tet(*in.mesh);
        job_finished = true;
      },
      {}, wo,
      [&] {
        told = true;
        finished_when_told = job_finished.load();
      });
  CHECK(told);                     // the window went first ...
  CHECK_FALSE(finished_when_told);  // ... while the job was still running ...
  CHECK(job_finished);             // ... and the job still ran to its end
  CHECK(posts == 40);
}

TEST_CASE("live mode: an error in the job reaches the caller after the window closes", "[window]") {
  if (!have_display()) HEWMESH_SKIP("no X display (run under xvfb-run)");
  if (!graphics_context()) HEWMESH_SKIP_NO_DEVICE("no Vulkan device (install mesa-vulkan-drivers)");
  view::WindowOptions wo;
  wo.width = 200;
  wo.height = 150;
  wo.close_when_done = true;
  CHECK_THROWS_AS(view::run_live([](view::LiveFeed&) { fail(ErrorKind::InvalidInput, "bad stage input"); }, {}, wo),
                  Error);
}
