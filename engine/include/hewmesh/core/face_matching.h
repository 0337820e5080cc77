// match_faces: pairs up the faces of a cell mesh (tets: 3 corners, hexes: 4) that share the
// same vertex set, without a hash map. Each face is bucketed by its smallest vertex (a counting sort,
// stable in cell order); a bucket is then sorted by the remaining sorted vertices and the cell-face id,
// so equal faces are adjacent and appear in cell order. visit(first, second) is called once per distinct
// face in ascending order of its sorted vertex tuple, with the cell-face ids (cell·F + local face) of its
// first and second occurrence (second = −1 on a boundary face). Faces used three or more times (an
// invalid mesh) report only their first two occurrences.
//
// match_face_groups: the same walk, visit(group) with every occurrence of a face: group.size() ≥ 1 and
// group[i] the cell-face ids, ascending; for callers that must see faces used three or more times.
//
//   vertex_count  the number of vertices (every index in cells is in [0, vertex_count))
//   cells         indexable by cell, each indexable by corner (std::vector<std::array<int32_t, N>> or a
//                 view with size() and operator[])
//   local_faces   std::array of F faces, each K local corner indices
//   for_each      how the buckets are walked: for_each(n, f) calls f(b) for b in [0, n). The default walks
//                 them in order, which gives the ascending visiting order above; a caller whose visits write
//                 disjoint data may pass a parallel loop (engine/core/parallel.h: for_each_index), and then
//                 buckets are visited concurrently, each bucket's faces still in order.
#pragma once
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <tuple>
#include <utility>
#include <vector>

namespace hewmesh::core {

namespace face_matching_detail {

struct SerialLoop {
  template <class F>
  void operator()(std::size_t n, F&& f) const {
    for (std::size_t i = 0; i < n; ++i) f(i);
  }
};

template <std::size_t K>
struct Entry {
  std::array<int32_t, K - 1> rest;
  int64_t id;
};

}  // namespace face_matching_detail

// The occurrences of one face (see match_face_groups).
template <std::size_t K>
class FaceGroup {
 public:
  FaceGroup(const face_matching_detail::Entry<K>* begin, const face_matching_detail::Entry<K>* end) : b_(begin), e_(end) {}
  std::size_t size() const { return static_cast<std::size_t>(e_ - b_); }
  int64_t operator[](std::size_t i) const { return b_[i].id; }

 private:
  const face_matching_detail::Entry<K>* b_;
  const face_matching_detail::Entry<K>* e_;
};

template <std::size_t K, class Cells, class LocalFaces, class Visit, class ForEach = face_matching_detail::SerialLoop>
void match_face_groups(std::size_t vertex_count, const Cells& cells, const LocalFaces& local_faces, Visit&& visit,
                       ForEach&& for_each = {}) {
  constexpr std::size_t F = std::tuple_size_v<LocalFaces>;
  using Entry = face_matching_detail::Entry<K>;
  std::vector<int64_t> offset(vertex_count + 1, 0);
  auto sorted = [&](std::size_t c, std::size_t lf) {
    std::array<int32_t, K> v;
    for (std::size_t k = 0; k < K; ++k) v[k] = cells[c][static_cast<std::size_t>(local_faces[lf][k])];
    std::sort(v.begin(), v.end());
    return v;
  };
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (std::size_t lf = 0; lf < F; ++lf) ++offset[static_cast<std::size_t>(sorted(c, lf)[0]) + 1];
  for (std::size_t i = 0; i < vertex_count; ++i) offset[i + 1] += offset[i];
  std::vector<Entry> entries(static_cast<std::size_t>(offset[vertex_count]));
  {
    std::vector<int64_t> fill(offset.begin(), offset.end() - 1);
    for (std::size_t c = 0; c < cells.size(); ++c)
      for (std::size_t lf = 0; lf < F; ++lf) {
        const auto v = sorted(c, lf);
        Entry& e = entries[static_cast<std::size_t>(fill[static_cast<std::size_t>(v[0])]++)];
        std::copy(v.begin() + 1, v.end(), e.rest.begin());
        e.id = static_cast<int64_t>(c * F + lf);
      }
  }
  for_each(vertex_count, [&](std::size_t a) {
    const auto b = entries.begin() + offset[a], e = entries.begin() + offset[a + 1];
    std::sort(b, e, [](const Entry& x, const Entry& y) { return x.rest != y.rest ? x.rest < y.rest : x.id < y.id; });
    for (auto it = b; it != e;) {
      auto next = it + 1;
      while (next != e && next->rest == it->rest) ++next;
      visit(FaceGroup<K>(&*it, &*it + (next - it)));
      it = next;
    }
  });
}

template <std::size_t K, class Cells, class LocalFaces, class Visit, class ForEach = face_matching_detail::SerialLoop>
void match_faces(std::size_t vertex_count, const Cells& cells, const LocalFaces& local_faces, Visit&& visit,
                 ForEach&& for_each = {}) {
  match_face_groups<K>(
      vertex_count, cells, local_faces,
      [&](const FaceGroup<K>& g) { visit(g[0], g.size() >= 2 ? g[1] : int64_t{-1}); },
      std::forward<ForEach>(for_each));
}

}  // namespace hewmesh::core
