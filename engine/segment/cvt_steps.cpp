#include <hewmesh/core/stopwatch.h>
#include <hewmesh/segment/cvt_assign.h>
#include <hewmesh/segment/cvt_steps.h>
#include <hewmesh/segment/ring_counts.h>

#include <memory>
#include <vector>

namespace hewmesh::segment {

namespace {

// The CPU steps' state: the current partition, the next one being swept (only when the sweep cannot run
// in place: k-means, or more classes than a mark holds), the ring counts of the current one and the
// intensities the steps work on.
struct CpuCvt {
  const CvtInput& in;
  SegmentMethod method;
  bool interior;
  int threads;
  std::span<const float> table;
  IntensityView g;
  std::unique_ptr<RingCounts> counts;  // null for k-means
  std::vector<uint8_t> labels, next;
  double seconds_counts = 0;

  CpuCvt(const CvtInput& input, const SegmentParams& p, std::span<const float> edge_table, int thread_count)
      : in(input), method(p.method), interior(interior_centroids(p)), threads(thread_count), table(edge_table),
        g(input.f), labels(input.f.size(), 0) {
    if (p.method != SegmentMethod::KMeans)
      counts = std::make_unique<RingCounts>(in.grid, in.inside, p.classes, p.omega, threads);
    if (!in_place(p.classes)) next.assign(input.f.size(), 0);
  }

  bool in_place(std::size_t classes) const { return counts && classes <= kMarkedClasses; }

  void assign_initial(std::span<const float> c) {
    if (in_place(c.size())) {
      cvt_assign_marked(in, g, nullptr, table, c, labels, threads);
      clear_label_marks(labels, threads);
    } else {
      cvt_assign(in, g, nullptr, table, c, labels, next, threads);
      labels.swap(next);
    }
    if (!counts) return;
    const core::Stopwatch t;
    counts->recount(labels);
    seconds_counts += t.seconds();
  }

  int64_t reassign(std::span<const float> c, std::span<const float> offsets) {
    if (in_place(c.size())) {
      const int64_t n_marked = cvt_assign_marked(in, g, counts.get(), table, c, labels, threads, offsets);
      const core::Stopwatch t;
      counts->apply_marked_changes(labels);
      seconds_counts += t.seconds();
      return n_marked;
    }
    const int64_t n_changed = cvt_assign(in, g, counts.get(), table, c, labels, next, threads, offsets);
    if (counts) {
      const core::Stopwatch t;
      counts->apply_changes(labels, next);
      seconds_counts += t.seconds();
    }
    labels.swap(next);
    return n_changed;
  }

  void release() {
    counts.reset();
    std::vector<uint8_t>().swap(labels);  // not `labels = {}`, which keeps the capacity
    std::vector<uint8_t>().swap(next);
  }

  CvtSums sums(std::span<const float> c) const {
    return cvt_update(method, in, g, counts.get(), table, c, labels, threads, interior);
  }
};

}  // namespace

CvtSteps cpu_cvt_steps(const CvtInput& in, const SegmentParams& p, std::span<const float> edge_table, int threads) {
  auto s = std::make_shared<CpuCvt>(in, p, edge_table, threads);
  CvtSteps steps;
  steps.assign_initial = [s](std::span<const float> c) { s->assign_initial(c); };
  steps.reassign = [s](std::span<const float> c, std::span<const float> offsets) { return s->reassign(c, offsets); };
  steps.sums = [s](std::span<const float> c) { return s->sums(c); };
  steps.set_intensities = [s](IntensityView g) { s->g = g; };
  steps.labels = [s] { return std::span<const uint8_t>(s->labels); };
  steps.release = [s] { s->release(); };
  steps.report = [s](SegmentReport& r) {
    r.seconds_counts = s->seconds_counts;
    r.device = "cpu-reference";
  };
  return steps;
}

}  // namespace hewmesh::segment
