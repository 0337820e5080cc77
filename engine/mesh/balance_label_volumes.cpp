#include <hewmesh/mesh/balance_label_volumes.h>

#include <hewmesh/core/stopwatch.h>
#include <hewmesh/error.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <queue>

namespace hewmesh::mesh {
namespace {

// "Coarse voxel `cell` could go from its label to link's `to`": ordered best first by (score, support,
// lowest cell).
struct Candidate {
  int64_t score;  // fine votes for `to` less those for the voxel's label (at push time: votes never change)
  int support;    // face neighbours labelled `to` when pushed
  int64_t cell;
  bool operator<(const Candidate& o) const {  // priority_queue: the greatest is on top
    if (score != o.score) return score < o.score;
    if (support != o.support) return support < o.support;
    return cell > o.cell;
  }
};

// "Coarse voxel `cell` could go to link's `to` by a push": fewest blockers first (each adds a cell to the
// pushed layer), then as Candidate.
struct PushCandidate {
  int blockers;
  Candidate c;
  bool operator<(const PushCandidate& o) const {  // the greatest is on top
    if (blockers != o.blockers) return blockers > o.blockers;
    return c < o.c;
  }
};

class Balancer {
 public:
  Balancer(LabelVolume& coarse, const LabelVolume& fine, const std::array<int, 3>& steps, const BalanceLabelVolumesParams& p)
      : c_(coarse), p_(p) {
    const auto& d = c_.grid.dims;
    stride_ = {1, d[0], d[0] * d[1]};
    uint16_t top = 0;
    for (uint16_t l : fine.data) top = std::max(top, l);
    for (uint16_t l : c_.data) top = std::max(top, l);
    if (p.outside) top = std::max(top, *p.outside);
    n_ = static_cast<std::size_t>(top) + 1;
    // The rules over the labels present only (compact indices), so a label volume with values up to
    // 65535 does not make a 65536² table.
    slot_.assign(n_, -1);
    const auto add = [&](uint16_t l) {
      if (slot_[l] < 0) slot_[l] = static_cast<int32_t>(present_.size()), present_.push_back(l);
    };
    for (uint16_t l : fine.data) add(l);
    for (uint16_t l : c_.data) add(l);
    if (p.outside) add(*p.outside);
    std::sort(present_.begin(), present_.end());
    for (std::size_t i = 0; i < present_.size(); ++i) slot_[present_[i]] = static_cast<int32_t>(i);
    const std::size_t k = present_.size();
    forbidden_.assign(k * k, 0);
    for (const auto& f : p.forbidden)
      if (f.a < n_ && f.b < n_ && slot_[f.a] >= 0 && slot_[f.b] >= 0)
        forbidden_[static_cast<std::size_t>(slot_[f.a]) * k + static_cast<std::size_t>(slot_[f.b])] =
            forbidden_[static_cast<std::size_t>(slot_[f.b]) * k + static_cast<std::size_t>(slot_[f.a])] = 1;
    count_votes(fine, steps);
    neighbours();
  }

  std::vector<int64_t> excess;  // coarse minus source volume per label, in source voxels
  std::vector<int64_t> source;  // source volume per label, in source voxels
  int64_t cube = 1;
  int64_t flips = 0, unsupported = 0;

  std::size_t labels() const { return n_; }

  // Fine voxels whose coarse voxel has their label, over all fine voxels.
  double agreement() const {
    int64_t same = 0, all = 0;
    for (std::size_t c = 0; c < c_.data.size(); ++c)
      for (auto i = vote_begin_[c]; i < vote_begin_[c + 1]; ++i) {
        const auto& [l, n] = votes_[static_cast<std::size_t>(i)];
        all += n;
        if (l == c_.data[c]) same += n;
      }
    return all ? static_cast<double>(same) / static_cast<double>(all) : 1.0;
  }

  void seed() {
    for (int64_t x = 0; x < static_cast<int64_t>(c_.data.size()); ++x) push_from(x);
  }

