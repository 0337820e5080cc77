// The synthetic brain of `hewmesh bench segment` (segment/brain_phantom.h): the same voxels whatever the
// chunking, the same values python3-zarr reads, tissues in T1 intensity order, and a score that is 1 for
// the true labels and drops for wrong ones.
#include <hewmesh/io/ome_zarr.h>
#include <hewmesh/io/zarr_store.h>
#include <hewmesh/segment/brain_phantom.h>

#include <catch2/catch.hpp>

#include <cstdlib>
#include <fstream>

#include "test_support.h"
#include "volume_io_fixtures.h"

using namespace hewmesh;
using namespace hewmesh::segment;
namespace fs = std::filesystem;

namespace {

// Dims that no chunk size below divides.
BrainPhantomParams odd_phantom() {
  BrainPhantomParams p;
  p.dims = {50, 37, 29};
  return p;
}

// Level 0 of an image store, every voxel, x fastest.
std::vector<uint8_t> read_all(const fs::path& store) {
  const io::ZarrArray a = io::open_ome_zarr(store).arrays.at(0);
  const auto& s = a.meta().shape;
  std::vector<uint8_t> v(static_cast<std::size_t>(s[0] * s[1] * s[2]));
  a.read_region({{0, 0, 0}, s}, DataType::UInt8, v.data());
  return v;
}

io::ZarrWriteOptions chunked(int64_t c) {
  io::ZarrWriteOptions o;
  o.chunks = {c, c, c};
  return o;
}

// The phantom's true tissues as a label store at `store` (uint8 labels, chunks of 16).
io::ZarrArray true_labels(const BrainPhantomParams& p, const fs::path& store, int shift) {
  LabelVolume l(Grid::axis_aligned(p.dims, {1, 1, 1}));
  for (int64_t z = 0; z < p.dims[2]; ++z)
    for (int64_t y = 0; y < p.dims[1]; ++y)
      for (int64_t x = 0; x < p.dims[0]; ++x)
        l.at(x, y, z) = static_cast<uint16_t>((static_cast<int>(brain_phantom_tissue(p, x, y, z)) + shift) % brain_tissue_count);
  io::write_ome_zarr_labels(l, store, chunked(16));
  return io::open_ome_zarr(store).arrays.at(0);
}

}  // namespace

TEST_CASE("the phantom store holds the same voxels for chunks of 16 and of 40 on dims they do not divide", "[segment][phantom][zarr]") {
  const fs::path dir = test::scratch_dir("brain_phantom_chunks");
  const BrainPhantomParams p = odd_phantom();
  const BrainPhantomReport a = write_brain_phantom(p, dir / "c16.zarr", chunked(16));
  const BrainPhantomReport b = write_brain_phantom(p, dir / "c40.zarr", chunked(40));
  CHECK(io::open_ome_zarr(dir / "c16.zarr").arrays.at(0).meta().chunks == std::vector<int64_t>{16, 16, 16});
  CHECK(io::open_ome_zarr(dir / "c40.zarr").arrays.at(0).meta().chunks == std::vector<int64_t>{29, 37, 40});
  const std::vector<uint8_t> va = read_all(dir / "c16.zarr"), vb = read_all(dir / "c40.zarr");
  REQUIRE(va.size() == static_cast<std::size_t>(50 * 37 * 29));
  int64_t differ = 0, off_function = 0;
  for (int64_t z = 0; z < p.dims[2]; ++z)
    for (int64_t y = 0; y < p.dims[1]; ++y)
      for (int64_t x = 0; x < p.dims[0]; ++x) {
        const auto i = static_cast<std::size_t>(x + p.dims[0] * (y + p.dims[1] * z));
        differ += va[i] != vb[i];
        off_function += va[i] != brain_phantom_intensity(p, x, y, z);
      }
  CHECK(differ == 0);
  CHECK(off_function == 0);
  CHECK(a.tissue_voxels == b.tissue_voxels);
  CHECK(a.tissue_voxels[0] + a.tissue_voxels[1] + a.tissue_voxels[2] + a.tissue_voxels[3] == a.voxels);
}

