#include <hewmesh/error.h>
#include <hewmesh/segment/merge_segments_blocks.h>

#include <algorithm>
#include <limits>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "../core/parallel.h"

namespace hewmesh::segment {

namespace {

using Index3 = std::array<int64_t, 3>;
constexpr int64_t kLabels = 256;  // a face key is record · 256 + label

// The tiling: blocks numbered x fastest, so that increasing numbers visit z, then y, then x, and each block's
// −x, −y, −z neighbours come before it.
struct Tiling {
  Index3 dims, block, count;
  explicit Tiling(const LabelBlocks& v) : dims(v.dims), block(v.block) {
    for (int a = 0; a < 3; ++a) count[a] = (dims[a] + block[a] - 1) / block[a];
  }
  int64_t blocks() const { return count[0] * count[1] * count[2]; }
  Index3 coords(int64_t b) const { return {b % count[0], (b / count[0]) % count[1], b / (count[0] * count[1])}; }
  int64_t number(const Index3& c) const { return c[0] + count[0] * (c[1] + count[1] * c[2]); }
  Index3 begin(const Index3& c) const { return {c[0] * block[0], c[1] * block[1], c[2] * block[2]}; }
  Index3 end(const Index3& c) const {
    Index3 e;
    for (int a = 0; a < 3; ++a) e[a] = std::min((c[a] + 1) * block[a], dims[a]);
    return e;
  }
};

// One block's labels and its 6-connected components of equal labels, numbered in scan order of their
// first voxel (the block's scan order is the volume's restricted to the block). A component is on the
// boundary when it has a voxel on a face the block shares with another block; those are ranked in
// component order, so that both sweeps of a pass give a component the same global record.
struct BlockComponents {
  Index3 coords{}, begin{}, size{};
  bool low[3]{}, high[3]{};       // whether the block has a −a / +a neighbour
  std::vector<uint8_t> labels;    // x fastest
  std::vector<int32_t> comp;      // per voxel
  std::vector<int32_t> order;     // the voxels grouped by component, each group in scan order
  std::vector<int32_t> start;     // components + 1 offsets into order
  std::vector<uint8_t> label;     // per component
  std::vector<int32_t> rank;      // per component: its index among the boundary components, −1 inside
  int32_t boundary = 0;           // boundary components
  int32_t components() const { return static_cast<int32_t>(label.size()); }
  int64_t size_of(int32_t c) const { return start[std::size_t(c) + 1] - start[std::size_t(c)]; }
  // The volume's linear index of the component's first voxel.
  int64_t first_voxel(int32_t c, const Index3& dims) const {
    const int64_t i = order[std::size_t(start[std::size_t(c)])];
    const int64_t x = i % size[0], y = (i / size[0]) % size[1], z = i / (size[0] * size[1]);
    return (begin[0] + x) + dims[0] * ((begin[1] + y) + dims[1] * (begin[2] + z));
  }
};

// Two-pass union-find labelling, as in merge_small_segments: provisional ids from the earlier face
// neighbours (−x, −y, −z), unions keep the smaller root, roots numbered in increasing order, so that the
// components come in scan order of their first voxel.
void label_components(BlockComponents& bc) {
  const int64_t sx = bc.size[0], sy = bc.size[1], n = sx * sy * bc.size[2];
  const int64_t step[3] = {1, sx, sx * sy};
  bc.comp.assign(std::size_t(n), -1);
  std::vector<int32_t> parent;
  auto find = [&](int32_t a) {
    while (parent[std::size_t(a)] != a) {
      parent[std::size_t(a)] = parent[std::size_t(parent[std::size_t(a)])];  // path halving
      a = parent[std::size_t(a)];
    }
    return a;
  };
  int64_t x = 0, y = 0, z = 0;
  for (int64_t i = 0; i < n; ++i) {
    const uint8_t l = bc.labels[std::size_t(i)];
    const bool has[3] = {x > 0, y > 0, z > 0};
    int32_t id = -1;
    for (int a = 0; a < 3; ++a) {
      if (!has[a] || bc.labels[std::size_t(i - step[a])] != l) continue;
      const int32_t r = find(bc.comp[std::size_t(i - step[a])]);
      if (id < 0) {
        id = r;
      } else if (r != id) {
        const int32_t lo = std::min(r, id), hi = std::max(r, id);
        parent[std::size_t(hi)] = lo;
        id = lo;
      }
    }
    if (id < 0) {
      id = static_cast<int32_t>(parent.size());
      parent.push_back(id);
    }
    bc.comp[std::size_t(i)] = id;
    if (++x == sx) {
      x = 0;
      if (++y == sy) {
        y = 0;
        ++z;
      }
    }
  }
  std::vector<int32_t> final_id(parent.size());
  int32_t components = 0;
  for (std::size_t p = 0; p < parent.size(); ++p) {
    const int32_t r = find(static_cast<int32_t>(p));
    final_id[p] = r == static_cast<int32_t>(p) ? components++ : final_id[std::size_t(r)];
  }
  bc.label.assign(std::size_t(components), 0);
  bc.start.assign(std::size_t(components) + 1, 0);
  for (int64_t i = 0; i < n; ++i) {
    const int32_t c = final_id[std::size_t(bc.comp[std::size_t(i)])];
    bc.comp[std::size_t(i)] = c;
    bc.label[std::size_t(c)] = bc.labels[std::size_t(i)];
    ++bc.start[std::size_t(c) + 1];
  }
}

// Groups the voxels by component (a counting sort, stable) and ranks the boundary components.
void group_components(BlockComponents& bc) {
  const int32_t nc = bc.components();
  for (int32_t c = 0; c < nc; ++c) bc.start[std::size_t(c) + 1] += bc.start[std::size_t(c)];
  const int64_t n = bc.size[0] * bc.size[1] * bc.size[2];
  bc.order.resize(std::size_t(n));
  std::vector<int32_t> fill(bc.start.begin(), bc.start.end() - 1);
  std::vector<uint8_t> on_face(std::size_t(nc), 0);
  int64_t x = 0, y = 0, z = 0;
  for (int64_t i = 0; i < n; ++i) {
    const int32_t c = bc.comp[std::size_t(i)];
    bc.order[std::size_t(fill[std::size_t(c)]++)] = static_cast<int32_t>(i);
    const int64_t p[3] = {x, y, z};
    for (int a = 0; a < 3; ++a)
      if ((bc.low[a] && p[a] == 0) || (bc.high[a] && p[a] + 1 == bc.size[a])) on_face[std::size_t(c)] = 1;
    if (++x == bc.size[0]) {
      x = 0;
      if (++y == bc.size[1]) {
        y = 0;
        ++z;
      }
    }
  }
  bc.rank.assign(std::size_t(nc), -1);
  bc.boundary = 0;
  for (int32_t c = 0; c < nc; ++c)
    if (on_face[std::size_t(c)]) bc.rank[std::size_t(c)] = bc.boundary++;
}

// Reads block b and labels its components. Called on the calling thread for the read, then labelled in
// parallel by prepare().
BlockComponents read_block(const LabelBlocks& v, const Tiling& t, int64_t b, int classes) {
  BlockComponents bc;
  bc.coords = t.coords(b);
  bc.begin = t.begin(bc.coords);
  const Index3 end = t.end(bc.coords);
  for (int a = 0; a < 3; ++a) {
    bc.size[a] = end[a] - bc.begin[a];
    bc.low[a] = bc.coords[a] > 0;
    bc.high[a] = bc.coords[a] + 1 < t.count[a];
  }
  bc.labels.assign(std::size_t(bc.size[0] * bc.size[1] * bc.size[2]), 0);
  v.read(bc.begin, end, std::span<uint8_t>(bc.labels));
  const uint8_t top = *std::max_element(bc.labels.begin(), bc.labels.end());
  if (top >= classes)
    fail(ErrorKind::InvalidInput, "merge_small_segments_blocks: label " + std::to_string(top) + " in block at (" +
                                      std::to_string(bc.begin[0]) + ", " + std::to_string(bc.begin[1]) + ", " +
                                      std::to_string(bc.begin[2]) + ") is not below classes = " +
                                      std::to_string(classes));
  return bc;
}

void prepare(BlockComponents& bc) {
  label_components(bc);
  group_components(bc);
}

// f(label) for every face neighbour inside the block, of a different label, of every voxel of component c.
template <class F>
void for_other_neighbours(const BlockComponents& bc, int32_t c, F&& f) {
  const auto sx = static_cast<int32_t>(bc.size[0]), sy = static_cast<int32_t>(bc.size[1]);
  const int32_t step[3] = {1, sx, sx * sy}, size[3] = {sx, sy, static_cast<int32_t>(bc.size[2])};
  const uint8_t* labels = bc.labels.data();
  const uint8_t l = bc.label[std::size_t(c)];
  for (int32_t k = bc.start[std::size_t(c)]; k < bc.start[std::size_t(c) + 1]; ++k) {
    const int32_t i = bc.order[std::size_t(k)], yz = i / sx, z = yz / sy;  // 32-bit: a block has < 2^31 voxels
    const int32_t p[3] = {i - yz * sx, yz - z * sy, z};
    for (int a = 0; a < 3; ++a) {
      if (p[a] > 0 && labels[i - step[a]] != l) f(labels[i - step[a]]);
      if (p[a] + 1 < size[a] && labels[i + step[a]] != l) f(labels[i + step[a]]);
    }
  }
}

// The faces component c shares with each other label inside the block: out = (label, count), labels
// increasing. scratch: one counter per label, all zero on entry and on return.
using LabelFaces = std::vector<std::pair<uint8_t, int64_t>>;
void block_faces(const BlockComponents& bc, int32_t c, std::vector<int64_t>& scratch, LabelFaces& out) {
  out.clear();
  for_other_neighbours(bc, c, [&](uint8_t m) {
    if (scratch[m]++ == 0) out.emplace_back(m, 0);
  });
  for (std::size_t k = 1; k < out.size(); ++k)  // a handful of labels: insertion sort
    for (std::size_t j = k; j > 0 && out[j - 1].first > out[j].first; --j) std::swap(out[j - 1], out[j]);
  for (auto& [m, count] : out) {
    count = scratch[m];
    scratch[m] = 0;
  }
}

// The label with the most faces (ties: the lower), −1 when there is none.
int best_label(const LabelFaces& faces) {
  int best = -1;
  int64_t most = 0;
  for (const auto& [m, count] : faces)
    if (count > most) {
      most = count;
      best = m;
    }
  return best;
}

// The largest component of a label so far: biggest size, ties to the smallest first voxel.
struct Largest {
  int64_t size = -1, first = std::numeric_limits<int64_t>::max();
  void offer(int64_t s, int64_t f) {
    if (s > size || (s == size && f < first)) {
      size = s;
      first = f;
    }
  }
};

// What the first sweep learns of one block without the others: its boundary components' records and
// in-block faces, and a summary of the components inside it.
struct BlockSummary {
  std::vector<int64_t> size, first;  // per boundary component
  std::vector<std::pair<int64_t, int64_t>> faces;  // (rank · 256 + label, count)
  int64_t inside = 0;                // components inside the block
  bool inside_candidate = false;     // one of them is small and touches another label
  std::vector<Largest> largest;      // per label, over the components inside
};

BlockSummary summarise(const BlockComponents& bc, const Index3& dims, int classes, int64_t min_voxels) {
  BlockSummary s;
  s.largest.resize(std::size_t(classes));
  s.size.resize(std::size_t(bc.boundary));
  s.first.resize(std::size_t(bc.boundary));
  std::vector<int64_t> scratch(kLabels, 0);
  LabelFaces faces;
  for (int32_t c = 0; c < bc.components(); ++c) {
    const int64_t size = bc.size_of(c), first = bc.first_voxel(c, dims);
    const int32_t r = bc.rank[std::size_t(c)];
    if (r >= 0) {
      s.size[std::size_t(r)] = size;
      s.first[std::size_t(r)] = first;
      block_faces(bc, c, scratch, faces);
      for (const auto& [m, count] : faces) s.faces.emplace_back(int64_t(r) * kLabels + m, count);
      continue;
    }
    ++s.inside;
    s.largest[bc.label[std::size_t(c)]].offer(size, first);
    if (size < min_voxels && !s.inside_candidate) {
      bool other = false;
      for_other_neighbours(bc, c, [&](uint8_t) { other = true; });
      s.inside_candidate = other;
    }
  }
  return s;
}

// A block face perpendicular to axis a, as the two other axes (u < v) see it: index pu + su·pv.
struct Face {
  std::vector<uint8_t> label;
  std::vector<int64_t> record;
};

// f(face index, local voxel index) over the block's face at coordinate p along axis a.
template <class F>
void for_face(const BlockComponents& bc, int a, int64_t p, F&& f) {
  const int u = a == 0 ? 1 : 0, v = a == 2 ? 1 : 2;
  const int64_t step[3] = {1, bc.size[0], bc.size[0] * bc.size[1]};
  for (int64_t pv = 0; pv < bc.size[v]; ++pv)
    for (int64_t pu = 0; pu < bc.size[u]; ++pu)
      f(pu + bc.size[u] * pv, p * step[a] + pu * step[u] + pv * step[v]);
}

// The components that touch an inner block face, joined over the whole volume: one record per boundary
// component of each block (block order, then rank), a union-find over them, and their faces per label.
class JoinedComponents {
 public:
  int64_t records() const { return static_cast<int64_t>(parent_.size()); }
  int64_t unions() const { return unions_; }

