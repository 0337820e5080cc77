// OmeLabelWriter: an OME-Zarr label store whose level 0 arrives a block of whole chunks at a time and whose
// coarser levels are made from the finer one chunk by chunk, so that no level is ever whole in memory.
// The groups and arrays are the ones write_ome_zarr_labels writes (ome_zarr_write.h holds what both use).
#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/io/ome_zarr.h>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cstring>

#include "../core/parallel.h"
#include "ome_zarr_write.h"
#include "zarr_pyramid.h"

namespace hewmesh::io {

namespace fs = std::filesystem;

namespace {

using Box3 = std::array<int64_t, 3>;

std::string triple(const Box3& v) {
  std::string s = "(";
  for (int a = 0; a < 3; ++a) s.append(a ? ", " : "").append(std::to_string(v[a]));
  return s.append(")");
}

// Runs f with an OutputSet of its own, committed when f returns: what f writes with write_atomic is in
// place on return, whatever set the calling thread has open (so that a chunk written can be read back at
// once, and one chunk is never left waiting in another writer's set).
template <class F>
void in_place(F&& f) {
  OutputSet set(OutputSet::Mode::Independent);
  f();
  set.commit();
}

// Voxels of box [begin, end) (x, y, z).
int64_t box_voxels(const Box3& begin, const Box3& end) { return (end[0] - begin[0]) * (end[1] - begin[1]) * (end[2] - begin[2]); }

// The chunk index (Zarr order z, y, x) of entry t of a chunk grid (z, y, x), x fastest.
std::vector<int64_t> chunk_at(int64_t t, const std::vector<int64_t>& grid) {
  return {t / (grid[1] * grid[2]), (t / grid[2]) % grid[1], t % grid[2]};
}

// f(chunk) for every chunk of `grid` (z, y, x) in parallel, one chunk per task.
template <class F>
void for_each_chunk_of(const std::vector<int64_t>& grid, F&& f) {
  core::detail::for_each_index(static_cast<std::size_t>(grid[0] * grid[1] * grid[2]),
                               [&](std::size_t t) { f(chunk_at(static_cast<int64_t>(t), grid)); }, 1);
}

// A chunk's box as x, y, z begin and end.
void chunk_box_xyz(const ZarrArray& arr, std::span<const int64_t> chunk, Box3& begin, Box3& end) {
  const ZarrBox b = arr.chunk_box(chunk);
  begin = {b.begin[2], b.begin[1], b.begin[0]};
  end = {b.end[2], b.end[1], b.end[0]};
}

// Copies a box of nx × ny × nz uint16 voxels (x fastest, rows `src_row` apart, slices `src_slice` apart)
// into a chunk buffer of `type` elements (rows chunk x apart, slices chunk x · chunk y apart).
void copy_into_chunk(const uint16_t* src, int64_t src_row, int64_t src_slice, const Box3& n, DataType type,
                     const std::vector<int64_t>& chunk_shape, std::byte* dst) {
  const std::size_t item = size_of(type);
  for (int64_t z = 0; z < n[2]; ++z)
    for (int64_t y = 0; y < n[1]; ++y)
      convert_elements(DataType::UInt16, src + z * src_slice + y * src_row, type,
                       dst + static_cast<std::size_t>((z * chunk_shape[1] + y) * chunk_shape[2]) * item, static_cast<std::size_t>(n[0]));
}

// The values present in level 0, marked from several threads at once.
class PresentLabels {
 public:
  PresentLabels() : flag_(65536) {}
  void mark(const uint16_t* v, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i)
      if (!flag_[v[i]].load(std::memory_order_relaxed)) flag_[v[i]].store(true, std::memory_order_relaxed);
  }
  std::vector<bool> values() const {
    std::vector<bool> out(flag_.size());
    for (std::size_t i = 0; i < flag_.size(); ++i) out[i] = flag_[i].load();
    return out;
  }

