#include <hewmesh/core/stopwatch.h>
#include <hewmesh/segment/head_tissues.h>
#include <hewmesh/segment/head_topology.h>

#include <cstdlib>

#include "../core/parallel.h"

namespace hewmesh::segment {

namespace {

bool in_icv(uint16_t l) { return l == kHeadCsf || l == kHeadGm || l == kHeadWm; }
bool is_brain(uint16_t l) { return l == kHeadGm || l == kHeadWm; }

// The labels after one pass: voxel i with change(l_i) true and some neighbour j with trigger(l_j)
// becomes `to`. Decided on the input labels throughout (a simultaneous update). Returns the count.
template <class Change, class Trigger>
int64_t pass(LabelVolume& labels, bool full, Change&& change, Trigger&& trigger, uint16_t to) {
  const LabelVolume in = labels;
  const auto& d = in.grid.dims;
  const int r = 1;
  std::vector<int64_t> changed(static_cast<std::size_t>(d[2]), 0);
  tbb::parallel_for(int64_t{0}, d[2], [&](int64_t z) {
    int64_t n = 0;
    for (int64_t y = 0; y < d[1]; ++y)
      for (int64_t x = 0; x < d[0]; ++x) {
        if (!change(in.at(x, y, z))) continue;
        bool hit = false;
        for (int dz = -r; dz <= r && !hit; ++dz)
          for (int dy = -r; dy <= r && !hit; ++dy)
            for (int dx = -r; dx <= r && !hit; ++dx) {
              if (!full && std::abs(dx) + std::abs(dy) + std::abs(dz) != 1) continue;
              if (!in.grid.contains(x + dx, y + dy, z + dz)) continue;
              hit = trigger(in.at(x + dx, y + dy, z + dz));
            }
        if (hit) {
          labels.at(x, y, z) = to;
          ++n;
        }
      }
    changed[static_cast<std::size_t>(z)] = n;
  });
  int64_t total = 0;
  for (int64_t n : changed) total += n;
  return total;
}

int64_t border_icv(const LabelVolume& labels) {
  const auto& d = labels.grid.dims;
  int64_t n = 0;
  for (int64_t z = 0; z < d[2]; ++z)
    for (int64_t y = 0; y < d[1]; ++y)
      for (int64_t x = 0; x < d[0]; ++x) {
        const bool border = x == 0 || y == 0 || z == 0 || x + 1 == d[0] || y + 1 == d[1] || z + 1 == d[2];
        if (border && in_icv(labels.at(x, y, z))) ++n;
      }
  return n;
}

// CSF, GM and WM voxels on the grid's border become skull; returns the count.
int64_t cap_border_icv(LabelVolume& labels) {
  const auto& d = labels.grid.dims;
  int64_t n = 0;
  for (int64_t z = 0; z < d[2]; ++z)
    for (int64_t y = 0; y < d[1]; ++y)
      for (int64_t x = 0; x < d[0]; ++x) {
        const bool border = x == 0 || y == 0 || z == 0 || x + 1 == d[0] || y + 1 == d[1] || z + 1 == d[2];
        uint16_t& l = labels.at(x, y, z);
        if (border && in_icv(l)) l = kHeadSkull, ++n;
      }
  return n;
}

}  // namespace

std::vector<core::MaterialContact> head_forbidden_face_contacts(const LabelVolume& labels, bool allow_openings) {
  const auto rules = head_forbidden_contacts(allow_openings);
  return core::forbidden_contacts(core::label_contacts(labels, core::ContactConnectivity::Face), rules);
}

HeadTopologyReport enforce_head_topology(LabelVolume& labels, const HeadTopologyParams& params) {
  const core::Stopwatch clock;
  HeadTopologyReport r;
  r.forbidden_before = head_forbidden_face_contacts(labels, params.allow_openings);
  const bool full = params.connectivity == core::ContactConnectivity::Full;
  if (!params.allow_openings) r.border_to_skull = cap_border_icv(labels);
  r.brain_to_csf = pass(labels, full, is_brain, [](uint16_t l) { return !in_icv(l); }, kHeadCsf);
  if (!params.allow_openings)
    r.closed_to_skull = pass(
        labels, full, [](uint16_t l) { return !in_icv(l) && l != kHeadSkull; }, [](uint16_t l) { return l == kHeadCsf; },
        kHeadSkull);
  r.forbidden_after = head_forbidden_face_contacts(labels, params.allow_openings);
  const auto closure = head_forbidden_face_contacts(labels, false);
  r.skull_closed = true;
  for (const auto& c : closure)
    if (c.a == kHeadCsf || c.b == kHeadCsf || is_brain(static_cast<uint16_t>(c.a)) || is_brain(static_cast<uint16_t>(c.b)))
      if (c.a != kHeadSkull && c.b != kHeadSkull) r.skull_closed = false;
  r.icv_border_voxels = border_icv(labels);
  r.seconds = clock.seconds();
  return r;
}

}  // namespace hewmesh::segment
