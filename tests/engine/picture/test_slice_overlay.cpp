// Report pictures: a labelled slice shows each label's palette colour where that label is, the grey
// image elsewhere, and round-trips through PNG.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/picture/png_image.h>
#include <hewmesh/picture/slice_overlay.h>

#include <stb_image.h>

#include "test_support.h"

using namespace hewmesh;

namespace {
// 20 x 10 x 6 volume: intensity = x * 10; label 1 for x < 5, label 2 for x >= 15, else background.
void make(Volume& v, LabelVolume& l) {
  Grid g = Grid::axis_aligned({20, 10, 6}, {1, 1, 1});
  v = Volume(g);
  l = LabelVolume(g);
  for (int64_t z = 0; z < 6; ++z)
    for (int64_t y = 0; y < 10; ++y)
      for (int64_t x = 0; x < 20; ++x) {
        v.at(x, y, z) = static_cast<float>(x * 10);
        l.at(x, y, z) = x < 5 ? 1 : (x >= 15 ? 2 : 0);
      }
}
}  // namespace

TEST_CASE("an axial overlay shows label colours over their voxels and plain grey elsewhere", "[report]") {
  Volume v;
  LabelVolume l;
  make(v, l);
  picture::SliceOverlayParams p;
  p.scale = 3;
  p.opacity = 1.0;  // pure label colour where labelled
  p.window = std::array<float, 2>{0.0f, 190.0f};
  picture::RgbImage img = picture::render_slice(v, &l, p);
  REQUIRE(img.width == 60);
  REQUIRE(img.height == 30);
  auto c1 = picture::label_colour(1), c2 = picture::label_colour(2);
  const uint8_t* left = img.pixel(3, 15);    // voxel x = 1
  const uint8_t* right = img.pixel(55, 15);  // voxel x = 18
  const uint8_t* mid = img.pixel(30, 15);    // voxel x = 10: grey 100/190*255
  CHECK(std::equal(left, left + 3, c1.begin()));
  CHECK(std::equal(right, right + 3, c2.begin()));
  CHECK(int(mid[0]) == 134);
  CHECK(mid[0] == mid[1]);
  CHECK(mid[1] == mid[2]);
}

TEST_CASE("a slice picture written as PNG reads back with the same pixels", "[report]") {
  Volume v;
  LabelVolume l;
  make(v, l);
  picture::RgbImage img = picture::render_slice(v, &l, {picture::SliceAxis::Coronal, 4, 0.5, 2, std::nullopt});
  auto dir = test::scratch_dir("slice_png");
  picture::write_png(img, dir / "coronal.png");
  int w = 0, h = 0, n = 0;
  unsigned char* back = stbi_load((dir / "coronal.png").c_str(), &w, &h, &n, 3);
  REQUIRE(back != nullptr);
  CHECK(w == img.width);
  CHECK(h == img.height);
  CHECK(std::equal(back, back + w * h * 3, img.rgb.begin()));
  stbi_image_free(back);
}

TEST_CASE("a slice index outside the volume is refused", "[report]") {
  Volume v;
  LabelVolume l;
  make(v, l);
  CHECK_THROWS_AS(picture::render_slice(v, &l, {picture::SliceAxis::Axial, 6, 0.5, 1, std::nullopt}), Error);
}