  // Moves volume until no label is short by more than half a coarse voxel that a valid chain or a push
  // (push() below) reaches.
  std::vector<uint16_t> run() {
    std::vector<uint8_t> stuck(n_, 0);
    const int64_t cap = 4 * static_cast<int64_t>(c_.data.size()) + 16;
    for (int64_t guard = 0; guard < cap; ++guard) {
      std::size_t want = n_;
      for (uint16_t l : present_)
        if (!stuck[l] && 2 * -excess[l] > cube && (want == n_ || excess[l] < excess[want])) want = l;
      // No label short: the sink takes what the others have too much (its own volume does not count).
      if (want == n_ && p_.sink && *p_.sink < n_ && !stuck[*p_.sink])
        for (uint16_t l : present_)
          if (l != *p_.sink && 2 * excess[l] > cube) want = *p_.sink;
      if (want == n_) break;
      std::vector<int> via;
      const std::size_t giver = find_chain(want, via);
      if (giver == n_) {
        if (want == p_.sink || !push(want)) stuck[want] = 1;
        continue;
      }
      // One flip per link, from the giver towards `want`; a link whose candidates a flip before it
      // invalidated ends the chain there (the volume moved so far stays where it is).
      for (std::size_t l = giver; l != want;) {
        const auto to = static_cast<std::size_t>(via[l]);
        if (!has_valid(l, to)) break;
        const int64_t x = queue(l, to).top().cell;
        queue(l, to).pop();
        flip(x, static_cast<uint16_t>(to));
        l = to;
      }
    }
    std::vector<uint16_t> out;
    for (uint16_t l : present_)
      if (2 * -excess[l] > cube && !(p_.sink && l == *p_.sink)) out.push_back(l);
    return out;
  }

  int64_t pushes = 0;

 private:
  LabelVolume& c_;
  const BalanceLabelVolumesParams& p_;
  std::array<int64_t, 3> stride_{};
  std::size_t n_ = 0;                  // labels 0..n_−1 index excess and source
  std::vector<uint16_t> present_;      // the labels of either grid (and outside), ascending
  std::vector<int32_t> slot_;          // label → index in present_ (−1: absent)
  std::vector<uint8_t> forbidden_;     // present_.size()² over slots
  std::vector<int64_t> vote_begin_;                       // CSR over coarse voxels
  std::vector<std::pair<uint16_t, int32_t>> votes_;       // (label, fine voxels) per coarse voxel
  std::vector<std::array<int64_t, 3>> offsets_;           // the rule's neighbourhood
  std::map<std::pair<std::size_t, std::size_t>, std::priority_queue<Candidate>> queues_;
  // Candidates that touch `to` enough but break a rule as `to` (push() tries them).
  std::map<std::pair<std::size_t, std::size_t>, std::priority_queue<PushCandidate>> blocked_;

  std::priority_queue<Candidate>& queue(std::size_t from, std::size_t to) { return queues_[{from, to}]; }

  void count_votes(const LabelVolume& fine, const std::array<int, 3>& steps) {
    const auto& d = fine.grid.dims;
    const auto& g = c_.grid.dims;
    for (int a = 0; a < 3; ++a) {
      const auto sa = static_cast<std::size_t>(a);
      if (steps[sa] < 1 || g[sa] != (d[sa] + steps[sa] - 1) / steps[sa])
        fail(ErrorKind::InvalidInput,
             fmt::format("balance_label_volumes: coarse grid {}x{}x{} is not the fine grid {}x{}x{} by steps {},{},{}",
                         g[0], g[1], g[2], d[0], d[1], d[2], steps[0], steps[1], steps[2]));
    }
    cube = int64_t{steps[0]} * steps[1] * steps[2];
    source.assign(n_, 0);
    excess.assign(n_, 0);
    vote_begin_.assign(c_.data.size() + 1, 0);
    std::vector<int32_t> v(n_, 0);
    std::vector<uint16_t> seen;
    for (int64_t z = 0; z < g[2]; ++z)
      for (int64_t y = 0; y < g[1]; ++y)
        for (int64_t x = 0; x < g[0]; ++x) {
          seen.clear();
          for (int64_t k = z * steps[2]; k < std::min(d[2], (z + 1) * steps[2]); ++k)
            for (int64_t j = y * steps[1]; j < std::min(d[1], (y + 1) * steps[1]); ++j)
              for (int64_t i = x * steps[0]; i < std::min(d[0], (x + 1) * steps[0]); ++i) {
                const uint16_t l = fine.at(i, j, k);
                if (v[l]++ == 0) seen.push_back(l);
              }
          std::sort(seen.begin(), seen.end());
          for (uint16_t l : seen) {
            votes_.push_back({l, v[l]});
            source[l] += v[l];
            v[l] = 0;
          }
          vote_begin_[static_cast<std::size_t>(c_.grid.index(x, y, z)) + 1] = static_cast<int64_t>(votes_.size());
        }
    for (uint16_t l : c_.data) excess[l] += cube;
    for (std::size_t l = 0; l < n_; ++l) excess[l] -= source[l];
  }

