#include <hewmesh/gpu/buffer.h>
#include <hewmesh/gpu/kernel.h>
#include <hewmesh/gpu/segment_gpu.h>
#include <hewmesh/gpu/submit.h>
#include <hewmesh/segment/cvt_loop.h>
#include <hewmesh/segment/cvt_steps.h>
#include <hewmesh/segment/ring_counts.h>
#include <hewmesh/shaders/registry.h>

#include <algorithm>
#include <array>
#include <map>
#include <span>
#include <string>
#include <vector>

namespace hewmesh::gpu {

namespace {

constexpr uint32_t kOutside = 0xFFFFFFFFu, kNone = 0xFFFFFFFEu;
constexpr uint32_t kWorkgroup = 256;

struct AssignPush {
  uint32_t base, first, count, classes, words, use_counts, first_partial, per_thread;
};
struct ScatterPush {
  uint32_t base, first, count, words, nx, ny, nz, ring;
};
struct UpdatePush {
  uint32_t base, first, count, classes, words, method, first_partial, class_first, per_thread, interior;
};
// seg_update / seg_assign: classes per seg_update dispatch (SEG_BLOCK in the shader) and voxels per
// invocation (each invocation loops over that many voxels, strided by the workgroup size, so that the
// workgroup's one reduction and its barriers are paid once per kWorkgroup · kPerThread voxels).
constexpr uint32_t kUpdateBlock = 8, kPerThread = 64;
constexpr uint32_t kUpdateValues = 1 + 2 * kUpdateBlock;

// One dispatch: voxels [first, first + count) of a slab whose bindings cover voxels [base, end).
struct Piece {
  uint64_t base, end, first, count;
};

// z-slabs whose window (slab ± ω slices, start aligned for binding offsets) fits one binding of
// `voxel_bytes` per voxel; each slab split into dispatches of at most max_groups workgroups.
std::vector<Piece> plan_pieces(const Context& ctx, const Grid& g, int omega, uint64_t voxel_bytes, uint64_t binding) {
  const uint64_t nx = uint64_t(g.dims[0]), ny = uint64_t(g.dims[1]), nz = uint64_t(g.dims[2]);
  const uint64_t slice = nx * ny, n = slice * nz;
  const uint64_t align_bytes = std::max<uint64_t>(ctx.info().min_storage_buffer_offset_alignment, 16);
  const uint64_t align_vox = std::max<uint64_t>(1, align_bytes / 4);
  const uint64_t window = binding / voxel_bytes;
  uint64_t slab;
  if (n <= window) {
    slab = nz;
  } else {
    const uint64_t slices = window > align_vox ? (window - align_vox) / slice : 0;
    if (slices <= uint64_t(2 * omega))
      fail(ErrorKind::Unsupported, "a slice of " + std::to_string(nx) + " x " + std::to_string(ny) +
                                       " voxels with omega " + std::to_string(omega) +
                                       " does not fit one storage binding of this device");
    slab = slices - uint64_t(2 * omega);
  }
  const uint64_t max_groups = std::min<uint64_t>(ctx.info().max_workgroup_count_x ? ctx.info().max_workgroup_count_x : 65535, 65535);
  const uint64_t chunk = max_groups * kWorkgroup;
  std::vector<Piece> out;
  for (uint64_t z0 = 0; z0 < nz; z0 += slab) {
    const uint64_t z1 = std::min(nz, z0 + slab);
    uint64_t base = (z0 > uint64_t(omega) ? (z0 - uint64_t(omega)) * slice : 0) / align_vox * align_vox;
    uint64_t end = std::min(n, (z1 + uint64_t(omega)) * slice);
    if (slab >= nz) base = 0, end = n;
    for (uint64_t v = z0 * slice; v < z1 * slice; v += chunk)
      out.push_back({base, end, v, std::min(chunk, z1 * slice - v)});
  }
  return out;
}

uint32_t groups(uint64_t count) { return static_cast<uint32_t>((count + kWorkgroup - 1) / kWorkgroup); }
// Workgroups of the looping kernels (seg_update, seg_assign).
uint32_t loop_groups(uint64_t count) {
  const uint64_t per_group = uint64_t(kWorkgroup) * kPerThread;
  return static_cast<uint32_t>((count + per_group - 1) / per_group);
}

// Binding of voxels [q.base, q.end) of a buffer of `bytes` per voxel.
Binding window(const Buffer& b, const Piece& q, uint64_t bytes) {
  return Binding(b, q.base * bytes, (q.end - q.base) * bytes);
}

// The device side of one segmentation: the kernels, the z-slab plan and the buffers (intensities g;
// labels prev/next as uint32, kOutside or kNone before the first assignment; the ω-ring counts, two 16-bit
// counters a word; the edge-weight table; the centroids; the ring offsets; the per-workgroup partials and
// changed counts), with the steps of segment::CvtSteps as methods.
class SegmentDevice {
 public:
  SegmentDevice(Context& ctx, const segment::CvtStart& start, const segment::SegmentParams& p,
                const SegmentGpuOptions& options);
  // U_0 by intensity; the scatter from "none" is the initial full count.
  void assign_initial(std::span<const float> c) {
    upload_generators(c, {});
    assign(false);
  }
  int64_t reassign(std::span<const float> c, std::span<const float> offsets) {
    upload_generators(c, offsets);
    return assign(edges_);
  }
  segment::CvtSums sums(std::span<const float> c);
  void set_intensities(segment::IntensityView g) { upload_intensities(g); }
  std::span<const uint8_t> labels();
  void report(segment::SegmentReport& r) const;

