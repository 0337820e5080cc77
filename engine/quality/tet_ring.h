// Internal helper of the tet operations (edge removal, interface edge flips): the orientation of a tet's
// two vertices off an edge.
#pragma once

#include <array>
#include <cstdint>
#include <utility>

namespace hewmesh::quality {

// The two vertices of tet k other than a and b, ordered (x, y) so that (a, b, x, y) is an even
// permutation of k, i.e. positively oriented like k; false if a or b is not in k.
inline bool other_pair(const std::array<int32_t, 4>& k, int32_t a, int32_t b, int32_t& x, int32_t& y) {
  int ia = -1, ib = -1;
  for (int i = 0; i < 4; ++i) {
    if (k[static_cast<std::size_t>(i)] == a) ia = i;
    if (k[static_cast<std::size_t>(i)] == b) ib = i;
  }
  if (ia < 0 || ib < 0) return false;
  int rest[2], n = 0;
  for (int i = 0; i < 4; ++i)
    if (i != ia && i != ib) rest[n++] = i;
  // Parity of the permutation (ia, ib, rest0, rest1).
  const int p[4] = {ia, ib, rest[0], rest[1]};
  int inversions = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j)
      if (p[i] > p[j]) ++inversions;
  x = k[static_cast<std::size_t>(rest[0])];
  y = k[static_cast<std::size_t>(rest[1])];
  if (inversions % 2) std::swap(x, y);
  return true;
}

}  // namespace hewmesh::quality