  int64_t add(int64_t size, int64_t first, uint8_t label) {
    parent_.push_back(records());
    size_.push_back(size);
    first_.push_back(first);
    label_.push_back(label);
    return records() - 1;
  }
  void add_faces(int64_t record, int label, int64_t count) { faces_.emplace_back(record * kLabels + label, count); }

  int64_t find(int64_t a) {
    while (parent_[std::size_t(a)] != a) {
      parent_[std::size_t(a)] = parent_[std::size_t(parent_[std::size_t(a)])];
      a = parent_[std::size_t(a)];
    }
    return a;
  }
  void unite(int64_t a, int64_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (b < a) std::swap(a, b);
    parent_[std::size_t(b)] = a;
    size_[std::size_t(a)] += size_[std::size_t(b)];
    first_[std::size_t(a)] = std::min(first_[std::size_t(a)], first_[std::size_t(b)]);
    ++unions_;
  }

  // Points every record at its root and offers each root to the largest of its label.
  void flatten(std::vector<Largest>& largest) {
    for (int64_t r = 0; r < records(); ++r) {
      const int64_t root = find(r);
      parent_[std::size_t(r)] = root;
      if (root == r) largest[label_[std::size_t(r)]].offer(size_[std::size_t(r)], first_[std::size_t(r)]);
    }
  }

