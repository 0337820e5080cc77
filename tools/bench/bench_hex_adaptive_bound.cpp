// Benchmark (analysis): how many hexes any adaptive all-hex scheme can save on a label volume when every
// material interface stays among voxel cubes, as the uniform mesh_hex pipeline makes them (the adaptive
// hex mesh of docs/method/adaptive_hex.md). Runs on the labels the hex meshers mesh (repair_hex_labels of
// the input, after downsample_labels with --step) and prints
//   * the uniform pipeline's hex count from the labels alone: one hex per labelled voxel plus one pillow
//     hex per voxel face on each meshed side of a material boundary (2 on an interface between two
//     materials, 1 against the unmeshed background), which is what mesh_hex makes;
//   * how far the labelled voxels are from a label change (Chebyshev distance, 1 = a 26-neighbour of
//     another label); a voxel at distance 1 is a voxel cube in any such scheme;
//   * the hybrid-octree dual's bound (Hu & Zhang 2016b, Zhang, Liang & Xu 2013: one hex per grid point,
//     grid points at voxel centres): a grid point can disappear only when it is not a corner of some
//     octree cell of 2^k voxels (k = 1..3) that holds it and every such cell round it is of one label
//     (all its (2^k+1)^3 voxels), and interfaces stay voxel faces only if crossed cells stay fine. The
//     count is before any transition cost, so every real 2:1 scheme removes fewer;
//   * for comparison, how many voxels lie in aligned single-label blocks of 2^k voxels (the leaves of
//     dual_contour_tet_adaptive's voxel octree, which lets an interface run between coarse leaves).
// Usage: bench_hex_adaptive_bound [LABELS (default the BrainWeb phantom, CSF/GM+glial/WM)] [--step S]
//        [--dims NX,NY,NZ (a headerless .rawb of uint8 labels)]
#include <hewmesh/io/volume_io.h>
#include <hewmesh/mesh/dual_contour_hex.h>
#include <hewmesh/mesh/downsample_labels.h>

#include <zlib.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

using namespace hewmesh;

namespace {

LabelVolume phantom(const std::string& file) {
  LabelVolume l(Grid::axis_aligned({181, 217, 181}, {1, 1, 1}));
  std::vector<uint8_t> raw(l.data.size());
  gzFile f = gzopen(file.c_str(), "rb");
  if (!f || gzread(f, raw.data(), static_cast<unsigned>(raw.size())) != static_cast<int>(raw.size())) {
    std::fprintf(stderr, "cannot read %s (181x217x181 uint8 gzip)\n", file.c_str());
    std::exit(2);
  }
  gzclose(f);
  static constexpr std::array<uint16_t, 10> merge{0, 1, 2, 3, 0, 0, 0, 0, 2, 0};
  for (std::size_t i = 0; i < raw.size(); ++i) l.data[i] = raw[i] < 10 ? merge[raw[i]] : 0;
  return l;
}

struct Labels {
  const LabelVolume& v;
  // Voxels outside the grid are background, as for the meshers.
  int at(int64_t x, int64_t y, int64_t z) const { return v.grid.contains(x, y, z) ? v.at(x, y, z) : 0; }
};

}  // namespace

