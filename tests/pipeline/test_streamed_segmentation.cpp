// The streamed segmentation (pipeline/streamed_segmentation.h): an OME-Zarr image segmented block by block
// with its globals frozen from a strided sample equals, voxel for voxel, the frozen segmentation of the
// whole volume at once with the same globals (speck merge included), on volumes whose sizes are no
// multiple of the blocks or chunks; and the written label store is a complete OME-Zarr label image.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/io/ome_zarr.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/pipeline/streamed_segmentation.h>
#include <hewmesh/segment/brain_phantom.h>
#include <hewmesh/segment/frozen_segmentation.h>

#include <filesystem>

#include "test_support.h"

using namespace hewmesh;
namespace fs = std::filesystem;

namespace {

struct Case {
  std::array<int64_t, 3> dims;
  int64_t chunk, block, sample_voxels;
  double noise, inu;
};

}  // namespace

TEST_CASE("streamed segmentation equals the frozen segmentation of the whole volume", "[pipeline][stream]") {
  const fs::path dir = test::scratch_dir("streamed");
  for (const Case c : {Case{{75, 66, 53}, 16, 32, 60000, 3, 20}, Case{{70, 61, 57}, 16, 32, 40000, 9, 40},
                       Case{{96, 40, 33}, 8, 24, 200000, 5, 0}}) {
    INFO("dims " << c.dims[0] << "x" << c.dims[1] << "x" << c.dims[2] << " block " << c.block);
    segment::BrainPhantomParams bp;
    bp.dims = c.dims;
    bp.noise_percent = c.noise;
    bp.inu_percent = c.inu;
    io::ZarrWriteOptions zo;
    zo.chunks = {c.chunk, c.chunk, c.chunk};
    const fs::path image_store = dir / "image.zarr", label_store = dir / "labels.zarr";
    segment::write_brain_phantom(bp, image_store, zo);

    pipeline::StreamedSegmentParams sp;
    sp.segment.threads = 2;
    sp.sample_voxels = c.sample_voxels;
    sp.block = {c.block, c.block, c.block};
    sp.sweeps = 5;
    sp.write.chunks = {c.chunk, c.chunk, c.chunk};
    const pipeline::StreamedSegmentReport r = pipeline::segment_streamed(io::open_ome_zarr(image_store), label_store, sp);
    CHECK(r.blocks > 8);
    CHECK(r.halo == segment::frozen_halo(r.frozen));
    REQUIRE(r.changed.size() == 5);

    const Volume whole = io::read_volume(image_store);
    const LabelVolume ref = segment::segment_frozen(whole, r.frozen, r.min_segment_voxels, 2);
    const LabelVolume got = io::read_labels(label_store);
    REQUIRE(got.grid.dims == ref.grid.dims);
    int64_t differ = 0;
    for (std::size_t i = 0; i < ref.data.size(); ++i) differ += got.data[i] != ref.data[i];
    CHECK(differ == 0);
    // The class counts are those of the labels written.
    std::vector<int64_t> counts(4, 0);
    for (const uint16_t l : got.data) ++counts.at(l);
    CHECK(counts == r.class_voxels);
    // A complete label image: a pyramid, and it scores as a segmentation of the phantom.
    const io::OmeImage img = io::open_ome_zarr(label_store);
    CHECK(img.levels.size() >= 1);
    const segment::BrainPhantomScore s = segment::score_brain_phantom(bp, img.arrays.at(0));
    CHECK(s.sa > 0.93);
    fs::remove_all(image_store);
    fs::remove_all(label_store);
  }
}

TEST_CASE("streamed segmentation refuses a memory limit that holds no block", "[pipeline][stream]") {
  const fs::path dir = test::scratch_dir("streamed_refuse");
  segment::BrainPhantomParams bp;
  bp.dims = {40, 40, 40};
  segment::write_brain_phantom(bp, dir / "image.zarr");
  pipeline::StreamedSegmentParams sp;
  sp.memory_limit = 1'000'000;
  sp.sample_voxels = 20000;
  CHECK_THROWS_AS(pipeline::segment_streamed(io::open_ome_zarr(dir / "image.zarr"), dir / "labels.zarr", sp), Error);
  CHECK_FALSE(fs::exists(dir / "labels.zarr"));
}