 private:
  void upload_inputs(const segment::CvtStart& start);
  // The decoded intensities (the CPU steps' floats) into g_buf_, a block at a time: no float copy of the
  // whole volume on the host.
  void upload_intensities(segment::IntensityView g) {
    constexpr std::size_t kBlock = std::size_t{1} << 20;
    std::vector<float> block;
    for (std::size_t b = 0; b < g.size(); b += kBlock) {
      const std::size_t e = std::min(g.size(), b + kBlock);
      block.resize(e - b);
      for (std::size_t i = b; i < e; ++i) block[i - b] = g[i];
      g_buf_.upload(std::span<const float>(block), b);
    }
  }
  // The centroid buffer: L generators, then L per-class distance offsets (zeros when none).
  void upload_generators(std::span<const float> c, std::span<const float> offsets) {
    cent_.upload(c);
    const std::vector<float> zeros(c.size(), 0.0f);
    cent_.upload(offsets.empty() ? std::span<const float>(zeros) : offsets, c.size());
  }
  int64_t assign(bool use_counts);
  void account(const Timings& t);

  Context& ctx_;
  uint64_t n_;
  uint32_t nx_, ny_, nz_, L_, W_;
  bool edges_;
  uint32_t method_, interior_;
  std::vector<std::array<int, 3>> ring_;
  Kernel k_assign_, k_scatter_, k_update_;
  std::vector<Piece> pieces_;
  uint32_t class_blocks_;
  TypedBuffer<float> g_buf_, table_buf_, cent_, partials_;
  TypedBuffer<uint32_t> prev_, next_, counts_, changed_;
  TypedBuffer<int32_t> offsets_;
  std::vector<uint8_t> host_labels_;
  std::map<std::string, double> kernel_time_;
};

uint64_t binding_limit(const Context& ctx, const SegmentGpuOptions& o) {
  return o.max_binding_bytes ? std::min(o.max_binding_bytes, ctx.max_binding_bytes()) : ctx.max_binding_bytes();
}

SegmentDevice::SegmentDevice(Context& ctx, const segment::CvtStart& start, const segment::SegmentParams& p,
                             const SegmentGpuOptions& options)
    : ctx_(ctx),
      n_(uint64_t(start.input.grid.voxel_count())),
      nx_(uint32_t(start.input.grid.dims[0])),
      ny_(uint32_t(start.input.grid.dims[1])),
      nz_(uint32_t(start.input.grid.dims[2])),
      L_(uint32_t(p.classes)),
      W_((L_ + 1) / 2),
      edges_(p.method != segment::SegmentMethod::KMeans),
      method_(p.method == segment::SegmentMethod::KMeans ? 0u : p.method == segment::SegmentMethod::EWCVT ? 1u : 2u),
      interior_(segment::interior_centroids(p) ? 1u : 0u),
      ring_(segment::ring_offsets(p.omega)),
      k_assign_(ctx, shaders::Kernel::seg_assign, {7, sizeof(AssignPush), kWorkgroup}),
      k_scatter_(ctx, shaders::Kernel::seg_scatter, {4, sizeof(ScatterPush), kWorkgroup}),
      k_update_(ctx, shaders::Kernel::seg_update, {6, sizeof(UpdatePush), kWorkgroup}),
      pieces_(plan_pieces(ctx, start.input.grid, p.omega, edges_ ? 4ull * W_ : 4ull, binding_limit(ctx, options))),
      class_blocks_((L_ + kUpdateBlock - 1) / kUpdateBlock) {
  uint64_t total_groups = 0;
  for (const Piece& q : pieces_) total_groups += loop_groups(q.count);
  g_buf_ = TypedBuffer<float>(ctx, n_);
  prev_ = TypedBuffer<uint32_t>(ctx, n_);
  next_ = TypedBuffer<uint32_t>(ctx, n_);
  counts_ = TypedBuffer<uint32_t>(ctx, edges_ ? n_ * W_ : 1);
  table_buf_ = TypedBuffer<float>(ctx, start.edge_table.size());
  cent_ = TypedBuffer<float>(ctx, 2 * L_, MemoryUse::HostVisible);
  offsets_ = TypedBuffer<int32_t>(ctx, 4 * ring_.size());
  partials_ = TypedBuffer<float>(ctx, total_groups * class_blocks_ * kUpdateValues, MemoryUse::HostVisible);
  changed_ = TypedBuffer<uint32_t>(ctx, total_groups, MemoryUse::HostVisible);
  upload_inputs(start);
}

// g = f, the edge table, the ring offsets as (x, y, z, 0), every label "none" (clustered) or "outside",
// and zero counts.
void SegmentDevice::upload_inputs(const segment::CvtStart& start) {
  const segment::CvtInput& in = start.input;
  upload_intensities(in.f);
  table_buf_.upload(start.edge_table);
  std::vector<int32_t> off4;
  for (const auto& d : ring_) off4.insert(off4.end(), {d[0], d[1], d[2], 0});
  offsets_.upload(off4);
  std::vector<uint32_t> init(n_);
  for (uint64_t i = 0; i < n_; ++i) init[i] = in.inside[i] ? kNone : kOutside;
  prev_.upload(init);
  if (edges_) counts_.fill_zero();
}

void SegmentDevice::account(const Timings& t) {
  for (const auto& d : t.dispatches) kernel_time_[d.label] += d.seconds;
}

// Assignment (use_counts: with the edge term), then the incremental count update and next → prev; returns
// the number of changed labels.
int64_t SegmentDevice::assign(bool use_counts) {
  Recorder rec(ctx_);
  uint32_t part = 0;
  for (const Piece& q : pieces_) {
    AssignPush push{uint32_t(q.base), uint32_t(q.first), uint32_t(q.count), L_, W_, use_counts ? 1u : 0u, part, kPerThread};
    const Binding cb = edges_ ? window(counts_, q, 4ull * W_) : Binding(counts_);
    rec.dispatch(k_assign_,
                 {window(g_buf_, q, 4), cb, window(prev_, q, 4), window(next_, q, 4), Binding(table_buf_), Binding(cent_),
                  Binding(changed_)},
                 push, loop_groups(q.count), "seg_assign");
    part += loop_groups(q.count);
  }
  rec.barrier();
  if (edges_) {
    for (const Piece& q : pieces_) {
      ScatterPush push{uint32_t(q.base), uint32_t(q.first), uint32_t(q.count), W_, nx_, ny_, nz_, uint32_t(ring_.size())};
      rec.dispatch(k_scatter_, {window(prev_, q, 4), window(next_, q, 4), window(counts_, q, 4ull * W_), Binding(offsets_)},
                   push, groups(q.count), "seg_scatter");
    }
    rec.barrier();
  }
  rec.copy(next_, prev_, n_ * 4);
  rec.barrier();
  account(rec.submit_and_wait());
  std::vector<uint32_t> ch = changed_.download();
  int64_t s = 0;
  for (uint64_t i = 0; i < part; ++i) s += ch[i];
  return s;
}

// seg_update per class block and piece, then the per-workgroup partials added on the host in double.
segment::CvtSums SegmentDevice::sums(std::span<const float> c) {
  upload_generators(c, {});
  Recorder rec(ctx_);
  uint32_t part = 0;
  for (uint32_t blk = 0; blk < class_blocks_; ++blk)
    for (const Piece& q : pieces_) {
      UpdatePush push{uint32_t(q.base), uint32_t(q.first), uint32_t(q.count), L_, W_, method_, part,
                      blk * kUpdateBlock, kPerThread, interior_};
      const Binding cb = edges_ ? window(counts_, q, 4ull * W_) : Binding(counts_);
      rec.dispatch(k_update_, {window(g_buf_, q, 4), cb, window(prev_, q, 4), Binding(table_buf_), Binding(cent_), Binding(partials_)},
                   push, loop_groups(q.count), "seg_update");
      part += loop_groups(q.count);
    }
  account(rec.submit_and_wait());
  std::vector<float> pv = partials_.download();
  segment::CvtSums s;
  s.weighted_sum.assign(std::size_t(L_), 0.0);
  s.weight.assign(std::size_t(L_), 0.0);
  const uint32_t per_block = part / class_blocks_;
  for (uint32_t gi = 0; gi < part; ++gi) {
    const float* row = pv.data() + std::size_t(gi) * kUpdateValues;
    const uint32_t blk = gi / per_block, k0 = blk * kUpdateBlock;
    if (blk == 0) s.energy += row[0];
    for (uint32_t j = 0; j < kUpdateBlock && k0 + j < L_; ++j) {
      s.weighted_sum[k0 + j] += row[1 + j];
      s.weight[k0 + j] += row[1 + kUpdateBlock + j];
    }
  }
  return s;
}

std::span<const uint8_t> SegmentDevice::labels() {
  std::vector<uint32_t> l = prev_.download();
  host_labels_.resize(n_);
  for (uint64_t i = 0; i < n_; ++i) host_labels_[i] = l[i] == kOutside ? 0 : static_cast<uint8_t>(l[i]);
  return host_labels_;
}

void SegmentDevice::report(segment::SegmentReport& r) const {
  r.device = ctx_.info().name;
  for (const auto& [name, sec] : kernel_time_) r.kernel_seconds.emplace_back(name, sec);
}

}  // namespace

namespace {

// The loop on the device for a start made by start_segmentation.
segment::SegmentResult run_on_device(Context& ctx, segment::CvtStart& start, const segment::SegmentParams& p,
                                     const SegmentGpuOptions& options) {
  if (uint64_t(start.input.grid.voxel_count()) >= (uint64_t(1) << 32) - 2)
    fail(ErrorKind::Unsupported, "volumes of 2^32 voxels or more are not supported on the GPU");
  SegmentDevice device(ctx, start, p, options);
  segment::CvtSteps steps;
  steps.assign_initial = [&](std::span<const float> c) { device.assign_initial(c); };
  steps.reassign = [&](std::span<const float> c, std::span<const float> offsets) { return device.reassign(c, offsets); };
  steps.sums = [&](std::span<const float> c) { return device.sums(c); };
  steps.set_intensities = [&](segment::IntensityView g) { device.set_intensities(g); };
  steps.labels = [&] { return device.labels(); };
  steps.report = [&](segment::SegmentReport& r) { device.report(r); };
  return segment::run_segmentation(start, p, steps);
}

}  // namespace

segment::SegmentResult segment_volume_gpu(Context& ctx, const Volume& image, const LabelVolume* mask,
                                          const segment::SegmentParams& p, const SegmentGpuOptions& options) {
  segment::CvtStart start = segment::start_segmentation(image, mask, p);
  return run_on_device(ctx, start, p, options);
}

segment::SegmentResult segment_volume_gpu(Context& ctx, Volume&& image, const LabelVolume* mask,
                                          const segment::SegmentParams& p, const SegmentGpuOptions& options) {
  segment::CvtStart start = segment::start_segmentation(image, mask, p);
  image = Volume();  // start.input holds what the segmentation reads
  return run_on_device(ctx, start, p, options);
}

}  // namespace hewmesh::gpu