  void neighbours() {
    for (int64_t dz = -1; dz <= 1; ++dz)
      for (int64_t dy = -1; dy <= 1; ++dy)
        for (int64_t dx = -1; dx <= 1; ++dx) {
          const int64_t m = std::abs(dx) + std::abs(dy) + std::abs(dz);
          if (m == 0 || (p_.connectivity == core::ContactConnectivity::Face && m > 1)) continue;
          offsets_.push_back({dx, dy, dz});
        }
  }

  int32_t votes(int64_t cell, uint16_t l) const {
    for (auto i = vote_begin_[static_cast<std::size_t>(cell)]; i < vote_begin_[static_cast<std::size_t>(cell) + 1]; ++i)
      if (votes_[static_cast<std::size_t>(i)].first == l) return votes_[static_cast<std::size_t>(i)].second;
    return 0;
  }

  std::array<int64_t, 3> coords(int64_t cell) const {
    const auto& d = c_.grid.dims;
    return {cell % d[0], (cell / d[0]) % d[1], cell / (d[0] * d[1])};
  }

  // Face neighbours labelled l.
  int support(int64_t cell, uint16_t l) const {
    const auto q = coords(cell);
    int n = 0;
    for (int a = 0; a < 3; ++a) {
      const auto sa = static_cast<std::size_t>(a);
      if (q[sa] > 0) n += c_.data[static_cast<std::size_t>(cell - stride_[sa])] == l;
      if (q[sa] + 1 < c_.grid.dims[sa]) n += c_.data[static_cast<std::size_t>(cell + stride_[sa])] == l;
    }
    return n;
  }

  // Whether `cell`, relabelled l, keeps every rule.
  bool allowed(int64_t cell, uint16_t l) const {
    const auto q = coords(cell);
    for (const auto& o : offsets_) {
      const int64_t x = q[0] + o[0], y = q[1] + o[1], z = q[2] + o[2];
      uint16_t other;
      if (c_.grid.contains(x, y, z)) other = c_.data[static_cast<std::size_t>(c_.grid.index(x, y, z))];
      else if (p_.outside) other = *p_.outside;
      else continue;
      if (forbidden_[static_cast<std::size_t>(slot_[l]) * present_.size() + static_cast<std::size_t>(slot_[other])]) return false;
    }
    return true;
  }

  // A candidate grows `to` into a dent (two face neighbours or more are `to` already), never into a
  // one-cell spike, which dual contouring would turn into a sliver-prone bump of the interface.
  bool valid(int64_t cell, std::size_t from, std::size_t to) const {
    return c_.data[static_cast<std::size_t>(cell)] == from && support(cell, static_cast<uint16_t>(to)) >= kMinSupport &&
           allowed(cell, static_cast<uint16_t>(to));
  }
  static constexpr int kMinSupport = 2;

  // Whether link from → to has a valid candidate on top (dropping the stale ones above it).
  bool has_valid(std::size_t from, std::size_t to) {
    auto it = queues_.find({from, to});
    if (it == queues_.end()) return false;
    auto& q = it->second;
    while (!q.empty() && !valid(q.top().cell, from, to)) q.pop();
    return !q.empty();
  }