  // After flatten: the target of each root that merges (small, not the largest of its label, touching
  // another label), −1 for the others; counts the merged segments and voxels.
  void decide(const std::vector<Largest>& largest, int64_t min_voxels, int64_t* merged, int64_t* voxels) {
    const auto candidate = [&](int64_t r) {
      return size_[std::size_t(r)] < min_voxels && largest[label_[std::size_t(r)]].first != first_[std::size_t(r)];
    };
    std::vector<std::pair<int64_t, int64_t>> keep;
    for (const auto& [key, count] : faces_) {
      const int64_t root = parent_[std::size_t(key / kLabels)];
      if (candidate(root)) keep.emplace_back(root * kLabels + key % kLabels, count);
    }
    std::vector<std::pair<int64_t, int64_t>>().swap(faces_);
    std::sort(keep.begin(), keep.end());
    target_.assign(parent_.size(), -1);
    int64_t root = -1, most = 0;
    for (std::size_t k = 0; k < keep.size();) {
      const int64_t key = keep[k].first;
      int64_t count = 0;
      for (; k < keep.size() && keep[k].first == key; ++k) count += keep[k].second;
      if (key / kLabels != root) {
        root = key / kLabels;
        most = 0;
      }
      if (count > most) {  // labels increase within a root: ties keep the lower
        most = count;
        target_[std::size_t(root)] = static_cast<int16_t>(key % kLabels);
      }
    }
    for (int64_t r = 0; r < records(); ++r)
      if (parent_[std::size_t(r)] == r && target_[std::size_t(r)] >= 0) {
        ++*merged;
        *voxels += size_[std::size_t(r)];
      }
  }
  // After decide: the label record r's component takes, −1 when it stays.
  int target(int64_t r) const { return target_[std::size_t(parent_[std::size_t(r)])]; }

