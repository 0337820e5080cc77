// Benchmark: the hex meshing pipeline (mesh::mesh_hex: dual contouring, pillowing, boundary smoothing,
// scaled-Jacobian optimisation) on the BrainWeb crisp phantom merged to CSF=1, GM=2 (grey + glial),
// WM=3, or on any label volume hewmesh reads. Prints each stage's wall time, the whole run's wall and
// process CPU time, the hex quality figures (inverted, scaled Jacobian min/mean, condition max, volumes vs
// voxels, doublets before/after pillowing) and where the hexes below --bad (default 0.3) are: pillow
// or original hexes, by the surface role of their worst corner's vertex (interior, on one surface, on a
// junction of surfaces) and that vertex's number of boundary quads on its surface (3: corner, 5: saddle).
// Volumes are compared with the given labels' voxels (before --step; the meshed grid's with --crop).
// Usage: bench_mesh_hex [LABELS (default the phantom)] [--step N] [--crop N] [--pillow off] [--optimise off]
//        [--adaptive B (mesh_hex_adaptive, coarsest cubes 3^B voxels)] [--octree B [--margin M (1, 2)] (mesh_hex_octree, 2^B voxels)] [--mass-centre W] [--thickness T] [--target Q] [--bad 0.3] [--keep-volumes off (majority
//        downsampling, repair not volume-neutral)] [--max-volume-change F (0: no volume guard on the move)]
//        [--flow gho|gho-iso (mesh_hex_smoothed: vertices to their flow positions, CPU flow)] [--steps N] [--move-rounds K]
//        (with --flow also the interfaces' mean angle between adjacent triangles before, on the flow's surface, after)
#include <hewmesh/flow/gho_flow.h>
#include <hewmesh/flow/smooth_hex_interfaces.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/core/check_hex_mesh.h>
#include <hewmesh/mesh/downsample_labels.h>
#include <hewmesh/core/hex_topology.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/mesh/mesh_hex_adaptive.h>
#include <hewmesh/mesh/mesh_hex_octree.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/core/label_volumes.h>

#include <sys/resource.h>
#include <zlib.h>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <map>
#include <string>
#include <vector>

using namespace hewmesh;

namespace {
double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
double wall_seconds() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
long peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024;
}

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

double interface_angle(const HexMesh& m) { return flow::surface_mean_angle(flow::extract_hex_interfaces(m).surface); }

// Where the bad hexes are (see the header comment).
void where_bad(const HexMesh& m, int64_t original_vertices, int64_t original_hexes, double bad) {
  const auto nb = core::hex_face_neighbours(m);
  constexpr uint32_t kNone = 0xFFFFFFFFu;
  std::vector<uint32_t> key(m.vertices.size(), kNone);
  std::vector<uint8_t> junction(m.vertices.size(), 0), valence(m.vertices.size(), 0);
  for (std::size_t f = 0; f < nb.size(); ++f) {
    if (!core::is_material_boundary(m, nb, static_cast<int64_t>(f))) continue;
    const uint32_t a = m.materials[f / 6], b = nb[f] >= 0 ? m.materials[static_cast<std::size_t>(nb[f] / 6)] : 65536u;
    if (a > b) continue;  // count each interface quad once (boundary quads have b = 65536 > a)
    const uint32_t k = std::min(a, b) * 65537u + std::max(a, b);
    for (int32_t v : core::hex_face(m, f / 6, static_cast<int>(f % 6))) {
      const auto s = static_cast<std::size_t>(v);
      if (key[s] != kNone && key[s] != k) junction[s] = 1;
      key[s] = k;
      valence[s] = static_cast<uint8_t>(std::min(valence[s] + 1, 9));
    }
  }
  // A pillow copy stands for the boundary vertex it was copied from (pillow hex corner k+4 -> k).
  std::vector<int32_t> origin(m.vertices.size(), -1);
  for (std::size_t h = static_cast<std::size_t>(original_hexes); h < m.hexes.size(); ++h)
    for (int k = 0; k < 4; ++k) origin[static_cast<std::size_t>(m.hexes[h][static_cast<std::size_t>(k)])] = m.hexes[h][static_cast<std::size_t>(k + 4)];
  std::map<std::string, int64_t> hist;
  for (std::size_t h = 0; h < m.hexes.size(); ++h) {
    const auto P = core::hex_points(m, h);
    int worst = 0;
    double q = 2;
    for (int c = 0; c < 8; ++c)
      if (const double s = core::corner_scaled_jacobian(P, c); s < q) q = s, worst = c;
    if (q >= bad) continue;
    int32_t v = m.hexes[h][static_cast<std::size_t>(worst)];
    const bool copy = v >= original_vertices && origin[static_cast<std::size_t>(v)] >= 0;
    if (copy) v = origin[static_cast<std::size_t>(v)];
    const auto s = static_cast<std::size_t>(v);
    std::string cause = std::string(static_cast<int64_t>(h) >= original_hexes ? "pillow hex" : "original hex") +
                        (copy ? ", corner at an inner copy of" : ", corner at") +
                        (key[s] == kNone ? " an interior vertex" : junction[s] ? " a junction vertex" : " a surface vertex") +
                        (key[s] != kNone && !junction[s] ? " with " + std::to_string(valence[s]) + " quads" : "");
    hist[cause]++;
  }
  std::printf("hexes with scaled Jacobian < %.2f by cause:\n", bad);
  for (const auto& [c, n] : hist) std::printf("  %8lld  %s\n", static_cast<long long>(n), c.c_str());
}
}  // namespace