int main(int argc, char** argv) {
  std::string file = "../shared/data/brainweb/phantom_1.0mm_normal_crisp.rawb.gz";
  int step = 1;
  io::ReadOptions ro;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--step") == 0 && i + 1 < argc) step = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--dims") == 0 && i + 1 < argc) {
      std::array<int64_t, 3> d{};
      if (std::sscanf(argv[++i], "%ld,%ld,%ld", &d[0], &d[1], &d[2]) != 3) {
        std::fprintf(stderr, "--dims NX,NY,NZ\n");
        return 2;
      }
      ro.raw.dims = d;
    } else file = argv[i];
  }
  const double w0 = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  LabelVolume in = file.ends_with(".rawb.gz") ? phantom(file) : io::read_labels(file, ro);
  if (step > 1) in = mesh::downsample_labels(in, step);
  const LabelVolume l = mesh::repair_hex_labels(in);
  const Labels L{l};
  const auto& d = l.grid.dims;
  std::printf("%s: %lld x %lld x %lld voxels, step %d (repaired labels, as the hex meshers use)\n", file.c_str(),
              static_cast<long long>(d[0]), static_cast<long long>(d[1]), static_cast<long long>(d[2]), step);

  // The uniform pipeline's count.
  int64_t voxels = 0, pillow = 0;
  std::array<int64_t, 10> dist{};
  for (int64_t z = 0; z < d[2]; ++z)
    for (int64_t y = 0; y < d[1]; ++y)
      for (int64_t x = 0; x < d[0]; ++x) {
        const int c = L.at(x, y, z);
        if (c == 0) continue;
        ++voxels;
        for (int a = 0; a < 3; ++a)
          for (int s = -1; s <= 1; s += 2) {
            std::array<int64_t, 3> q{x, y, z};
            q[static_cast<std::size_t>(a)] += s;
            pillow += L.at(q[0], q[1], q[2]) != c;  // this voxel's side of a boundary face
          }
        int r = 1;
        for (; r < 9; ++r) {
          bool other = false;
          for (int64_t dz = -r; dz <= r && !other; ++dz)
            for (int64_t dy = -r; dy <= r && !other; ++dy)
              for (int64_t dx = -r; dx <= r && !other; ++dx)
                if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) == r) other = L.at(x + dx, y + dy, z + dz) != c;
          if (other) break;
        }
        dist[static_cast<std::size_t>(r)]++;
      }
  std::printf("uniform (mesh_hex): %lld voxel hexes + %lld pillow hexes = %lld hexes (pillow share %.1f%%)\n",
              static_cast<long long>(voxels), static_cast<long long>(pillow), static_cast<long long>(voxels + pillow),
              100.0 * static_cast<double>(pillow) / static_cast<double>(voxels + pillow));
  std::printf("labelled voxels by Chebyshev distance to another label:");
  int64_t cum = 0;
  for (int r = 1; r < 10; ++r) {
    if (dist[static_cast<std::size_t>(r)] == 0) continue;
    cum += dist[static_cast<std::size_t>(r)];
    std::printf(" %d: %lld (cum %.1f%%)", r, static_cast<long long>(dist[static_cast<std::size_t>(r)]),
                100.0 * static_cast<double>(cum) / static_cast<double>(voxels));
  }
  std::printf("\n");

  // Pure cells of the voxel-centre grid, per level: cell (i, j, k) of level k spans voxel centres
  // 2^k (i, j, k) .. 2^k (i+1, j+1, k+1); a level-0 cell is pure when its 8 voxels carry one non-zero label,
  // a level-k cell when its 8 children are pure with one label. pure[k] holds that label or 0.
  constexpr int kLevels = 3;
  std::vector<std::vector<uint16_t>> pure(kLevels + 1);
  std::vector<std::array<int64_t, 3>> n(kLevels + 1);
  n[0] = {d[0] - 1, d[1] - 1, d[2] - 1};
  pure[0].assign(static_cast<std::size_t>(n[0][0] * n[0][1] * n[0][2]), 0);
  for (int64_t k = 0; k < n[0][2]; ++k)
    for (int64_t j = 0; j < n[0][1]; ++j)
      for (int64_t i = 0; i < n[0][0]; ++i) {
        const int c = L.at(i, j, k);
        bool same = c != 0;
        for (int o = 1; o < 8 && same; ++o) same = L.at(i + (o & 1), j + (o >> 1 & 1), k + (o >> 2 & 1)) == c;
        pure[0][static_cast<std::size_t>(i + n[0][0] * (j + n[0][1] * k))] = same ? static_cast<uint16_t>(c) : 0;
      }
  for (int lv = 1; lv <= kLevels; ++lv) {
    const auto& m = n[static_cast<std::size_t>(lv - 1)];
    auto& nn = n[static_cast<std::size_t>(lv)];
    nn = {m[0] / 2, m[1] / 2, m[2] / 2};
    auto& p = pure[static_cast<std::size_t>(lv)];
    p.assign(static_cast<std::size_t>(nn[0] * nn[1] * nn[2]), 0);
    const auto& c = pure[static_cast<std::size_t>(lv - 1)];
    for (int64_t k = 0; k < nn[2]; ++k)
      for (int64_t j = 0; j < nn[1]; ++j)
        for (int64_t i = 0; i < nn[0]; ++i) {
          uint16_t first = c[static_cast<std::size_t>(2 * i + m[0] * (2 * j + m[1] * 2 * k))];
          for (int o = 1; o < 8 && first; ++o)
            if (c[static_cast<std::size_t>(2 * i + (o & 1) + m[0] * (2 * j + (o >> 1 & 1) + m[1] * (2 * k + (o >> 2 & 1))))] != first) first = 0;
          p[static_cast<std::size_t>(i + nn[0] * (j + nn[1] * k))] = first;
        }
  }
  // A grid point goes at level k when it is off the 2^k lattice and every level-k cell that holds it is pure.
  std::array<int64_t, kLevels + 1> removed{};
  int64_t removed_any = 0;
  for (int64_t z = 0; z < d[2]; ++z)
    for (int64_t y = 0; y < d[1]; ++y)
      for (int64_t x = 0; x < d[0]; ++x) {
        if (L.at(x, y, z) == 0) continue;
        for (int lv = 1; lv <= kLevels; ++lv) {
          const int64_t s = int64_t{1} << lv;
          const std::array<int64_t, 3> p{x, y, z};
          if (p[0] % s == 0 && p[1] % s == 0 && p[2] % s == 0) continue;
          const auto& nn = n[static_cast<std::size_t>(lv)];
          bool all = true;
          // The cells holding p: along an axis where p is on the lattice, the two cells either side.
          for (int o = 0; o < 8 && all; ++o) {
            std::array<int64_t, 3> c{};
            bool skip = false;
            for (int a = 0; a < 3; ++a) {
              const int64_t q = p[static_cast<std::size_t>(a)];
              const bool on = q % s == 0, hi = (o >> a & 1) != 0;
              if (!on && hi) skip = true;
              c[static_cast<std::size_t>(a)] = on ? q / s - (hi ? 0 : 1) : q / s;
            }
            if (skip) continue;
            if (c[0] < 0 || c[1] < 0 || c[2] < 0 || c[0] >= nn[0] || c[1] >= nn[1] || c[2] >= nn[2]) {
              all = false;
              break;
            }
            all = pure[static_cast<std::size_t>(lv)][static_cast<std::size_t>(c[0] + nn[0] * (c[1] + nn[1] * c[2]))] != 0;
          }
          if (all) {
            removed[static_cast<std::size_t>(lv)]++;
            ++removed_any;
            break;
          }
        }
      }
  std::printf("hybrid-octree dual bound (interfaces voxel faces, no transition cost): %lld grid points of %lld can go "
              "(level 1: %lld, 2: %lld, 3: %lld) -> at least %lld hexes, %.3fx fewer than uniform\n",
              static_cast<long long>(removed_any), static_cast<long long>(voxels), static_cast<long long>(removed[1]),
              static_cast<long long>(removed[2]), static_cast<long long>(removed[3]),
              static_cast<long long>(voxels + pillow - removed_any),
              static_cast<double>(voxels + pillow) / static_cast<double>(voxels + pillow - removed_any));
  // Voxels in aligned single-label blocks (primal, coarse interfaces allowed).
  for (int lv = 1; lv <= kLevels; ++lv) {
    const int64_t s = int64_t{1} << lv;
    int64_t in_blocks = 0;
    for (int64_t k = 0; k + s <= d[2]; k += s)
      for (int64_t j = 0; j + s <= d[1]; j += s)
        for (int64_t i = 0; i + s <= d[0]; i += s) {
          const int c = L.at(i, j, k);
          bool same = c != 0;
          for (int64_t z = k; z < k + s && same; ++z)
            for (int64_t y = j; y < j + s && same; ++y)
              for (int64_t x = i; x < i + s && same; ++x) same = L.at(x, y, z) == c;
          in_blocks += same ? s * s * s : 0;
        }
    std::printf("voxels in aligned single-label blocks of %lld: %lld (%.1f%%)\n", static_cast<long long>(s),
                static_cast<long long>(in_blocks), 100.0 * static_cast<double>(in_blocks) / static_cast<double>(voxels));
  }
  const double w1 = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  std::printf("%.2f s wall, %.2f s cpu\n", w1 - w0, static_cast<double>(std::clock()) / CLOCKS_PER_SEC);
  return 0;
}
