// GPU driver of the CVT segmentation (engine segment.h: k-means, EWCVT-3D, HEWCVT-3D): the same params
// and the same result as segment::segment_volume, with the per-voxel work on a Vulkan device. The engine's
// one iteration loop (segment::run_segmentation, cvt_loop.h) runs on the host, with the driver's device
// steps (segment::CvtSteps) plugged in. Kernels (shaders/segment): seg_assign (edge-weighted nearest
// generator, eq. 1), seg_scatter (the incremental ω-ring count update from the voxels whose label changed,
// which is also the initial full count) and seg_update (the energy and the centroid-update sums, one
// partial per workgroup, added on the host in double). The host does the scaling, initialisation, the
// bias-field fit (on the downloaded labels; the corrected image is then uploaded), the convergence tests,
// label sorting and merging.
//
// Labels equal the CPU reference's except where two distances tie within float rounding: the centroid
// sums are added in a different order (float per workgroup here, double on the CPU), so centroids can
// differ in the last bits. Volumes larger than one storage binding (lavapipe: 128 MiB) are processed in
// z-slabs whose bindings carry ω slices of halo; a window of 2ω + 1 slices must fit in one binding.
#pragma once
#include <hewmesh/gpu/context.h>
#include <hewmesh/segment/segment.h>

namespace hewmesh::gpu {

struct SegmentGpuOptions {
  uint64_t max_binding_bytes = 0;  // 0: Context::max_binding_bytes(); smaller forces z-slab tiling (tests)
};

// image, mask and params as segment::segment_volume; ctx: the device to run on. The report's device is the
// device's name and kernel_seconds its time per kernel (from timestamp queries; empty without them).
// Throws what segment_volume throws, plus Error(Unsupported) for 2^32 voxels or more or a slice that does
// not fit a storage binding, and Error(Device) for device failures.
segment::SegmentResult segment_volume_gpu(Context& ctx, const Volume& image, const LabelVolume* mask,
                                          const segment::SegmentParams& params, const SegmentGpuOptions& options = {});
// The same, taking the image over as segment::segment_volume(Volume&&, …) does: its data is freed once the
// scaled intensities are made.
segment::SegmentResult segment_volume_gpu(Context& ctx, Volume&& image, const LabelVolume* mask,
                                          const segment::SegmentParams& params, const SegmentGpuOptions& options = {});

}  // namespace hewmesh::gpu