int main(int argc, char** argv) {
  std::string file = "../shared/data/brainweb/phantom_1.0mm_normal_crisp.rawb.gz";
  std::string flow = "none";
  bool move_rounds_given = false;
  flow::GhoFlowParams flow_params;
  int step = 1, crop = 0;
  bool keep_volumes = true;
  double bad = 0.3;
  mesh::MeshHexParams p;
  int adaptive_levels = -1;  // --adaptive B: mesh_hex_adaptive with coarsest cubes of 3^B voxels
  int octree_levels = -1;    // --octree B: mesh_hex_octree with coarsest cubes of 2^B voxels
  int octree_margin = 1;     // --margin M: its mixed-cube margin
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--step") == 0 && i + 1 < argc) step = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--bad") == 0 && i + 1 < argc) bad = std::atof(argv[++i]);
    else if (std::strcmp(argv[i], "--pillow") == 0 && i + 1 < argc) p.pillow = std::strcmp(argv[++i], "off") != 0;
    else if (std::strcmp(argv[i], "--optimise") == 0 && i + 1 < argc) p.optimize = std::strcmp(argv[++i], "off") != 0;
    else if (std::strcmp(argv[i], "--mass-centre") == 0 && i + 1 < argc) p.mass_centre_weight = std::atof(argv[++i]);
    else if (std::strcmp(argv[i], "--flow") == 0 && i + 1 < argc) flow = argv[++i];
    else if (std::strcmp(argv[i], "--steps") == 0 && i + 1 < argc) flow_params.steps = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--move-rounds") == 0 && i + 1 < argc) p.move_rounds = std::atoi(argv[++i]), move_rounds_given = true;
    else if (std::strcmp(argv[i], "--thickness") == 0 && i + 1 < argc) p.pillowing.thickness = std::atof(argv[++i]);
    else if (std::strcmp(argv[i], "--target") == 0 && i + 1 < argc) p.optimization.target = std::atof(argv[++i]);
    else if (std::strcmp(argv[i], "--fixed-copies") == 0) p.move_copies = false;
    else if (std::strcmp(argv[i], "--max-volume-change") == 0 && i + 1 < argc) p.move.max_volume_change = std::atof(argv[++i]);
    else if (std::strcmp(argv[i], "--keep-volumes") == 0 && i + 1 < argc) {
      keep_volumes = std::strcmp(argv[++i], "off") != 0;
      p.contour.keep_volumes = keep_volumes;
    }
    else if (std::strcmp(argv[i], "--crop") == 0 && i + 1 < argc) crop = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--adaptive") == 0 && i + 1 < argc) adaptive_levels = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--octree") == 0 && i + 1 < argc) octree_levels = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--margin") == 0 && i + 1 < argc) octree_margin = std::atoi(argv[++i]);
    else file = argv[i];
  }
  LabelVolume l = file.ends_with(".rawb.gz") ? phantom(file) : io::read_labels(file);
  // The user's labels are the volume reference (before downsampling and cropping them to the same block).
  const core::LabelVolumes source = core::label_volumes(l);
  mesh::DownsampleLabelsReport ds;
  if (step > 1) l = mesh::downsample_labels(l, step, keep_volumes, &ds);
  if (crop > 0) {  // the central crop³ block, for quick experiments
    LabelVolume b(Grid::axis_aligned({crop, crop, crop}, {l.grid.voxel_to_world(0, 0), l.grid.voxel_to_world(1, 1), l.grid.voxel_to_world(2, 2)}));
    const int64_t ox = (l.grid.dims[0] - crop) / 2, oy = (l.grid.dims[1] - crop) / 2, oz = (l.grid.dims[2] - crop) / 2;
    for (int64_t z = 0; z < crop; ++z)
      for (int64_t y = 0; y < crop; ++y)
        for (int64_t x = 0; x < crop; ++x) b.at(x, y, z) = l.at(x + ox, y + oy, z + oz);
    l = std::move(b);
  }
  std::printf("%s: %lld x %lld x %lld voxels, step %d\n", file.c_str(), static_cast<long long>(l.grid.dims[0]),
              static_cast<long long>(l.grid.dims[1]), static_cast<long long>(l.grid.dims[2]), step);
  // The adaptive schemes: sheets (3-refinement, mesh_hex_adaptive) or octree (2-refinement, mesh_hex_octree).
  auto report_adaptive = [&](const char* name, int levels, const HexMesh& m, const auto& ar, double wall, double cpu) {
    const auto& q = ar.quality;
    std::printf("%s (levels %d): %.2f s wall, %.2f s cpu (refinement %.2f s wall), peak %ld MiB\n", name, levels,
                wall, cpu, ar.refine_seconds, peak_rss_mib());
    for (std::size_t k = 0; k < ar.refined_cubes.size(); ++k)
      std::printf("  level %zu: %lld cubes of %lld voxels refined\n", k, static_cast<long long>(ar.refined_cubes[k]),
                  static_cast<long long>(ar.cube_size[k]));
    std::printf("hexes %lld (before pillowing %lld, of them voxel cubes %lld; lattice with background %lld), vertices %lld, "
                "repaired voxels %lld (+%lld rebalanced), pillowed faces %lld\n",
                static_cast<long long>(q.elements), static_cast<long long>(ar.hexes_before_pillow), static_cast<long long>(ar.voxel_hexes),
                static_cast<long long>(ar.lattice_hexes), static_cast<long long>(q.vertices), static_cast<long long>(ar.contour.repaired_voxels),
                static_cast<long long>(ar.contour.rebalanced_voxels), static_cast<long long>(ar.pillowing.pillowed_faces));
    std::printf("untangling (before pillowing): SJ min %.4f -> %.4f, below 0.3 %lld -> %lld, %lld moves of %lld tries (%lld skipped) in %lld passes, %.2f s\n",
                ar.untangling.scaled_jacobian_min_before, ar.untangling.scaled_jacobian_min_after,
                static_cast<long long>(ar.untangling.below_target_before), static_cast<long long>(ar.untangling.below_target_after),
                static_cast<long long>(ar.untangling.moves), static_cast<long long>(ar.untangling.attempts),
                static_cast<long long>(ar.untangling.skipped), static_cast<long long>(ar.untangling.passes), ar.untangling.seconds);
    std::printf("pillowing: %lld non-positive left, %lld adjusted; move: %lld of %lld fully, %lld partly, %lld returned\n",
                static_cast<long long>(ar.pillowing.non_positive_hexes), static_cast<long long>(ar.pillowing.adjusted_vertices),
                static_cast<long long>(ar.move.reached), static_cast<long long>(ar.move.targets), static_cast<long long>(ar.move.partly),
                static_cast<long long>(ar.move.returned));
    std::printf("optimisation: SJ min %.4f -> %.4f, below target %lld -> %lld, %lld moves of %lld tries (%lld skipped) in %lld passes, %.2f s\n",
                ar.optimization.scaled_jacobian_min_before, ar.optimization.scaled_jacobian_min_after,
                static_cast<long long>(ar.optimization.below_target_before), static_cast<long long>(ar.optimization.below_target_after),
                static_cast<long long>(ar.optimization.moves), static_cast<long long>(ar.optimization.attempts),
                static_cast<long long>(ar.optimization.skipped), static_cast<long long>(ar.optimization.passes), ar.optimization.seconds);
    double worst_dev = 0;
    for (const auto& mv : q.materials)
      for (const auto& st : ar.contour.materials)
        if (st.material == mv.material) {
          const double ref = crop == 0 ? source.volume(st.material) : st.voxel_volume;
          const double d = 100.0 * (mv.volume - ref) / ref;
          worst_dev = std::max(worst_dev, std::abs(d));
          std::printf("  material %u: %lld hexes, volume %.1f mm3 vs source voxels %.1f mm3 (%+.3f%%)\n", mv.material,
                      static_cast<long long>(mv.elements), mv.volume, ref, d);
        }
    std::printf("scaled Jacobian histogram (0..1, 10 bins):");
    for (auto n : q.scaled_jacobian_histogram) std::printf(" %lld", static_cast<long long>(n));
    std::printf("\n");
    const auto chk = core::check_hex_mesh(m);
    std::printf("check_hex_mesh: %s\n", chk.ok() ? "ok" : chk.summary().c_str());
    std::printf("SUMMARY %s=%d hexes=%lld inverted=%lld sj_min=%.4f sj_mean=%.4f cond_max=%.3f vol_dev_max=%.3f%% wall=%.2f cpu=%.2f\n",
                std::strcmp(name, "mesh_hex_octree") == 0 ? "octree" : "adaptive", levels, static_cast<long long>(q.elements), static_cast<long long>(q.inverted), q.scaled_jacobian_min,
                q.scaled_jacobian_mean, q.condition_max, worst_dev, wall, cpu);
    return chk.ok() ? 0 : 1;
  };
  if (octree_levels >= 0) {
    mesh::MeshHexOctreeParams op;
    op.hex = p;
    op.levels = octree_levels;
    op.margin = octree_margin;
    mesh::MeshHexOctreeReport orp;
    const double w0 = wall_seconds(), c0 = cpu_seconds();
    const HexMesh m = mesh::mesh_hex_octree(l, op, &orp);
    const double wall = wall_seconds() - w0, cpu = cpu_seconds() - c0;
    std::printf("grading (before pillowing): transition hexes %lld, closure cubes %lld, exact cubes per level:", static_cast<long long>(orp.transition_hexes),
                static_cast<long long>(orp.closure_cubes));
    for (std::size_t k = 0; k < orp.level_hexes.size(); ++k) std::printf(" %d:%lld", 1 << k, static_cast<long long>(orp.level_hexes[k]));
    std::printf("\n");
    return report_adaptive("mesh_hex_octree", octree_levels, m, orp, wall, cpu);
  }
  if (adaptive_levels >= 0) {
    mesh::MeshHexAdaptiveParams ap;
    ap.hex = p;
    ap.levels = adaptive_levels;
    mesh::MeshHexAdaptiveReport ar;
    const double w0 = wall_seconds(), c0 = cpu_seconds();
    const HexMesh m = mesh::mesh_hex_adaptive(l, ap, &ar);
    const double wall = wall_seconds() - w0, cpu = cpu_seconds() - c0;
    return report_adaptive("mesh_hex_adaptive", adaptive_levels, m, ar, wall, cpu);
  }
  // The stages of mesh::mesh_hex, run one by one here to time each in CPU seconds.
  const double w0 = wall_seconds(), c0 = cpu_seconds();
  mesh::MeshHexReport r;
  std::vector<std::pair<const char*, double>> cpu_of;
  double c = c0;
  auto lap = [&](const char* what) {
    const double now = cpu_seconds();
    cpu_of.emplace_back(what, now - c);
    c = now;
  };
  mesh::DualContourHexParams contour = p.contour;
  contour.mass_centre_weight = 0;
  std::vector<Eigen::Vector3d> targets;
  HexMesh m = mesh::dual_contour_hex(l, contour, &r.contour, &targets);
  lap("contour");
  if (p.pillow) mesh::pillow_hex(m, p.pillowing, &r.pillowing);
  lap("pillow");
  for (std::size_t v = 0; v < targets.size(); ++v) targets[v] = m.vertices[v] + p.mass_centre_weight * (targets[v] - m.vertices[v]);
  std::printf("interface smoothness before: mean angle between adjacent interface triangles %.3f deg\n", interface_angle(m));
  const std::vector<Eigen::Vector3d> start(m.vertices.begin(), m.vertices.begin() + static_cast<std::ptrdiff_t>(targets.size()));
  if (flow != "none") {  // as mesh_hex with interface_targets = hex_flow_targets (CPU flow)
    flow_params.flow = flow::parse_flow_kind(flow);
    if (p.move_rounds <= 1 && !move_rounds_given) p.move_rounds = 4;  // as mesh_hex_smoothed
    flow::HexFlowTargetsReport ftr;
    flow::hex_flow_targets(
        m, flow_params, [](SurfaceMesh& s, const flow::GhoFlowParams& fp, const Progress& pr) { return flow::smooth_surface(s, fp, pr); },
        targets, &ftr);
    const flow::GhoFlowReport& fr = ftr.surface;
    std::printf("flow %s: %d steps, %ld substeps, interface rms displacement %.4f max %.4f mm, %.2f s\n", flow.c_str(), fr.steps,
                fr.substeps, fr.rms_displacement, fr.max_displacement, fr.seconds);
  }
  if (flow != "none") {
    HexMesh t = m;
    for (std::size_t v = 0; v < targets.size(); ++v) t.vertices[v] = targets[v];
    std::printf("interface smoothness of the flow's surface: mean angle %.3f deg\n", interface_angle(t));
  }
  lap("flow");
  const std::vector<Eigen::Vector3d> goal = targets;
  if (p.pillow && p.move_copies) {  // as mesh_hex: copies follow their boundary vertex
    const std::size_t originals = targets.size();
    targets.resize(m.vertices.size());
    for (std::size_t v = originals; v < targets.size(); ++v) targets[v] = m.vertices[v];
    for (std::size_t h = static_cast<std::size_t>(r.contour.hexes); h < m.hexes.size(); ++h)
      for (int k = 0; k < 4; ++k) {
        const auto cc = static_cast<std::size_t>(m.hexes[h][static_cast<std::size_t>(k)]);
        const auto v = static_cast<std::size_t>(m.hexes[h][static_cast<std::size_t>(k + 4)]);
        if (cc >= originals && v < originals) targets[cc] = m.vertices[cc] + (targets[v] - m.vertices[v]);
      }
  }
  if (std::getenv("BENCH_OPT_ROUNDS")) {  // experiment: optimise after every round
    const std::vector<Eigen::Vector3d> s0(m.vertices.begin(), m.vertices.begin() + static_cast<std::ptrdiff_t>(targets.size()));
    std::vector<Eigen::Vector3d> t(targets.size());
    for (int k = 1; k <= p.move_rounds; ++k) {
      for (std::size_t v = 0; v < t.size(); ++v) t[v] = s0[v] + double(k) / p.move_rounds * (targets[v] - s0[v]);
      quality::move_towards(m, t, p.move, &r.move);
      if (k < p.move_rounds) { quality::OptimizeHexParams op = p.optimization; op.max_passes = 3; quality::optimize_hex(m, op); }
    }
  } else if (p.mass_centre_weight > 0 || flow != "none") quality::move_towards_in_rounds(m, targets, p.move_rounds, p.move, &r.move);
  lap("move");
  const auto mid = core::measure_hex_quality(m);
  std::printf("after pillowing (%lld non-positive, %lld adjusted) and moving: inverted %lld, scaled Jacobian min %.4f mean %.4f\n",
              static_cast<long long>(r.pillowing.non_positive_hexes), static_cast<long long>(r.pillowing.adjusted_vertices),
              static_cast<long long>(mid.inverted), mid.scaled_jacobian_min, mid.scaled_jacobian_mean);
  if (std::getenv("BENCH_WHERE_MID")) where_bad(m, r.contour.vertices, r.contour.hexes, bad);
  c = cpu_seconds();
  if (p.optimize) quality::optimize_hex(m, p.optimization, &r.optimization);
  lap("optimise");
  r.quality = core::measure_hex_quality(m);
  lap("quality");
  {
    double d2 = 0, g2 = 0, dmax = 0, gmax = 0;
    int64_t n = 0;
    for (std::size_t v = 0; v < goal.size(); ++v) {
      if ((goal[v] - start[v]).squaredNorm() <= 1e-24) continue;
      const double d = (m.vertices[v] - start[v]).norm(), g = (m.vertices[v] - goal[v]).norm();
      ++n, d2 += d * d, g2 += g * g, dmax = std::max(dmax, d), gmax = std::max(gmax, g);
    }
    std::printf("interface smoothness after: mean angle between adjacent interface triangles %.3f deg\n", interface_angle(m));
    std::printf("targeted vertices %lld: displacement from the cubes rms %.4f max %.4f mm; gap to targets rms %.4f max %.4f mm\n",
                static_cast<long long>(n), n ? std::sqrt(d2 / double(n)) : 0.0, dmax, n ? std::sqrt(g2 / double(n)) : 0.0, gmax);
  }
  const double wall = wall_seconds() - w0, cpu = cpu_seconds() - c0;
  std::printf("stages (cpu s):");
  for (const auto& [w, t] : cpu_of) std::printf(" %s %.2f", w, t);
  std::printf("\n");
  const auto& q = r.quality;
  std::printf("mesh_hex stages: %.2f s wall, %.2f s cpu, peak %ld MiB\n", wall, cpu, peak_rss_mib());
  std::printf("hexes %lld, vertices %lld, re-voted blocks %lld, repaired voxels %lld (%lld more relabelled to keep volumes), "
              "pillowed faces %lld, doublets %lld -> %lld\n",
              static_cast<long long>(q.elements), static_cast<long long>(q.vertices), static_cast<long long>(ds.revoted_blocks),
              static_cast<long long>(r.contour.repaired_voxels), static_cast<long long>(r.contour.rebalanced_voxels), static_cast<long long>(r.pillowing.pillowed_faces),
              static_cast<long long>(r.pillowing.doublets_before), static_cast<long long>(r.pillowing.doublets_after));
  std::printf("moved towards mass centres: %lld of %lld fully, %lld partly; optimisation: %lld moves in %lld passes, below target %lld -> %lld\n",
              static_cast<long long>(r.move.reached), static_cast<long long>(r.move.targets),
              static_cast<long long>(r.move.partly), static_cast<long long>(r.optimization.moves),
              static_cast<long long>(r.optimization.passes), static_cast<long long>(r.optimization.below_target_before),
              static_cast<long long>(r.optimization.below_target_after));
  std::printf("inverted %lld, scaled Jacobian min %.4f mean %.4f, condition max %.3f mean %.4f\n",
              static_cast<long long>(q.inverted), q.scaled_jacobian_min, q.scaled_jacobian_mean, q.condition_max, q.condition_mean);
  // Deviations from the user's labels (from the meshed grid's voxels with --crop).
  double worst_dev = 0;
  for (const auto& mv : q.materials)
    for (const auto& s : r.contour.materials)
      if (s.material == mv.material) {
        const double ref = crop == 0 ? source.volume(s.material) : s.voxel_volume;
        const double d = 100.0 * (mv.volume - ref) / ref;
        worst_dev = std::max(worst_dev, std::abs(d));
        std::printf("  material %u: %lld hexes, volume %.1f mm3 vs source voxels %.1f mm3 (%+.3f%%; meshed grid's voxels %+.3f%%, "
                    "after relabelling %+.3f%%)\n",
                    mv.material, static_cast<long long>(mv.elements), mv.volume, ref, d,
                    100.0 * (s.voxel_volume - ref) / ref, 100.0 * (s.volume - ref) / ref);
      }
  std::printf("scaled Jacobian histogram (0..1, 10 bins):");
  for (auto n : q.scaled_jacobian_histogram) std::printf(" %lld", static_cast<long long>(n));
  std::printf("\n");
  where_bad(m, r.contour.vertices, r.contour.hexes, bad);
  const double w1 = wall_seconds();
  const auto chk = core::check_hex_mesh(m);
  std::printf("check_hex_mesh: %s (%.2f s wall)\n", chk.ok() ? "ok" : chk.summary().c_str(), wall_seconds() - w1);
  std::printf("SUMMARY inverted=%lld sj_min=%.4f sj_mean=%.4f cond_max=%.3f vol_dev_max=%.3f%% doublets_after=%lld wall=%.2f cpu=%.2f\n",
              static_cast<long long>(q.inverted), q.scaled_jacobian_min, q.scaled_jacobian_mean, q.condition_max, worst_dev,
              static_cast<long long>(r.pillowing.doublets_after), wall, cpu);
  return 0;
}
