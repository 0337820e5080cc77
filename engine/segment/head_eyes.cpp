#include <hewmesh/core/stopwatch.h>
#include <hewmesh/error.h>
#include <hewmesh/segment/head_components.h>
#include <hewmesh/segment/head_eyes.h>
#include <hewmesh/segment/head_tissues.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hewmesh::segment {

namespace {

struct Candidate {
  int32_t id = -1;
  double volume = 0, roundness = 0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // voxel coordinates
};

// The components of `o` that are away from the border, eye-sized and round, roundest first.
std::vector<Candidate> eye_candidates(const Grid& g, const Mask& o, const Components& cs, const HeadEyeParams& p, int* count) {
  std::vector<float> inscribed(cs.size.size(), 0);
  std::vector<uint8_t> on_border(cs.size.size(), 0);
  std::vector<Eigen::Vector3d> sum(cs.size.size(), Eigen::Vector3d::Zero());
  Mask outside(o.size());
  for (std::size_t i = 0; i < o.size(); ++i) outside[i] = !o[i];
  const std::vector<float> d2 = squared_distance_to(g, outside);
  const auto& d = g.dims;
  for (int64_t z = 0; z < d[2]; ++z)
    for (int64_t y = 0; y < d[1]; ++y)
      for (int64_t x = 0; x < d[0]; ++x) {
        const auto i = static_cast<std::size_t>(g.index(x, y, z));
        const int32_t c = cs.id[i];
        if (c < 0) continue;
        inscribed[static_cast<std::size_t>(c)] = std::max(inscribed[static_cast<std::size_t>(c)], d2[i]);
        sum[static_cast<std::size_t>(c)] += Eigen::Vector3d(double(x), double(y), double(z));
        if (x == 0 || y == 0 || z == 0 || x + 1 == d[0] || y + 1 == d[1] || z + 1 == d[2]) on_border[static_cast<std::size_t>(c)] = 1;
      }
  std::vector<Candidate> out;
  *count = 0;
  for (std::size_t c = 0; c < cs.size.size(); ++c) {
    if (on_border[c]) continue;
    ++*count;
    const double v = static_cast<double>(cs.size[c]) * g.voxel_volume();
    const double radius = std::cbrt(3 * v / (4 * std::numbers::pi));
    const double roundness = std::sqrt(static_cast<double>(inscribed[c])) / radius;
    if (radius >= p.min_radius_mm && radius <= p.max_radius_mm && roundness >= p.min_roundness)
      out.push_back({static_cast<int32_t>(c), v, roundness, sum[c] / static_cast<double>(cs.size[c])});
  }
  return out;
}

// The roundest pair of candidates at an eye pair's distance with similar volumes; empty if none.
std::vector<Candidate> eye_pair(const Grid& g, const std::vector<Candidate>& c, const HeadEyeParams& p) {
  std::vector<Candidate> best;
  double score = -1;
  for (std::size_t a = 0; a < c.size(); ++a)
    for (std::size_t b = a + 1; b < c.size(); ++b) {
      const Eigen::Vector3d ca = c[a].centre, cb = c[b].centre;
      const double dist = (g.to_world(ca.x(), ca.y(), ca.z()) - g.to_world(cb.x(), cb.y(), cb.z())).norm();
      const double ratio = std::max(c[a].volume, c[b].volume) / std::min(c[a].volume, c[b].volume);
      if (dist < p.pair_min_mm || dist > p.pair_max_mm || ratio > p.max_volume_ratio) continue;
      if (c[a].roundness + c[b].roundness > score) {
        score = c[a].roundness + c[b].roundness;
        best = {c[a], c[b]};
      }
    }
  return best;
}

}  // namespace

int find_eyes(const Grid& g, const Mask& fluid, LabelVolume& labels, const HeadEyeParams& p, HeadEyeReport& r) {
  if (!(p.opening_mm > 0) || !(p.min_radius_mm > 0) || !(p.max_radius_mm >= p.min_radius_mm) ||
      !(p.min_roundness > 0 && p.min_roundness <= 1) || !(p.pair_min_mm >= 0 && p.pair_max_mm >= p.pair_min_mm) ||
      !(p.max_volume_ratio >= 1))
    fail(ErrorKind::InvalidInput, "head model: eye parameters out of range (opening > 0, 0 < min radius <= max radius, "
                                  "roundness in (0, 1], 0 <= pair min <= pair max, volume ratio >= 1)");
  const core::Stopwatch clock;
  const Mask o = open(g, fluid, p.opening_mm);
  const Components cs = label_components(g, o);
  const std::vector<Candidate> sized = eye_candidates(g, o, cs, p, &r.candidates);
  r.eye_sized = static_cast<int>(sized.size());
  const std::vector<Candidate> eyes = eye_pair(g, sized, p);
  for (const Candidate& e : eyes) {
    Mask ball(o.size());
    for (std::size_t i = 0; i < ball.size(); ++i) ball[i] = cs.id[i] == e.id;
    const Mask near = dilate(g, ball, p.opening_mm + 0.5);
    for (std::size_t i = 0; i < ball.size(); ++i) ball[i] = ball[i] || (near[i] && fluid[i]);
    ball = fill_holes(g, ball);
    int64_t n = 0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int64_t i = 0; i < static_cast<int64_t>(ball.size()); ++i) {
      uint16_t& l = labels.data[static_cast<std::size_t>(i)];
      if (!ball[static_cast<std::size_t>(i)] || (l != kHeadScalp && l != kHeadEyes)) continue;
      l = kHeadEyes;
      ++n;
      sum += g.to_world(double(i % g.dims[0]), double((i / g.dims[0]) % g.dims[1]), double(i / (g.dims[0] * g.dims[1])));
    }
    if (n == 0) continue;
    r.volume_ml.push_back(static_cast<double>(n) * g.voxel_volume() / 1000);
    r.roundness.push_back(e.roundness);
    const Eigen::Vector3d c = sum / static_cast<double>(n);
    r.centre_mm.push_back({c.x(), c.y(), c.z()});
  }
  r.seconds = clock.seconds();
  return static_cast<int>(r.volume_ml.size());
}

}  // namespace hewmesh::segment