 private:
  std::vector<int64_t> parent_, size_, first_;
  std::vector<uint8_t> label_;
  std::vector<int16_t> target_;
  std::vector<std::pair<int64_t, int64_t>> faces_;  // (record · 256 + label, count), several per key
  int64_t unions_ = 0;
};

// The first sweep's state: the joined components, the faces of processed blocks that wait for their +x,
// +y, +z neighbours, and per block its first record and whether a component inside it may merge.
struct FirstSweep {
  JoinedComponents joined;
  std::unordered_map<int64_t, Face> waiting[3];  // by block number, per axis
  std::vector<int64_t> record_begin;             // blocks + 1
  std::vector<uint8_t> inside_candidate;         // per block
  std::vector<Largest> largest;                  // per label, over the components inside one block
  int64_t inside = 0;
};

// Adds block bc to the first sweep, in block order: its records and faces, then every pair across its
// −x, −y, −z faces (equal labels: one component; different: a face for each side), then its +x, +y, +z
// faces for the blocks to come.
void join_block(FirstSweep& fs, const Tiling& t, int64_t b, const BlockComponents& bc, const BlockSummary& s) {
  const int64_t base = fs.joined.records();
  fs.record_begin[std::size_t(b)] = base;
  fs.inside_candidate[std::size_t(b)] = s.inside_candidate;
  fs.inside += s.inside;
  for (std::size_t l = 0; l < fs.largest.size(); ++l)
    if (s.largest[l].size >= 0) fs.largest[l].offer(s.largest[l].size, s.largest[l].first);
  for (int32_t c = 0; c < bc.components(); ++c)
    if (const int32_t r = bc.rank[std::size_t(c)]; r >= 0)
      fs.joined.add(s.size[std::size_t(r)], s.first[std::size_t(r)], bc.label[std::size_t(c)]);
  for (const auto& [key, count] : s.faces) fs.joined.add_faces(base + key / kLabels, int(key % kLabels), count);
  const auto record = [&](int64_t i) { return base + bc.rank[std::size_t(bc.comp[std::size_t(i)])]; };
  std::vector<int64_t> across;  // record · 256 + label, one per pair
  for (int a = 0; a < 3; ++a) {
    if (!bc.low[a]) continue;
    Index3 lower = bc.coords;
    --lower[a];
    auto it = fs.waiting[a].find(t.number(lower));
    HEWMESH_ASSERT(it != fs.waiting[a].end(), "merge_small_segments_blocks: a lower face is missing");
    const Face& f = it->second;
    for_face(bc, a, 0, [&](int64_t k, int64_t i) {
      const uint8_t lu = bc.labels[std::size_t(i)], lv = f.label[std::size_t(k)];
      if (lu == lv) {
        fs.joined.unite(record(i), f.record[std::size_t(k)]);
      } else {
        across.push_back(record(i) * kLabels + lv);
        across.push_back(f.record[std::size_t(k)] * kLabels + lu);
      }
    });
    fs.waiting[a].erase(it);
  }
  std::sort(across.begin(), across.end());
  for (std::size_t k = 0; k < across.size();) {
    std::size_t e = k;
    while (e < across.size() && across[e] == across[k]) ++e;
    fs.joined.add_faces(across[k] / kLabels, int(across[k] % kLabels), int64_t(e - k));
    k = e;
  }
  for (int a = 0; a < 3; ++a) {
    if (!bc.high[a]) continue;
    Face& f = fs.waiting[a][b];
    const int u = a == 0 ? 1 : 0, v = a == 2 ? 1 : 2;
    f.label.resize(std::size_t(bc.size[u] * bc.size[v]));
    f.record.resize(f.label.size());
    for_face(bc, a, bc.size[a] - 1, [&](int64_t k, int64_t i) {
      f.label[std::size_t(k)] = bc.labels[std::size_t(i)];
      f.record[std::size_t(k)] = record(i);
    });
  }
}

// The given blocks in order, `threads` at a time: read (calling thread, in order), prepare and compute (in
// parallel, each block on its own), finish (calling thread, in order), so that the result and the order of
// the callbacks do not depend on the thread count.
template <class Read, class Compute, class Finish>
void sweep(const std::vector<int64_t>& blocks, int threads, Read&& read, Compute&& compute, Finish&& finish) {
  const auto batch = std::size_t(std::max(1, threads));
  for (std::size_t k0 = 0; k0 < blocks.size(); k0 += batch) {
    const std::size_t m = std::min(batch, blocks.size() - k0);
    std::vector<BlockComponents> bcs;
    for (std::size_t k = 0; k < m; ++k) bcs.push_back(read(blocks[k0 + k]));
    using Result = decltype(compute(bcs[0]));
    std::vector<Result> results(m);
    core::detail::parallel_ranges(int64_t(m), threads, [&](int64_t b, int64_t e, int) {
      for (int64_t k = b; k < e; ++k) {
        prepare(bcs[std::size_t(k)]);
        results[std::size_t(k)] = compute(bcs[std::size_t(k)]);
      }
    });
    for (std::size_t k = 0; k < m; ++k) finish(blocks[k0 + k], bcs[k], results[k]);
  }
}

// The new labels of one block in the second sweep (empty: unchanged) and the components inside it that
// merged.
struct Relabelled {
  std::vector<uint8_t> labels;
  int64_t merged = 0, voxels = 0;
};

Relabelled relabel(const BlockComponents& bc, const Index3& dims, int64_t base, const JoinedComponents& joined,
                   const std::vector<Largest>& largest, int64_t min_voxels) {
  Relabelled out;
  std::vector<int64_t> scratch(kLabels, 0);
  LabelFaces faces;
  for (int32_t c = 0; c < bc.components(); ++c) {
    const int32_t r = bc.rank[std::size_t(c)];
    int target = -1;
    if (r >= 0) {
      target = joined.target(base + r);
    } else if (bc.size_of(c) < min_voxels && largest[bc.label[std::size_t(c)]].first != bc.first_voxel(c, dims)) {
      block_faces(bc, c, scratch, faces);
      target = best_label(faces);
      if (target >= 0) {
        ++out.merged;
        out.voxels += bc.size_of(c);
      }
    }
    if (target < 0) continue;
    if (out.labels.empty()) out.labels = bc.labels;
    for (int32_t k = bc.start[std::size_t(c)]; k < bc.start[std::size_t(c) + 1]; ++k)
      out.labels[std::size_t(bc.order[std::size_t(k)])] = static_cast<uint8_t>(target);
  }
  return out;
}

// One pass over the volume. Returns {segments merged, voxels merged, components}.
std::array<int64_t, 3> merge_pass(const LabelBlocks& v, const Tiling& t, int classes, int64_t min_voxels,
                                  int threads) {
  const int64_t nb = t.blocks();
  std::vector<int64_t> all(static_cast<std::size_t>(nb));
  for (int64_t b = 0; b < nb; ++b) all[std::size_t(b)] = b;
  const auto read = [&](int64_t b) { return read_block(v, t, b, classes); };

  FirstSweep fs;
  fs.record_begin.assign(std::size_t(nb) + 1, 0);
  fs.inside_candidate.assign(std::size_t(nb), 0);
  fs.largest.resize(std::size_t(classes));
  sweep(
      all, threads, read, [&](const BlockComponents& bc) { return summarise(bc, t.dims, classes, min_voxels); },
      [&](int64_t b, const BlockComponents& bc, const BlockSummary& s) { join_block(fs, t, b, bc, s); });
  fs.record_begin[std::size_t(nb)] = fs.joined.records();
  const int64_t components = fs.inside + fs.joined.records() - fs.joined.unions();
  fs.joined.flatten(fs.largest);
  int64_t merged = 0, voxels = 0;
  fs.joined.decide(fs.largest, min_voxels, &merged, &voxels);

  std::vector<int64_t> changing;  // the blocks holding a component that may merge
  for (int64_t b = 0; b < nb; ++b) {
    bool change = fs.inside_candidate[std::size_t(b)] != 0;
    for (int64_t r = fs.record_begin[std::size_t(b)]; !change && r < fs.record_begin[std::size_t(b) + 1]; ++r)
      change = fs.joined.target(r) >= 0;
    if (change) changing.push_back(b);
  }
  sweep(
      changing, threads, read,
      [&](const BlockComponents& bc) {
        return relabel(bc, t.dims, fs.record_begin[std::size_t(t.number(bc.coords))], fs.joined, fs.largest,
                       min_voxels);
      },
      [&](int64_t, const BlockComponents& bc, const Relabelled& r) {
        merged += r.merged;
        voxels += r.voxels;
        if (r.labels.empty()) return;
        const Index3 end{bc.begin[0] + bc.size[0], bc.begin[1] + bc.size[1], bc.begin[2] + bc.size[2]};
        v.write(bc.begin, end, std::span<const uint8_t>(r.labels));
      });
  return {merged, voxels, components};
}

}  // namespace

MergeSegmentsReport merge_small_segments_blocks(const LabelBlocks& volume, int classes, int64_t min_voxels,
                                                int max_passes, int threads) {
  for (int a = 0; a < 3; ++a)
    if (volume.dims[a] < 1 || volume.block[a] < 1)
      fail(ErrorKind::InvalidInput, "merge_small_segments_blocks: dims and block sizes must be >= 1");
  if (classes < 1 || classes > 255)
    fail(ErrorKind::InvalidInput,
         "merge_small_segments_blocks: classes = " + std::to_string(classes) + ", expected 1..255");
  int64_t block_voxels = 1;
  for (int a = 0; a < 3; ++a) block_voxels *= std::min(volume.block[a], volume.dims[a]);
  if (block_voxels >= (int64_t(1) << 31))
    fail(ErrorKind::InvalidInput, "merge_small_segments_blocks: a block of 2^31 voxels or more");
  MergeSegmentsReport r;
  if (min_voxels <= 1) return r;
  const Tiling t(volume);
  const int nthreads = std::min(core::detail::resolve_threads(threads), core::detail::resolve_threads(0));
  for (int pass = 0; pass < max_passes; ++pass) {
    auto [merged, voxels, comps] = merge_pass(volume, t, classes, min_voxels, nthreads);
    if (pass == 0) r.components = comps;
    r.passes = pass + 1;
    r.merged_segments += merged;
    r.merged_voxels += voxels;
    if (merged == 0) break;
  }
  return r;
}

}  // namespace hewmesh::segment
