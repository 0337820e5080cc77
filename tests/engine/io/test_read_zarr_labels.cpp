// read_labels on an OME-Zarr label store of uint8 or uint16 reads the voxels straight into uint16
// (read_ome_zarr_labels_direct): the same labels, grid and info as the float route, 2 bytes per voxel,
// the memory limit checked against those, a --volume past the one volume refused; other types still
// take the float route.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/io/ome_zarr.h>
#include <hewmesh/io/volume_io.h>

#include <filesystem>
#include <random>

#include "test_support.h"

using namespace hewmesh;
namespace fs = std::filesystem;

namespace {

LabelVolume random_labels(const std::array<int64_t, 3>& dims, int max_label, uint32_t seed) {
  Grid g = Grid::axis_aligned(dims, {0.5, 0.7, 1.1}, {3, -2, 5});
  LabelVolume l(g, 0);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> d(0, max_label);
  for (auto& v : l.data) v = static_cast<uint16_t>(d(rng));
  return l;
}

}  // namespace

TEST_CASE("read_labels takes a uint8 or uint16 Zarr label store straight to uint16, as the float route reads it", "[io][zarr]") {
  const fs::path dir = test::scratch_dir("read_zarr_labels");
  for (const int max_label : {7, 255, 1000, 65535}) {
    INFO("labels up to " << max_label);
    const LabelVolume l = random_labels({37, 21, 13}, max_label, 11 + max_label);
    io::ZarrWriteOptions zo;
    zo.chunks = {16, 8, 5};
    const fs::path store = dir / ("l" + std::to_string(max_label) + ".zarr");
    io::write_ome_zarr_labels(l, store, zo);
    io::VolumeFileInfo info;
    LabelVolume direct;
    REQUIRE(io::read_ome_zarr_labels_direct(store, {}, info, direct));
    CHECK(info.type == (max_label <= 255 ? DataType::UInt8 : DataType::UInt16));
    CHECK(direct.data == l.data);
    CHECK(direct.grid.same_geometry(l.grid));
    const LabelVolume through = io::read_labels(store);
    CHECK(through.data == l.data);
    // The float route, for the comparison: read_volume gives the same values.
    const Volume v = io::read_volume(store);
    bool same = true;
    for (std::size_t i = 0; i < v.data.size(); ++i) same = same && v.data[i] == float(l.data[i]);
    CHECK(same);
    // The memory limit counts 2 bytes per voxel.
    io::ReadOptions tight;
    tight.max_bytes = static_cast<uint64_t>(l.grid.voxel_count()) * 2 - 1;
    CHECK_THROWS_AS(io::read_labels(store, tight), Error);
    tight.max_bytes = static_cast<uint64_t>(l.grid.voxel_count()) * 2;
    CHECK(io::read_labels(store, tight).data == l.data);
    io::ReadOptions second;
    second.volume_index = 1;
    CHECK_THROWS_AS(io::read_labels(store, second), Error);
  }
  // A float image store is not a label store of this kind: the float route (and its integer checks) reads it.
  Volume f(Grid::axis_aligned({9, 8, 7}, {1, 1, 1}), 2.0f);
  const fs::path fstore = dir / "float.zarr";
  io::write_ome_zarr_image(f, fstore);
  io::VolumeFileInfo info;
  LabelVolume direct;
  CHECK_FALSE(io::read_ome_zarr_labels_direct(fstore, {}, info, direct));
  CHECK(io::read_labels(fstore).data == std::vector<uint16_t>(9 * 8 * 7, 2));
}