  // Candidates of `cell` towards each label of its face neighbours.
  void push_from(int64_t cell, bool blocked_only = false) {
    const uint16_t a = c_.data[static_cast<std::size_t>(cell)];
    const auto q = coords(cell);
    uint16_t done[6];
    int nd = 0;
    for (int ax = 0; ax < 3; ++ax)
      for (int sgn = -1; sgn <= 1; sgn += 2) {
        const auto sa = static_cast<std::size_t>(ax);
        if ((sgn < 0 && q[sa] == 0) || (sgn > 0 && q[sa] + 1 >= c_.grid.dims[sa])) continue;
        const uint16_t b = c_.data[static_cast<std::size_t>(cell + sgn * stride_[sa])];
        if (b == a || std::find(done, done + nd, b) != done + nd) continue;
        done[nd++] = b;
        if (support(cell, b) < kMinSupport) continue;  // may become valid later: flip() pushes the neighbourhood again
        const Candidate cand{int64_t{votes(cell, b)} - votes(cell, a), support(cell, b), cell};
        if (allowed(cell, b)) {
          if (!blocked_only) queue(a, b).push(cand);
        } else if (blockers(cell, a, b, scratch_)) {
          blocked_[{a, b}].push({static_cast<int>(scratch_.size()), cand});
        }
      }
  }

  // Breadth-first back along links "from gives to" from `want` to the nearest label with more than half a
  // voxel too much (returned; n_ if none); a link counts only while it has a valid candidate. via[l]: the
  // label l gives to on the way.
  std::size_t find_chain(std::size_t want, std::vector<int>& via) {
    via.assign(n_, -1);
    std::vector<uint8_t> seen(n_, 0);
    std::vector<std::size_t> front{want}, next;
    seen[want] = 1;
    while (!front.empty()) {
      next.clear();
      for (std::size_t to : front)
        for (uint16_t from : present_) {
          if (seen[from] || !has_valid(from, to)) continue;
          seen[from] = 1;
          via[from] = static_cast<int>(to);
          if (2 * excess[from] > cube) return from;
          next.push_back(from);
        }
      std::swap(front, next);
    }
    return n_;
  }

  // The cells of c's rule neighbourhood that forbid it label `to` (false if the grid's outside does, or
  // one of them cannot take c's own label `from` itself under the rules, or is labelled `to`).
  bool blockers(int64_t cell, uint16_t from, uint16_t to, std::vector<int64_t>& out) const {
    out.clear();
    const auto q = coords(cell);
    const std::size_t k = present_.size();
    for (const auto& o : offsets_) {
      const int64_t x = q[0] + o[0], y = q[1] + o[1], z = q[2] + o[2];
      if (!c_.grid.contains(x, y, z)) {
        if (p_.outside && forbidden_[static_cast<std::size_t>(slot_[to]) * k + static_cast<std::size_t>(slot_[*p_.outside])]) return false;
        continue;
      }
      const int64_t n = c_.grid.index(x, y, z);
      const uint16_t other = c_.data[static_cast<std::size_t>(n)];
      if (!forbidden_[static_cast<std::size_t>(slot_[to]) * k + static_cast<std::size_t>(slot_[other])]) continue;
      if (other == to || (p_.sink && other == *p_.sink) || !allowed(n, from)) return false;
      out.push_back(n);
    }
    return !out.empty();
  }

  // A push, for `want` short with no chain to a giver: a cell c of a label `from` that touches `want`
  // (two face neighbours or more, as for a flip) may not become `want` only because of neighbours of a
  // third label k (a one-cell CSF shell between grey matter and skull: grey matter may not touch the
  // skull); those neighbours take c's label (the shell moves outwards by a cell) and c becomes `want`. It
  // is taken only if every blocker may take `from` under the rules, none is the sink, and each blocker
  // label has the volume to give or a chain to a giver (the skull gets its cells back from the scalp, the
  // scalp from the background), so pushes never move a shortfall somewhere it cannot be made up. Best
  // candidate first, as for flips; returns whether one was made.
  bool push(std::size_t want) {
    if (!pushing_) {  // from now on flips queue push candidates two cells away too; those made so far, again
      pushing_ = true;
      for (int64_t x = 0; x < static_cast<int64_t>(c_.data.size()); ++x) push_from(x, true);
    }
    std::vector<int64_t> b;
    std::vector<int> via;
    for (uint16_t from : present_) {
      auto it = blocked_.find({from, want});
      if (it == blocked_.end()) continue;
      auto& q = it->second;
      while (!q.empty()) {
        const PushCandidate top = q.top();
        const int64_t cell = top.c.cell;
        q.pop();
        if (c_.data[static_cast<std::size_t>(cell)] != from || support(cell, static_cast<uint16_t>(want)) < kMinSupport) continue;
        if (!blockers(cell, from, static_cast<uint16_t>(want), b)) continue;
        if (static_cast<int>(b.size()) != top.blockers) {  // its neighbourhood changed since: queued again as it is now
          q.push({static_cast<int>(b.size()), top.c});
          continue;
        }
        std::map<uint16_t, int64_t> taken;
        for (int64_t n : b) taken[c_.data[static_cast<std::size_t>(n)]] += cube;
        bool ok = true;
        for (const auto& [l, v] : taken)
          ok = ok && (2 * (excess[l] - v) > -cube || find_chain(l, via) != n_);
        if (!ok) continue;
        for (int64_t n : b) flip(n, from);
        flip(cell, static_cast<uint16_t>(want));
        ++pushes;
        return true;
      }
    }
    return false;
  }

