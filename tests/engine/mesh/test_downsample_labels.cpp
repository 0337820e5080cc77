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

TEST_CASE("on anisotropic voxels the meshing steps make near-cubic cells, and per-axis blocks keep volumes", "[downsample]") {
  // A 1 x 1 x 3 mm scan (the real BrainWeb 3 mm head): step 3 on every axis would give 3 x 3 x 9 mm cells.
  const Grid g = Grid::axis_aligned({30, 30, 10}, {1, 1, 3});
  CHECK(mesh::isotropic_steps(g, 3) == std::array<int, 3>{3, 3, 1});
  CHECK(mesh::isotropic_steps(g, 1) == std::array<int, 3>{1, 1, 1});
  CHECK(mesh::isotropic_steps(Grid::axis_aligned({8, 8, 8}, {1, 1, 1}), 3) == std::array<int, 3>{3, 3, 3});
  // 0.957 x 0.957 x 1.5 mm (the head CT): 3, 3, 2 (2.9 x 2.9 x 3.0 mm cells).
  CHECK(mesh::isotropic_steps(Grid::axis_aligned({8, 8, 8}, {0.957, 0.957, 1.5}), 3) == std::array<int, 3>{3, 3, 2});
  LabelVolume l(g, 0);
  for (int64_t z = 0; z < 10; ++z)
    for (int64_t y = 0; y < 30; ++y)
      for (int64_t x = 0; x < 30; ++x) {
        const double r = std::sqrt((x - 14.3) * (x - 14.3) + (y - 15.1) * (y - 15.1) + 9.0 * (z - 4.6) * (z - 4.6));
        l.at(x, y, z) = r < 6 ? 2 : r < 11 ? 1 : 0;
      }
  const LabelVolume c = mesh::downsample_labels(l, mesh::isotropic_steps(g, 3));
  REQUIRE(c.grid.dims == std::array<int64_t, 3>{10, 10, 10});
  CHECK(c.grid.spacing == std::array<double, 3>{3, 3, 3});
  // The world frame is kept: coarse voxel (i, j, k) sits at the centre of its 3 x 3 x 1 block.
  const Eigen::Vector3d w = c.grid.voxel_to_world.block<3, 4>(0, 0) * Eigen::Vector4d(1, 2, 3, 1);
  CHECK(w.isApprox(Eigen::Vector3d(4, 7, 9)));
  for (uint16_t lab : {1, 2}) {
    int64_t fine = 0, coarse = 0;
    for (uint16_t v : l.data) fine += v == lab;
    for (uint16_t v : c.data) coarse += v == lab;
    INFO("label " << lab << ": " << fine << " fine voxels, " << coarse << " coarse cells of 9");
    CHECK(std::abs(9 * coarse - fine) <= 9);
  }
}
