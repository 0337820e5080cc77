#include <hewmesh/error.h>
#include <hewmesh/segment/cvt_loop.h>
#include <hewmesh/segment/cvt_steps.h>
#include <hewmesh/segment/segment.h>

#include <algorithm>
#include <cmath>

namespace hewmesh::segment {

const char* to_string(SegmentMethod m) noexcept {
  switch (m) {
    case SegmentMethod::KMeans: return "kmeans";
    case SegmentMethod::EWCVT: return "ewcvt";
    case SegmentMethod::HEWCVT: return "hewcvt";
  }
  return "?";
}

SegmentMethod parse_segment_method(const std::string& s) {
  if (s == "kmeans") return SegmentMethod::KMeans;
  if (s == "ewcvt") return SegmentMethod::EWCVT;
  if (s == "hewcvt") return SegmentMethod::HEWCVT;
  fail(ErrorKind::InvalidInput, "unknown segmentation method '" + s + "' (expected hewcvt, ewcvt or kmeans)");
}

const char* to_string(SegmentInit i) noexcept {
  switch (i) {
    case SegmentInit::Histogram: return "histogram";
    case SegmentInit::Quantile: return "quantile";
    case SegmentInit::Random: return "random";
  }
  return "?";
}

SegmentInit parse_segment_init(const std::string& s) {
  if (s == "histogram") return SegmentInit::Histogram;
  if (s == "quantile") return SegmentInit::Quantile;
  if (s == "random") return SegmentInit::Random;
  fail(ErrorKind::InvalidInput, "unknown initialisation '" + s + "' (expected histogram, quantile or random)");
}

double default_lambda(SegmentMethod m) {
  switch (m) {
    case SegmentMethod::KMeans: return 0.0;
    case SegmentMethod::EWCVT: return 0.01;
    case SegmentMethod::HEWCVT: return 0.015;
  }
  return 0.0;
}

int64_t default_min_segment(const Grid& g) {
  const double v = g.voxel_volume() > 0 ? g.voxel_volume() : 1.0;
  return std::max<int64_t>(4, static_cast<int64_t>(std::ceil(10.0 / v)));
}

SegmentResult segment_volume(const Volume& image, const LabelVolume* mask, const SegmentParams& p) {
  CvtStart start = start_segmentation(image, mask, p);
  return run_segmentation(start, p, cpu_cvt_steps(start.input, p, start.edge_table, start.threads));
}

SegmentResult segment_volume(Volume&& image, const LabelVolume* mask, const SegmentParams& p) {
  CvtStart start = start_segmentation(image, mask, p);
  image = Volume();  // start.input holds what the segmentation reads
  return run_segmentation(start, p, cpu_cvt_steps(start.input, p, start.edge_table, start.threads));
}

}  // namespace hewmesh::segment