  void flip(int64_t cell, uint16_t to) {
    const uint16_t from = c_.data[static_cast<std::size_t>(cell)];
    if (votes(cell, to) == 0) ++unsupported;
    c_.data[static_cast<std::size_t>(cell)] = to;
    excess[from] -= cube;
    excess[to] += cube;
    ++flips;
    // The flip changes which labels its neighbours touch and what they may become.
    const auto q = coords(cell);
    push_from(cell);
    for (int64_t dz = -1; dz <= 1; ++dz)
      for (int64_t dy = -1; dy <= 1; ++dy)
        for (int64_t dx = -1; dx <= 1; ++dx)
          if ((dx || dy || dz) && c_.grid.contains(q[0] + dx, q[1] + dy, q[2] + dz))
            push_from(c_.grid.index(q[0] + dx, q[1] + dy, q[2] + dz));
    // A push's blockers are c's neighbours and must keep the rules with c's label: it depends on the
    // cells two away (only when some push was tried: the plain balance is unchanged by pushes).
    if (!pushing_) return;
    for (int64_t dz = -2; dz <= 2; ++dz)
      for (int64_t dy = -2; dy <= 2; ++dy)
        for (int64_t dx = -2; dx <= 2; ++dx)
          if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) == 2 && c_.grid.contains(q[0] + dx, q[1] + dy, q[2] + dz))
            push_from(c_.grid.index(q[0] + dx, q[1] + dy, q[2] + dz), true);
  }
  bool pushing_ = false;
  std::vector<int64_t> scratch_;
};

}  // namespace

BalanceLabelVolumesReport balance_label_volumes(LabelVolume& coarse, const LabelVolume& fine, const std::array<int, 3>& steps,
                                                const BalanceLabelVolumesParams& params) {
  const core::Stopwatch clock;
  BalanceLabelVolumesReport r;
  Balancer b(coarse, fine, steps, params);
  const std::vector<int64_t> before = b.excess;
  r.agreement_before = b.agreement();
  b.seed();
  r.short_labels = b.run();
  r.flips = b.flips;
  r.pushes = b.pushes;
  r.unsupported = b.unsupported;
  r.agreement_after = b.agreement();
  const double voxel = fine.grid.spacing[0] * fine.grid.spacing[1] * fine.grid.spacing[2];
  for (std::size_t l = 0; l < b.labels(); ++l) {
    if (b.source[l] == 0 && before[l] == 0) continue;
    BalancedLabel e;
    e.label = static_cast<uint16_t>(l);
    e.source_volume = static_cast<double>(b.source[l]) * voxel;
    e.before = static_cast<double>(b.source[l] + before[l]) * voxel;
    e.after = static_cast<double>(b.source[l] + b.excess[l]) * voxel;
    if (l > 0 && b.source[l] > 0) {
      r.worst_before_percent = std::max(r.worst_before_percent, 100 * std::abs(e.before - e.source_volume) / e.source_volume);
      r.worst_after_percent = std::max(r.worst_after_percent, 100 * std::abs(e.after - e.source_volume) / e.source_volume);
    }
    r.labels.push_back(e);
  }
  r.seconds = clock.seconds();
  return r;
}

}  // namespace hewmesh::mesh
