// Coarser label grids for meshing: majority vote per block, re-voted to keep volumes, same world frame.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/mesh/downsample_labels.h>

#include <cmath>

using namespace hewmesh;

TEST_CASE("downsampling by 2 takes each block's majority label and keeps block centres in world space", "[downsample]") {
  LabelVolume l(Grid::axis_aligned({5, 4, 4}, {1, 1, 2}, {10, 20, 30}));
  for (int64_t z = 0; z < 4; ++z)
    for (int64_t y = 0; y < 4; ++y)
      for (int64_t x = 0; x < 5; ++x) l.at(x, y, z) = x < 2 ? 3 : (x < 4 ? 1 : 2);
  l.at(0, 0, 0) = 1;  // one dissenting voxel does not change block (0,0,0)'s majority (7 of 8 are 3)
  LabelVolume c = mesh::downsample_labels(l, 2);
  REQUIRE(c.grid.dims == std::array<int64_t, 3>{3, 2, 2});
  CHECK(c.grid.spacing == std::array<double, 3>{2, 2, 4});
  CHECK(c.at(0, 0, 0) == 3);
  CHECK(c.at(1, 1, 1) == 1);
  CHECK(c.at(2, 0, 0) == 2);  // partial block at the far border
  // The coarse voxel (0,0,0) is centred on the middle of fine voxels 0 and 1 on each axis.
  Eigen::Vector3d w = c.grid.to_world(0, 0, 0);
  CHECK(w.x() == Approx(10.5));
  CHECK(w.y() == Approx(20.5));
  CHECK(w.z() == Approx(31.0));
}

TEST_CASE("a two-label tie in a block goes to the lower label, and step 1 is the identity", "[downsample]") {
  LabelVolume l(Grid::axis_aligned({2, 2, 2}, {1, 1, 1}));
  for (std::size_t i = 0; i < l.data.size(); ++i) l.data[i] = i % 2 ? 5 : 4;
  CHECK(mesh::downsample_labels(l, 2).at(0, 0, 0) == 4);
  CHECK(mesh::downsample_labels(l, 1).data == l.data);
  CHECK_THROWS_AS(mesh::downsample_labels(l, 0), Error);
}

namespace {
std::array<int64_t, 4> counts(const LabelVolume& v) {
  std::array<int64_t, 4> n{};
  for (uint16_t l : v.data) n[l]++;
  return n;
}
}  // namespace

TEST_CASE("downsampling keeps each label's volume within a coarse voxel where a majority vote loses thin layers", "[downsample]") {
  // A ball (label 3) in a box (1) with a one-voxel shell (2) around the ball: by majority the shell is
  // mostly outvoted at step 3.
  const int64_t n = 30;
  LabelVolume l(Grid::axis_aligned({n, n, n}, {1, 1, 1}));
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) {
        const double r = std::sqrt((x - 14.5) * (x - 14.5) + (y - 14.5) * (y - 14.5) + (z - 14.5) * (z - 14.5));
        l.at(x, y, z) = r < 9 ? 3 : r < 10 ? 2 : 1;
      }
  const auto fine = counts(l);
  for (int step : {2, 3}) {
    const int64_t cube = int64_t{step} * step * step;
    mesh::DownsampleLabelsReport r;
    const auto kept = counts(mesh::downsample_labels(l, step, true, &r));
    const auto voted = counts(mesh::downsample_labels(l, step, false));
    INFO("step " << step << " fine shell " << fine[2] << " majority " << voted[2] * cube << " kept " << kept[2] * cube);
    CHECK(std::abs(voted[2] * cube - fine[2]) > fine[2] / 10);  // the bias being fixed
    CHECK(r.revoted_blocks > 0);
    for (int m = 1; m <= 3; ++m) CHECK(std::abs(kept[static_cast<std::size_t>(m)] * cube - fine[static_cast<std::size_t>(m)]) <= cube);
  }
}
