#include <hewmesh/mesh/downsample_labels.h>

#include <hewmesh/error.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>
#include <vector>

namespace hewmesh::mesh {
namespace {

// "Block `block` could take `label`": `short_by` votes fewer than its majority had, `support` of its six
// face neighbours have that label after the majority vote.
struct Revote {
  int64_t block;
  uint16_t label;
  int short_by, support;
};

// Re-votes mixed blocks so that each label's coarse volume approaches its source volume (see the header).
// Volume moves along chains of labels: when the label short of volume shares no mixed block with one
// that has too much (white matter and background), the label between them (grey matter) passes it on,
// so each step flips one block along each link of the shortest such chain.
int64_t keep_volumes(LabelVolume& out, std::vector<Revote> cands, const std::vector<int64_t>& source, int64_t cube) {
  const auto& d = out.grid.dims;
  const std::array<int64_t, 3> stride{1, d[0], d[0] * d[1]};
  for (auto& c : cands) {
    const int64_t x = c.block % d[0], y = (c.block / d[0]) % d[1], z = c.block / (d[0] * d[1]);
    const std::array<int64_t, 3> q{x, y, z};
    for (int a = 0; a < 3; ++a) {
      const auto sa = static_cast<std::size_t>(a);
      if (q[sa] > 0) c.support += out.data[static_cast<std::size_t>(c.block - stride[sa])] == c.label;
      if (q[sa] + 1 < d[sa]) c.support += out.data[static_cast<std::size_t>(c.block + stride[sa])] == c.label;
    }
  }
  std::stable_sort(cands.begin(), cands.end(), [](const Revote& a, const Revote& b) {
    return a.short_by < b.short_by || (a.short_by == b.short_by && a.support > b.support);
  });
  // The candidate blocks of each link "label a gives a block to label b", best first.
  struct Link {
    uint16_t from, to;
    std::vector<int64_t> blocks;
    std::size_t next = 0;
  };
  std::vector<Link> links;
  std::map<std::pair<uint16_t, uint16_t>, std::size_t> link_of;
  for (const auto& c : cands) {
    const uint16_t from = out.data[static_cast<std::size_t>(c.block)];
    auto [it, fresh] = link_of.try_emplace({from, c.label}, links.size());
    if (fresh) links.push_back({from, c.label, {}});
    links[it->second].blocks.push_back(c.block);
  }
  std::vector<int64_t> excess(source.size(), 0);  // coarse minus source volume, in source voxels
  for (uint16_t l : out.data) excess[l] += cube;
  for (std::size_t l = 0; l < source.size(); ++l) excess[l] -= source[l];
  std::vector<uint8_t> changed(out.data.size(), 0);
  auto available = [&](Link& k) {
    while (k.next < k.blocks.size() && (changed[static_cast<std::size_t>(k.blocks[k.next])] ||
                                        out.data[static_cast<std::size_t>(k.blocks[k.next])] != k.from))
      ++k.next;
    return k.next < k.blocks.size();
  };
  std::vector<uint8_t> stuck(source.size(), 0);  // short labels no chain reaches
  int64_t n = 0;
  for (;;) {
    // The label furthest short of its volume (a flip must gain it more than half a block).
    std::size_t want = source.size();
    for (std::size_t l = 0; l < source.size(); ++l)
      if (!stuck[l] && 2 * -excess[l] > cube && (want == source.size() || excess[l] < excess[want])) want = l;
    if (want == source.size()) break;
    // Breadth-first back along links to the nearest label with more than half a block too much.
    std::vector<int> via(source.size(), -1);  // link into each reached label
    std::vector<std::size_t> front{want}, next;
    std::vector<uint8_t> seen(source.size(), 0);
    seen[want] = 1;
    std::size_t giver = source.size();
    while (!front.empty() && giver == source.size()) {
      next.clear();
      for (std::size_t l : front)
        for (std::size_t i = 0; i < links.size() && giver == source.size(); ++i) {
          Link& k = links[i];
          if (k.to != l || seen[k.from] || !available(k)) continue;
          seen[k.from] = 1;
          via[k.from] = static_cast<int>(i);
          if (2 * excess[k.from] > cube) giver = k.from;
          next.push_back(k.from);
        }
      std::swap(front, next);
    }
    if (giver == source.size()) {
      stuck[want] = 1;
      continue;
    }
    for (std::size_t l = giver; l != want;) {
      Link& k = links[static_cast<std::size_t>(via[l])];
      const auto b = static_cast<std::size_t>(k.blocks[k.next++]);
      out.data[b] = k.to;
      changed[b] = 1;
      ++n;
      l = k.to;
    }
    excess[giver] -= cube;
    excess[want] += cube;
  }
  return n;
}

}  // namespace

LabelVolume downsample_labels(const LabelVolume& labels, const std::array<int, 3>& steps, bool keep, DownsampleLabelsReport* report) {
  for (int st : steps)
    if (st < 1 || st > 16) fail(ErrorKind::InvalidInput, "mesh step must be in 1..16, got " + std::to_string(st));
  if (report) *report = {};
  if (steps[0] == 1 && steps[1] == 1 && steps[2] == 1) return labels;
  const auto& d = labels.grid.dims;
  const std::array<int64_t, 3> st{steps[0], steps[1], steps[2]};
  Grid g;
  for (int a = 0; a < 3; ++a) {
    auto sa = static_cast<std::size_t>(a);
    g.dims[sa] = (d[sa] + st[sa] - 1) / st[sa];
    g.spacing[sa] = labels.grid.spacing[sa] * static_cast<double>(st[sa]);
  }
  // Voxel index i of the coarse grid sits at fine index step·i + (step − 1)/2 (per axis).
  Eigen::Matrix4d scale = Eigen::Matrix4d::Identity();
  for (int a = 0; a < 3; ++a) {
    scale(a, a) = static_cast<double>(st[static_cast<std::size_t>(a)]);
    scale(a, 3) = 0.5 * static_cast<double>(st[static_cast<std::size_t>(a)] - 1);
  }
  g.voxel_to_world = labels.grid.voxel_to_world * scale;
  g.sform_code = labels.grid.sform_code;
  g.qform_code = labels.grid.qform_code;
  LabelVolume out(g);
  uint16_t max_label = 0;
  for (uint16_t l : labels.data) max_label = std::max(max_label, l);
  std::vector<int> votes(static_cast<std::size_t>(max_label) + 1, 0);
  std::vector<int64_t> source(votes.size(), 0);
  std::vector<uint16_t> seen;
  std::vector<Revote> cands;
  const int64_t cube = st[0] * st[1] * st[2];
  for (int64_t z = 0; z < g.dims[2]; ++z)
    for (int64_t y = 0; y < g.dims[1]; ++y)
      for (int64_t x = 0; x < g.dims[0]; ++x) {
        seen.clear();
        for (int64_t k = z * st[2]; k < std::min(d[2], (z + 1) * st[2]); ++k)
          for (int64_t j = y * st[1]; j < std::min(d[1], (y + 1) * st[1]); ++j)
            for (int64_t i = x * st[0]; i < std::min(d[0], (x + 1) * st[0]); ++i) {
              uint16_t l = labels.at(i, j, k);
              if (votes[l]++ == 0) seen.push_back(l);
            }
        uint16_t best = seen[0];
        for (uint16_t l : seen)
          if (votes[l] > votes[best] || (votes[l] == votes[best] && l < best)) best = l;
        const int64_t b = g.index(x, y, z);
        // A partial block at the far border is a whole coarse voxel: its majority label gets the rest,
        // so that the re-vote does not chase volume that only the border added.
        source[best] += cube - (std::min(d[0], (x + 1) * st[0]) - x * st[0]) * (std::min(d[1], (y + 1) * st[1]) - y * st[1]) *
                                   (std::min(d[2], (z + 1) * st[2]) - z * st[2]);
        for (uint16_t l : seen) {
          if (l != best && keep) cands.push_back({b, l, votes[best] - votes[l], 0});
          source[l] += votes[l];
          votes[l] = 0;
        }
        out.data[static_cast<std::size_t>(b)] = best;
      }
  const int64_t n = keep ? keep_volumes(out, std::move(cands), source, cube) : 0;
  if (report) report->revoted_blocks = n;
  return out;
}

LabelVolume downsample_labels(const LabelVolume& labels, int step, bool keep, DownsampleLabelsReport* report) {
  return downsample_labels(labels, std::array<int, 3>{step, step, step}, keep, report);
}

std::array<int, 3> isotropic_steps(const Grid& grid, int step) {
  const double finest = std::min({grid.spacing[0], grid.spacing[1], grid.spacing[2]});
  std::array<int, 3> out{};
  for (int a = 0; a < 3; ++a) {
    const double r = step * finest / grid.spacing[static_cast<std::size_t>(a)];
    out[static_cast<std::size_t>(a)] = std::clamp(static_cast<int>(std::lround(r)), 1, 16);
  }
  return out;
}

}  // namespace hewmesh::mesh