TEST_CASE("the phantom's tissues are all present, in T1 order: background < CSF < GM < WM", "[segment][phantom]") {
  BrainPhantomParams p;
  p.dims = {64, 64, 64};
  double sum[brain_tissue_count] = {};
  int64_t count[brain_tissue_count] = {};
  for (int64_t z = 0; z < p.dims[2]; ++z)
    for (int64_t y = 0; y < p.dims[1]; ++y)
      for (int64_t x = 0; x < p.dims[0]; ++x) {
        const int t = static_cast<int>(brain_phantom_tissue(p, x, y, z));
        sum[t] += brain_phantom_intensity(p, x, y, z);
        ++count[t];
      }
  for (int t = 0; t < brain_tissue_count; ++t) {
    INFO("tissue " << t << ": " << count[t] << " voxels");
    CHECK(count[t] > 64 * 64 * 64 / 50);  // every tissue holds at least 2% of the volume
    if (t > 0) CHECK(sum[t] / count[t] > sum[t - 1] / count[t - 1] + 20);
  }
  // The noise depends on the seed, the geometry does not.
  BrainPhantomParams q = p;
  q.seed = 2;
  int64_t same_value = 0;
  for (int64_t x = 0; x < 64; ++x) {
    CHECK(brain_phantom_tissue(p, x, 30, 33) == brain_phantom_tissue(q, x, 30, 33));
    same_value += brain_phantom_intensity(p, x, 30, 33) == brain_phantom_intensity(q, x, 30, 33);
  }
  CHECK(same_value < 32);
}

TEST_CASE("the phantom score is 1 for the true labels, and counts a relabelling as wrong", "[segment][phantom]") {
  const fs::path dir = test::scratch_dir("brain_phantom_score");
  const BrainPhantomParams p = odd_phantom();
  const BrainPhantomScore right = score_brain_phantom(p, true_labels(p, dir / "right.zarr", 0));
  CHECK(right.sa == 1.0);
  CHECK(right.brain_voxels > 50 * 37 * 29 / 5);
  CHECK(right.confusion[0][0] + right.brain_voxels == 50 * 37 * 29);
  const BrainPhantomScore wrong = score_brain_phantom(p, true_labels(p, dir / "wrong.zarr", 1));
  CHECK(wrong.sa == 0.0);
  CHECK(wrong.brain_voxels == right.brain_voxels);
  BrainPhantomParams other = p;
  other.dims = {50, 37, 30};
  CHECK_THROWS_AS(score_brain_phantom(other, true_labels(p, dir / "right.zarr", 0)), Error);
}

TEST_CASE("python3-zarr reads the phantom store as we do, voxel for voxel", "[segment][phantom][zarr][python]") {
  const char* env = std::getenv("HEWMESH_PYTHON");
  const std::string python = env && *env ? env : HEWMESH_TEST_PYTHON;
  if (std::system((python + " -c 'import zarr, numpy' > /dev/null 2>&1").c_str()) != 0)
    HEWMESH_SKIP("python3 with zarr and numpy not available (apt install python3-zarr python3-numpy)");
  const fs::path dir = test::scratch_dir("brain_phantom_python");
  const BrainPhantomParams p = odd_phantom();
  write_brain_phantom(p, dir / "phantom.zarr", chunked(16));
  const std::vector<uint8_t> ours = read_all(dir / "phantom.zarr");
  std::ofstream(dir / "ours.u8", std::ios::binary).write(reinterpret_cast<const char*>(ours.data()), static_cast<std::streamsize>(ours.size()));
  std::ofstream(dir / "compare.py") << R"(import sys, zarr, numpy as np
d = sys.argv[1]
a = np.asarray(zarr.open(d + "/phantom.zarr", mode="r")["0"][:])
ours = np.fromfile(d + "/ours.u8", dtype=np.uint8).reshape(29, 37, 50)
assert a.dtype == np.uint8 and a.shape == (29, 37, 50), (a.dtype, a.shape)
print("voxels", a.size, "differ", int((a != ours).sum()))
sys.exit(0 if (a == ours).all() else 1)
)";
  const int rc = std::system((python + " " + (dir / "compare.py").string() + " " + dir.string() + " > " + (dir / "log").string() + " 2>&1").c_str());
  INFO(test::slurp(dir / "log"));
  CHECK(rc == 0);
}