 private:
  std::vector<std::atomic<bool>> flag_;
};

// Writes level `coarse` (its .zarray made already) from level `fine`, each chunk the 2×2×2 mode
// (detail::downsample_mode) of the fine region it covers; marks the fine values in `present` when given.
void make_level(const ZarrArray& fine, const ZarrArray& coarse, DataType type, PresentLabels* present) {
  const std::vector<int64_t>& fine_shape = fine.meta().shape;  // z, y, x
  const std::vector<int64_t>& cs = coarse.meta().chunks;
  tbb::enumerable_thread_specific<std::vector<std::byte>> buffers;
  for_each_chunk_of(coarse.meta().chunk_grid(), [&](const std::vector<int64_t>& chunk) {
    Box3 cb, ce;
    chunk_box_xyz(coarse, chunk, cb, ce);
    ZarrBox region;  // z, y, x: the fine voxels of the coarse chunk's 2×2×2 blocks
    for (int a = 0; a < 3; ++a) {
      region.begin.push_back(2 * cb[2 - a]);
      region.end.push_back(std::min(2 * ce[2 - a], fine_shape[static_cast<std::size_t>(a)]));
    }
    LabelVolume block, mode;
    // Isolated: a thread waiting on the inner loops takes no other chunk of this level meanwhile, so it
    // holds one chunk's regions at a time.
    tbb::this_task_arena::isolate([&] {
      Grid g;
      g.dims = {region.end[2] - region.begin[2], region.end[1] - region.begin[1], region.end[0] - region.begin[0]};
      block = LabelVolume(g);
      fine.read_region(region, DataType::UInt16, block.data.data());
      if (present) present->mark(block.data.data(), block.data.size());
      mode = detail::downsample_mode(block);
    });
    HEWMESH_ASSERT(mode.grid.dims == (Box3{ce[0] - cb[0], ce[1] - cb[1], ce[2] - cb[2]}), "make_level: block dims");
    std::vector<std::byte>& buf = buffers.local();
    buf.assign(coarse.chunk_bytes(), std::byte{0});
    copy_into_chunk(mode.data.data(), mode.grid.dims[0], mode.grid.dims[0] * mode.grid.dims[1], mode.grid.dims, type, cs, buf.data());
    in_place([&] { coarse.write_chunk(chunk, buf); });
  });
}

// Marks the values of level 0 (inside its shape, not the edge chunks' padding) in `present`.
void mark_level(const ZarrArray& arr, PresentLabels& present) {
  const std::vector<int64_t>& c = arr.meta().chunks;
  const std::size_t item = arr.meta().item_size();
  tbb::enumerable_thread_specific<std::vector<uint16_t>> rows;
  arr.read_all_chunks([&](std::span<const int64_t> chunk, std::span<const std::byte> data) {
    Box3 b, e;
    chunk_box_xyz(arr, chunk, b, e);
    std::vector<uint16_t>& row = rows.local();
    row.resize(static_cast<std::size_t>(e[0] - b[0]));
    for (int64_t z = 0; z < e[2] - b[2]; ++z)
      for (int64_t y = 0; y < e[1] - b[1]; ++y) {
        convert_elements(arr.meta().type, data.data() + static_cast<std::size_t>((z * c[1] + y) * c[2]) * item, DataType::UInt16,
                         row.data(), row.size());
        present.mark(row.data(), row.size());
      }
  });
}

}  // namespace

OmeLabelWriter::OmeLabelWriter(const Grid& g, DataType type, const fs::path& store, const ZarrWriteOptions& opts)
    : grid_(g), type_(type), store_(store), opts_(opts) {
  detail::check_zarr_write_options(opts, store);
  if (type != DataType::UInt8 && type != DataType::UInt16)
    fail(ErrorKind::InvalidInput, store.string() + ": labels are stored as uint8 or uint16, not " + to_string(type));
  for (int64_t d : g.dims)
    if (d < 1) fail(ErrorKind::InvalidInput, store.string() + ": label grid dims " + triple(g.dims) + " must each be >= 1");
  tmp_ = detail::temporary_store(store);
  try {
    in_place([&] { level0_ = ZarrArray::create(tmp_, "labels/" + opts_.label_name + "/0", detail::zarr_level_meta(grid_, type_, opts_)); });
  } catch (...) {
    discard_temporary(tmp_);
    throw;
  }
}

OmeLabelWriter::OmeLabelWriter(Attached, const fs::path& temporary, const Grid& g, DataType type, const ZarrWriteOptions& opts)
    : grid_(g), type_(type), store_(temporary), tmp_(temporary), opts_(opts), attached_(true) {
  detail::check_zarr_write_options(opts, temporary);
  level0_ = ZarrArray::open(tmp_, "labels/" + opts_.label_name + "/0");
  const ZarrArrayMeta want = detail::zarr_level_meta(grid_, type_, opts_);
  if (level0_.meta().shape != want.shape || level0_.meta().chunks != want.chunks || level0_.meta().type != want.type)
    fail(ErrorKind::InvalidInput, temporary.string() + ": attach: level 0's shape, chunks or type differ from the writer's");
}

std::unique_ptr<OmeLabelWriter> OmeLabelWriter::attach(const fs::path& temporary, const Grid& g, DataType type,
                                                       const ZarrWriteOptions& opts) {
  return std::unique_ptr<OmeLabelWriter>(new OmeLabelWriter(Attached{}, temporary, g, type, opts));
}

OmeLabelWriter::~OmeLabelWriter() {
  if (!done_ && !attached_) discard_temporary(tmp_);
}

std::array<int64_t, 3> OmeLabelWriter::chunks() const {
  return {std::min(opts_.chunks[0], grid_.dims[0]), std::min(opts_.chunks[1], grid_.dims[1]), std::min(opts_.chunks[2], grid_.dims[2])};
}

void OmeLabelWriter::check_open(const char* what) const {
  if (done_) fail(ErrorKind::InvalidInput, store_.string() + ": " + what + " after commit()");
}

void OmeLabelWriter::write_region(const Box3& begin, const Box3& end, std::span<const uint16_t> data) {
  check_open("write_region");
  const Box3 c = chunks();
  const std::string where = store_.string() + ": write_region " + triple(begin) + " .. " + triple(end) + ": ";
  for (int a = 0; a < 3; ++a) {
    if (begin[a] < 0 || begin[a] >= end[a] || end[a] > grid_.dims[a])
      fail(ErrorKind::InvalidInput, where + "not a non-empty box inside dims " + triple(grid_.dims));
    if (begin[a] % c[a] != 0 || (end[a] % c[a] != 0 && end[a] != grid_.dims[a]))
      fail(ErrorKind::InvalidInput, where + "not whole chunks: begin must lie on the chunk grid " + triple(c) +
                                        " and end on it or at dims " + triple(grid_.dims));
  }
  if (static_cast<int64_t>(data.size()) != box_voxels(begin, end))
    fail(ErrorKind::InvalidInput, where + std::to_string(data.size()) + " values given, the box has " + std::to_string(box_voxels(begin, end)));
  if (type_ == DataType::UInt8) {
    const auto big = std::find_if(data.begin(), data.end(), [](uint16_t v) { return v > 255; });
    if (big != data.end()) fail(ErrorKind::InvalidInput, where + "label " + std::to_string(*big) + " does not fit the store's uint8");
  }
  const Box3 n = {end[0] - begin[0], end[1] - begin[1], end[2] - begin[2]};
  const std::vector<int64_t> first = {begin[2] / c[2], begin[1] / c[1], begin[0] / c[0]};  // z, y, x
  const std::vector<int64_t> count = {(end[2] - 1) / c[2] - first[0] + 1, (end[1] - 1) / c[1] - first[1] + 1, (end[0] - 1) / c[0] - first[2] + 1};
  tbb::enumerable_thread_specific<std::vector<std::byte>> buffers;
  for_each_chunk_of(count, [&](std::vector<int64_t> chunk) {
    for (int a = 0; a < 3; ++a) chunk[static_cast<std::size_t>(a)] += first[static_cast<std::size_t>(a)];
    Box3 cb, ce;
    chunk_box_xyz(level0_, chunk, cb, ce);
    std::vector<std::byte>& buf = buffers.local();
    buf.assign(level0_.chunk_bytes(), std::byte{0});  // an edge chunk's padding stays 0
    const uint16_t* src = data.data() + ((cb[2] - begin[2]) * n[1] + (cb[1] - begin[1])) * n[0] + (cb[0] - begin[0]);
    copy_into_chunk(src, n[0], n[0] * n[1], {ce[0] - cb[0], ce[1] - cb[1], ce[2] - cb[2]}, type_, level0_.meta().chunks, buf.data());
    in_place([&] { level0_.write_chunk(chunk, buf); });
  });
}

void OmeLabelWriter::read_region(const Box3& begin, const Box3& end, std::span<uint16_t> out) const {
  check_open("read_region");
  const std::string where = store_.string() + ": read_region " + triple(begin) + " .. " + triple(end) + ": ";
  for (int a = 0; a < 3; ++a)
    if (begin[a] < 0 || begin[a] > end[a] || end[a] > grid_.dims[a])
      fail(ErrorKind::InvalidInput, where + "not a box inside dims " + triple(grid_.dims));
  if (static_cast<int64_t>(out.size()) != box_voxels(begin, end))
    fail(ErrorKind::InvalidInput, where + "room for " + std::to_string(out.size()) + " values, the box has " + std::to_string(box_voxels(begin, end)));
  level0_.read_region(ZarrBox{{begin[2], begin[1], begin[0]}, {end[2], end[1], end[0]}}, DataType::UInt16, out.data());
}

void OmeLabelWriter::commit() {
  check_open("commit");
  if (attached_) fail(ErrorKind::InvalidInput, tmp_.string() + ": commit() on an attached writer (the owner commits)");
  done_ = true;  // from here on the temporary is removed here or handed to commit_folder
  try {
    const int levels = pyramid_level_count(grid_.dims, opts_.pyramid_levels);
    const std::string group = "labels/" + opts_.label_name;
    PresentLabels present;
    ZarrArray fine = level0_;
    Grid g;
    g.dims = grid_.dims;
    for (int k = 1; k < levels; ++k) {
      for (int a = 0; a < 3; ++a) g.dims[a] = (g.dims[a] + 1) / 2;
      ZarrArray coarse;
      in_place([&] { coarse = ZarrArray::create(tmp_, group + "/" + std::to_string(k), detail::zarr_level_meta(g, type_, opts_)); });
      make_level(fine, coarse, type_, k == 1 ? &present : nullptr);
      fine = coarse;
    }
    if (levels == 1) mark_level(level0_, present);
    in_place([&] {
      detail::write_label_store_groups(tmp_, grid_, levels, opts_);
      detail::write_zarr_group(tmp_ / group, detail::label_group_attrs(grid_, levels, opts_, present.values()));
    });
    commit_folder(tmp_, store_);
  } catch (...) {
    discard_temporary(tmp_);
    throw;
  }
}

}  // namespace hewmesh::io
