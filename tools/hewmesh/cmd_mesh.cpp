// hewmesh mesh LABELS -o OUT.{vtu,msh,mesh,inp} [--type tet|hex] [--adaptive [--max-level B] [--size SPEC]]: a
// multi-material tetrahedral mesh of a label volume by dual contouring (engine/mesh/dual_contour_tet.h;
// with --adaptive on a 2:1 balanced voxel octree with the same interfaces,
// engine/mesh/dual_contour_tet_adaptive.h, --size capping each tissue's leaves, tissue_sizes.h), optionally each material's boundary surface
// (--surfaces PREFIX.{stl,ply,obj}) and a JSON report (--report); or with --type hex a pillowed,
// optimised hexahedral mesh (engine/mesh/mesh_hex.h, mesh_hex_commands.cpp). The mesh is checked
// (check_tet_mesh, check_hex_mesh; after --flow/--improve also for crossing surfaces) before anything is
// written. --type hex --adaptive: voxel cubes at
// the interfaces, 2:1 graded cubes of up to 2^B voxels inside (engine/mesh/mesh_hex_octree.h), or with
// --adaptive-scheme sheets cubes of up to 3^B voxels (engine/mesh/mesh_hex_adaptive.h).
// --step N meshes the labels downsampled by N (as hewmesh run's --mesh-step), volumes against the input.
// --tissues FILE relabels the labels by a tissue table (another tool's labels merged into tissues) and names
// the tissues and their interfaces in the mesh file; --prob meshes probability maps instead of labels
// (tissue_options.h, pipeline/tissue_labels.h).
// hewmesh quality MESH [--json] and hewmesh check MESH [--json] [--forbid RULES] read a .vtu or .mesh of tets or hexes back.
#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/io/surface_io.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/core/material_contacts.h>
#include <hewmesh/segment/head_tissues.h>
#include <hewmesh/segment/head_topology.h>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/mesh/dual_contour_tet_adaptive.h>
#include <hewmesh/mesh/hex_mesh_size.h>
#include <hewmesh/mesh/tet_mesh_size.h>
#include <hewmesh/mesh/material_surfaces.h>
#include <hewmesh/core/surface_intersections.h>
#include <hewmesh/core/tet_quality.h>
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/mesh/tissue_sizes.h>
#include <hewmesh/pipeline/command_reports.h>
#include <hewmesh/pipeline/head_report.h>
#include <hewmesh/pipeline/mesh_postprocess.h>

#include <fmt/format.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "mesh_hex_commands.h"
#include "device.h"
#include "flow_options.h"
#include "terminal.h"
#include "tissue_options.h"
#include "volume_options.h"

namespace hewmesh::tool {
namespace {

using json = nlohmann::json;

struct MeshArgs {
  std::string in, out, type = "tet", report, surfaces, pillow = "on", repair = "on";
  io::ReadOptions read;
  mesh::DualContourTetParams dc;
  double hex_mass_centre = 0.25;
  bool adaptive = false;
  std::string adaptive_scheme = "octree";  // hex only: octree is valid on every input tried; sheets inverted 136 hexes on a whole head
  int max_level = mesh::AdaptiveTetParams{}.max_level;
  bool max_level_set = false;
  std::string size;             // --size: per-tissue leaf sizes of the adaptive tet mesh (mesh::parse_tissue_sizes)
  FlowOptions flow;             // --flow (default none here), --steps, --dt: GHO smoothing after meshing
  std::string improve = "off";  // tets: quality improvement after the smoothing
  int step = 1;                 // --step: mesh the labels downsampled by this factor (volumes against the input's voxels)
  std::string memory_limit;     // --memory-limit: bytes the uniform tet mesh may hold (empty: the machine's available memory)
  bool head = false;            // --head: the labels are a head model's tissues (segment/head_tissues.h)
  TissueOptions tissues;        // --tissues, --prob, --tags, ...
};

// The labels on the meshing grid (--step); with --head the head's rules enforced there (as hewmesh run
// --head does on its grid: the majority vote can thin a layer away; on labels that keep the rules
// already, as segment --head writes them at step 1, this changes nothing).
LabelVolume grid_labels(const MeshArgs& a, const LabelVolume& input) {
  if (!a.head) return pipeline::meshing_grid(input, a.step);
  if (a.step <= 1) {  // labels at full resolution: the rules only (a no-op on segment --head's output)
    LabelVolume labels = input;
    segment::enforce_head_topology(labels);
    return labels;
  }
  return pipeline::head_meshing_grid(input, a.step, {});
}

// The labels to mesh: LABELS as they are, or relabelled by table (--tissues), or the arg-max of --prob's
// maps; table (tissue_table(a.tissues)) gets the names made up from --prob's without --tissues, report its
// section.
LabelVolume input_labels(const MeshArgs& a, core::TissueTable& table, json& report) {
  if (a.in.empty() == a.tissues.prob.empty())
    fail(ErrorKind::InvalidInput, a.in.empty() ? "expected a label volume LABELS or --prob maps"
                                               : "LABELS and --prob: expected one of them, not both");
  if (table.empty() && a.tissues.prob.empty()) return io::read_labels(a.in, a.read);
  return pipeline::read_tissue_labels(tissue_source(a.tissues, a.in), table, a.read, &report);
}

// What the report and messages call the input.
std::string input_name(const MeshArgs& a) { return a.in.empty() ? "--prob " + a.tissues.prob : a.in; }

// Refuses, before any element is made, a uniform mesh of `count` elements (estimated: mesh/tet_mesh_size.h,
// mesh/hex_mesh_size.h) at `per` bytes each when that is more than the memory allowed, naming the step
// that would fit: tets scale between the area (interfaces) and the volume of the cells, so by the area
// rule (exponent 2); hexes with the volume (exponent 3).
std::string bytes(double b) {
  return b >= 1024.0 * 1024 * 1024 ? fmt::format("{:.1f} GB", b / (1024.0 * 1024 * 1024)) : fmt::format("{:.0f} MB", b / (1024.0 * 1024));
}

// The memory limit in bytes (--memory-limit, else the machine's available memory).
uint64_t memory_limit(const MeshArgs& a) { return a.memory_limit.empty() ? io::available_memory() : parse_memory_size(a.memory_limit); }

// Bytes the adaptive tet mesher's octree and corner table take on this grid, whatever its tets.
double adaptive_grid_bytes(const LabelVolume& labels) {
  const auto& d = labels.grid.dims;
  return double(d[0] + 2) * double(d[1] + 2) * double(d[2] + 2) * mesh::kAdaptiveMeshBytesPerVoxel;
}

void require_fits(const MeshArgs& a, int64_t count, const std::string& noun, double per, bool post, double exponent,
                  bool suggest_adaptive) {
  const double need = static_cast<double>(count) * per;
  const uint64_t limit = memory_limit(a);
  if (limit == 0 || need <= static_cast<double>(limit)) return;
  const int fits = static_cast<int>(std::ceil(a.step * std::pow(need / static_cast<double>(limit), 1 / exponent)));
  fail(ErrorKind::Unsupported,
       fmt::format("{}: the {} mesh at --step {} would have about {} {}, {} at {:.0f} bytes per {}{}, more than "
                   "the {} {}; mesh with --step {} or more{}",
                   input_name(a), noun, a.step,
                   count >= 1000000 ? fmt::format("{:.1f} M", static_cast<double>(count) / 1e6) : fmt::format("{:.0f} k", static_cast<double>(count) / 1e3),
                   noun == "hex" ? "hexes" : noun + "s", bytes(need),
                   per, noun, post ? (noun == "tet" ? " with the flow or the improvement" : " with the flow") : "",
                   bytes(static_cast<double>(limit)),
                   a.memory_limit.empty() ? "of memory this machine has available" : "that --memory-limit allows",
                   std::max(a.step + 1, fits), suggest_adaptive ? ", or --adaptive" : ""));
}

void require_mesh_fits(const MeshArgs& a, const LabelVolume& labels) {
  const mesh::TetMeshSize size = mesh::estimate_tet_mesh_size(labels, a.dc.mesh_background);
  const bool post = a.improve == "on" || a.flow.flow != "none";
  // --adaptive is named as a way out only where its octree fits.
  require_fits(a, size.tets, "tet", post ? mesh::kMeshImprovedBytesPerTet : mesh::kMeshBytesPerTet, post, 2,
               adaptive_grid_bytes(labels) <= static_cast<double>(memory_limit(a)));
}

// The adaptive tet mesh: its tets are not known before its octree is built, but the octree and the corner
// table cost kAdaptiveMeshBytesPerVoxel per voxel of the (padded) meshing grid whatever the tets; a grid
// that alone is past the memory allowed is refused before the work, naming the step that fits (the grid
// shrinks with the cube of the step).
void require_adaptive_fits(const MeshArgs& a, const LabelVolume& labels) {
  const double need = adaptive_grid_bytes(labels);
  const double voxels = need / mesh::kAdaptiveMeshBytesPerVoxel;
  const uint64_t limit = memory_limit(a);
  if (limit == 0 || need <= static_cast<double>(limit)) return;
  const int fits = static_cast<int>(std::ceil(a.step * std::cbrt(need / static_cast<double>(limit))));
  fail(ErrorKind::Unsupported,
       fmt::format("{}: the adaptive tet mesh at --step {} needs about {} for its octree of {:.2f} M voxels ({:.0f} bytes per "
                   "voxel) before any tet ({:.0f} bytes each), more than the {} {}; mesh with --step {} or more",
                   input_name(a), a.step, bytes(need), voxels / 1e6, mesh::kAdaptiveMeshBytesPerVoxel,
                   mesh::kAdaptiveMeshBytesPerTet, bytes(static_cast<double>(limit)),
                   a.memory_limit.empty() ? "of memory this machine has available" : "that --memory-limit allows",
                   std::max(a.step + 1, fits)));
}

void require_hex_mesh_fits(const MeshArgs& a, const LabelVolume& labels) {
  const mesh::HexMeshSize size = mesh::estimate_hex_mesh_size(labels, a.dc.mesh_background, a.pillow == "on");
  const bool post = a.flow.flow != "none";
  require_fits(a, size.hexes, "hex", post ? mesh::kMeshSmoothedBytesPerHex : mesh::kMeshBytesPerHex, post, 3, true);
}

void run_mesh(const GlobalOptions& g, MeshArgs& a) {
  check_flow_options(a.flow);
  const core::Stopwatch clock;
  core::TissueTable table = tissue_table(a.tissues);
  json tissue_report = json::object();
  if (!a.size.empty() && a.type != "tet")
    fail(ErrorKind::InvalidInput, "--size " + a.size + ": per-tissue sizes are for the adaptive tet mesh (--type tet --adaptive)");
  if (a.type == "hex") {
    const bool octree = a.adaptive_scheme == "octree";
    if (a.adaptive && a.max_level_set && !octree && a.max_level > 4)
      fail(ErrorKind::InvalidInput, "--type hex --adaptive: --max-level B gives coarsest cubes of 3^B voxels; B must be at most 4");
    if (a.adaptive && a.max_level_set && octree && a.max_level > 5)
      fail(ErrorKind::InvalidInput, "--type hex --adaptive-scheme octree: --max-level B gives coarsest cubes of 2^B voxels; B must be at most 5");
    if (!a.surfaces.empty()) fail(ErrorKind::InvalidInput, "--surfaces is for --type tet only");
    if (a.improve == "on")
      fail(ErrorKind::InvalidInput, "--improve is for --type tet only (hex meshes are always optimised for the scaled Jacobian)");
    MeshHexOptions o{input_name(a), a.out, a.report, a.pillow == "on", a.repair == "on", a.dc.mesh_background, a.hex_mass_centre,
                     a.adaptive, a.adaptive_scheme, a.max_level_set ? a.max_level : (octree ? 3 : 2), a.flow};
    io::mesh_format(a.out);  // refuse a bad extension before reading
    const LabelVolume input = input_labels(a, table, tissue_report);
    o.write = mesh_write_options(a.tissues, table);
    o.step = a.step;
    o.source = &input;
    if (a.head) o.forbidden = segment::head_forbidden_contacts(false);
    const LabelVolume grid = grid_labels(a, input);
    if (!a.adaptive) require_hex_mesh_fits(a, grid);
    mesh_hex_command(g, grid, o);
    return;
  }
  const auto format = io::mesh_format(a.out);  // refuse a bad extension before the work
  mesh::AdaptiveTetParams adaptive{a.dc, a.max_level, {}};
  // Sizes by the tissues' names (--tissues, or with --head the head model's) before the labels are read.
  if (!a.size.empty()) adaptive.size = mesh::parse_tissue_sizes(a.size, table.empty() && a.head ? pipeline::head_tissue_table() : table);
  const LabelVolume input = input_labels(a, table, tissue_report);
  const LabelVolume labels = grid_labels(a, input);
  if (a.adaptive) require_adaptive_fits(a, labels);
  else require_mesh_fits(a, labels);
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  mesh::DualContourTetReport dc;
  TetMesh m;
  try {
    if (a.adaptive)
      m = mesh::dual_contour_tet_adaptive(labels, adaptive, &dc, interrupt_progress());
    else
      m = mesh::dual_contour_tet(labels, a.dc, &dc, interrupt_progress());
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::InvalidInput) throw;
    fail(ErrorKind::InvalidInput, input_name(a) + ": " + e.what());
  }
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  const core::TissueTable& names = table.empty() && a.head ? pipeline::head_tissue_table() : table;
  for (const auto& line : pipeline::clamped_size_notes(dc.tissue_sizes, names)) notice(g, line);
  if (a.step > 1) pipeline::use_source_voxels(dc.materials, input);
  auto chk = core::check_tet_mesh(m);
  if (!chk.ok()) fail(ErrorKind::Internal, pipeline::tet_check_failure(input_name(a), chk));
  // --flow / --improve: smoothing then improvement, each checked again before anything is written.
  json post = json::object();
  const flow::SmoothInterfacesParams sp = smooth_params(a.flow);
  if (sp.flow.flow != flow::FlowKind::None) {
    const core::Stopwatch smoothing;
    const DeviceFlow device = open_surface_flow(g);
    const flow::SmoothInterfacesReport sr = pipeline::smooth_tet_mesh(m, sp, device.flow, interrupt_progress());
    post["smooth"] = pipeline::smooth_report_json(sr, smoothing.seconds());
    post["raw"] = pipeline::tet_quality_report_json(core::measure_tet_quality(m));
  }
  if (a.improve == "on") {
    if (!post.contains("raw")) post["raw"] = pipeline::tet_quality_report_json(core::measure_tet_quality(m));
    quality::ImproveTetMeshReport ir;
    m = quality::improve_tet_mesh(m, {}, &ir, interrupt_progress());
    if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
    post["improve"] = pipeline::improve_report_json(ir);
  }
  if (!post.empty()) {
    chk = core::check_tet_mesh(m);
    if (!chk.ok()) fail(ErrorKind::Internal, pipeline::tet_check_failure(input_name(a) + " after smoothing/improvement", chk));
    pipeline::require_embedded(m, input_name(a) + " after smoothing/improvement");
  }
  const auto q = core::measure_tet_quality(m);
  io::OutputSet outputs;  // the mesh, the surfaces and the report: all renamed into place at the end, or none
  io::write_tet_mesh(m, a.out, format, mesh_write_options(a.tissues, table));
  std::vector<std::string> surface_files;
  if (!a.surfaces.empty()) {
    const std::filesystem::path p(a.surfaces);
    for (const auto& s : mesh::material_surfaces(m)) {
      const auto f = p.parent_path() / (p.stem().string() + "_" + std::to_string(s.material) + p.extension().string());
      io::write_surface(s, f);
      surface_files.push_back(f.string());
    }
  }
  const double seconds = clock.seconds();
  if (!a.report.empty()) {
    json r = pipeline::tet_quality_report_json(q);
    json mats = json::object();
    for (const auto& s : dc.materials) {
      // The written mesh's elements and volume (after --flow / --improve when given).
      int64_t elements = s.elements;
      double volume = s.volume;
      for (const auto& mq : q.materials)
        if (mq.material == s.material) elements = mq.elements, volume = mq.volume;
      mats[std::to_string(s.material)] = {{"elements", elements}, {"volume", volume}, {"voxels", s.voxels}, {"voxel_volume", s.voxel_volume}};
      if (!table.empty()) mats[std::to_string(s.material)]["name"] = table.name(s.material);
    }
    r["materials"] = mats;
    if (!table.empty()) {
      r["tissues"] = pipeline::tissues_json(input, table);
      r["labels_from"] = tissue_report;
    }
    r.update(post);
    r["seconds"] = seconds;
    r["mesh_seconds"] = dc.seconds;
    r["input"] = input_name(a);
    r["output"] = a.out;
    r["type"] = a.type;
    r["step"] = a.step;
    r["bridged_faces"] = dc.bridged_faces;
    r["cored_cells"] = dc.cored_cells;
    r["lifted_corners"] = dc.lifted_corners;
    r["relaxed_cells"] = dc.relaxed_cells;
    r["recentred_cells"] = dc.recentred_cells;
    if (a.adaptive)
      r["adaptive"] = {{"max_level", a.max_level},
                       {"cells_per_level", dc.cells_per_level},
                       {"kuhn_cells", dc.kuhn_cells},
                       {"coned_cells", dc.coned_cells},
                       {"dc_voxels", dc.dc_voxels},
                       {"dc_tets", dc.dc_tets},
                       {"cored_tets", dc.cored_tets},
                       {"corner_coned_cells", dc.corner_coned_cells},
                       {"tets_per_level", dc.tets_per_level},
                       {"sizes", pipeline::tissue_sizes_json(dc.tissue_sizes, names)}};
    if (a.adaptive && !a.size.empty()) r["adaptive"]["size"] = a.size;
    r["surfaces"] = surface_files;
    r["check"] = pipeline::tet_check_report_json(chk);
    const std::string text = r.dump(2) + "\n";
    io::write_atomic(a.report, [&](std::ostream& os) { os << text; });
  }
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  outputs.commit();
  std::string vols;
  for (const auto& s : dc.materials)
    for (const auto& mq : q.materials)
      if (mq.material == s.material)
        vols += fmt::format(" {}:{:+.3f}%", table.empty() ? std::to_string(s.material) : table.name(s.material),
                            s.voxel_volume > 0 ? 100 * (mq.volume - s.voxel_volume) / s.voxel_volume : 0.0);
  notice(g, fmt::format("{} -> {}: {} tets, {} vertices, dihedral {:.1f}..{:.1f} deg, Joe-Liu min {:.3f}, volume vs voxels{}, {:.1f} s",
                        input_name(a), a.out, q.elements, q.vertices, q.dihedral_min, q.dihedral_max, q.joe_liu_min, vols, seconds));
}

void run_quality(const std::string& in, bool as_json) {
  io::VolumeMeshFile file = io::read_volume_mesh(in);
  if (file.hexahedral) return quality_hex_command(in, file.hexes, as_json);
  const TetMesh& m = file.tets;
  const auto q = core::measure_tet_quality(m);
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");  // nothing printed after a Ctrl-C
  if (as_json) {
    std::fputs((pipeline::tet_quality_report_json(q).dump(2) + "\n").c_str(), stdout);
    return;
  }
  std::string out = fmt::format("{}: {} vertices, {} tets, {} inverted\n", in, q.vertices, q.elements, q.inverted);
  out += fmt::format("dihedral angles {:.3f} .. {:.3f} deg; Joe-Liu min {:.4f}, mean {:.4f}\n", q.dihedral_min,
                     q.dihedral_max, q.joe_liu_min, q.joe_liu_mean);
  for (const auto& mm : q.materials) out += fmt::format("material {}: {} tets, volume {:.6g} mm3\n", mm.material, mm.elements, mm.volume);
  out += "Joe-Liu histogram (0..1):";
  for (auto c : q.joe_liu_histogram) out += fmt::format(" {}", c);
  std::fputs((out + "\n").c_str(), stdout);
}

// The head model's rules for a mesh of head labels (head-simnibs: with SimNIBS tags, as --tags simnibs
// writes them; air has no tag and drops out); background is the outside of the mesh.
std::vector<core::MaterialPair> head_mesh_rules(bool simnibs) {
  static constexpr uint32_t kTag[8] = {0, 5, 4, 3, 2, 1, 6, 0};
  std::vector<core::MaterialPair> out;
  for (core::MaterialPair r : segment::head_forbidden_contacts(false)) {
    if (simnibs && (r.a == segment::kHeadAir || r.b == segment::kHeadAir)) continue;
    for (uint32_t* m : {&r.a, &r.b}) *m = *m == segment::kHeadBackground ? core::kMeshOutside : simnibs ? kTag[*m] : *m;
    out.push_back(r);
  }
  return out;
}

// --forbid: "head" or "head-simnibs" (head_mesh_rules) or pairs A:B,C:D of head tissue names or material
// numbers ("outside" for the mesh's boundary).
std::vector<core::MaterialPair> parse_forbidden(const std::string& spec) {
  if (spec == "head" || spec == "head-simnibs") return head_mesh_rules(spec == "head-simnibs");
  const auto material = [&](const std::string& w) -> uint32_t {
    if (w == "outside") return core::kMeshOutside;
    if (const auto l = segment::parse_head_tissue(w)) return *l;
    std::size_t used = 0;
    unsigned long v = 0;
    try {
      v = std::stoul(w, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (w.empty() || used != w.size() || v > 0xffff)
      fail(ErrorKind::InvalidInput, "--forbid " + spec + ": '" + w + "' is neither a head tissue name nor a material number");
    return static_cast<uint32_t>(v);
  };
  std::vector<core::MaterialPair> out;
  for (std::size_t pos = 0; pos <= spec.size();) {
    const std::size_t comma = std::min(spec.find(',', pos), spec.size());
    const std::string item = spec.substr(pos, comma - pos);
    const std::size_t colon = item.find(':');
    if (colon == std::string::npos) fail(ErrorKind::InvalidInput, "--forbid " + spec + ": expected head or A:B pairs, got '" + item + "'");
    out.push_back({material(item.substr(0, colon)), material(item.substr(colon + 1))});
    pos = comma + 1;
  }
  return out;
}

// The mesh's interface contacts that `spec` forbids: one line each (on stderr with --json, whose
// stdout is the JSON); exit 2 when any.
void check_forbidden(const std::string& in, const io::VolumeMeshFile& file, const std::string& spec, bool as_json) {
  FILE* out = as_json ? stderr : stdout;
  const auto rules = parse_forbidden(spec);
  const auto all = file.hexahedral ? core::material_contacts(file.hexes) : core::material_contacts(file.tets);
  const auto bad = core::forbidden_contacts(all, rules);
  const auto name = [](uint32_t m) { return m == core::kMeshOutside ? std::string("outside") : std::to_string(m); };
  for (const auto& c : bad)
    std::fprintf(out, "%s: forbidden contact %s:%s, %lld faces\n", in.c_str(), name(c.a).c_str(), name(c.b).c_str(), static_cast<long long>(c.count));
  if (!bad.empty()) fail(ErrorKind::InvalidInput, fmt::format("{}: {} forbidden material contacts (--forbid {})", in, bad.size(), spec));
  std::fprintf(out, "%s: no forbidden contact (%zu rules)\n", in.c_str(), rules.size());
}

void run_check(const std::string& in, bool as_json, bool intersections, const std::string& forbid) {
  io::VolumeMeshFile file = io::read_volume_mesh(in);
  if (!forbid.empty()) check_forbidden(in, file, forbid, as_json);
  if (file.hexahedral) return check_hex_command(in, file.hexes, as_json);
  const TetMesh& m = file.tets;
  const auto c = core::check_tet_mesh(m);
  // Surfaces that cross each other: the mesh overlaps itself even with every tet positive.
  core::TetSurfaceIntersectionReport x;
  if (intersections) x = core::find_tet_surface_intersections(m);
  const auto crossing = static_cast<long long>(x.search.count());
  if (as_json) {
    json j = pipeline::tet_check_report_json(c);
    if (intersections) {
      j["surface_intersections"] = pipeline::tet_intersections_report_json(x);
      j["ok"] = c.ok() && crossing == 0;
    }
    std::fputs((j.dump(2) + "\n").c_str(), stdout);
  }
  if (!c.ok()) fail(ErrorKind::InvalidInput, pipeline::tet_check_failure(in, c));
  if (crossing > 0) fail(ErrorKind::InvalidInput, pipeline::tet_intersections_failure(in, x));
  if (!as_json) {
    std::printf("%s: ok: %lld tets, %lld vertices, %lld materials, %lld interface faces, %lld boundary faces\n", in.c_str(),
                static_cast<long long>(c.tets), static_cast<long long>(c.vertices), static_cast<long long>(c.materials),
                static_cast<long long>(c.interface_faces), static_cast<long long>(c.boundary_faces));
    if (intersections)
      std::printf("%s: no intersecting surface faces (%lld faces in %.2f s, %lld candidate pairs tested in %.2f s)\n", in.c_str(),
                  static_cast<long long>(x.search.faces), x.faces_seconds, static_cast<long long>(x.search.candidate_pairs),
                  x.search.seconds);
  }
}

}  // namespace

void register_mesh(CLI::App& app, GlobalOptions& g) {
  auto a = std::make_shared<MeshArgs>();
  auto* cmd = app.add_subcommand("mesh", "Multi-material tetrahedral or hexahedral mesh of a label volume by dual contouring (to .vtu, .msh, .mesh, .inp)");
  cmd->add_option("LABELS", a->in, "label volume (integer voxels 0..65535; 0 is background); or --prob maps");
  cmd->add_option("-o,--output", a->out, "output mesh; format from the extension: .vtu, .msh (Gmsh 4.1), .mesh (Medit), .inp (Abaqus)")->required();
  add_read_options(cmd, a->read);
  // --type names the element type here; the raw voxel type of the input moves to --raw-type.
  cmd->remove_option(cmd->get_option("--type"));
  cmd->add_option_function<std::string>(
         "--raw-type", [a](const std::string& s) {
           try {
             io::parse_raw_type(s, a->read.raw);
           } catch (const Error& e) {
             throw CLI::ValidationError(e.what());
           }
         },
         "headerless raw input: voxel type (uint8, uint16le, ...; as --type of other commands)")
      ->type_name("TYPE");
  cmd->add_option("--type", a->type, "element type: tet, or hex (pillowed and optimised)")
      ->check(CLI::IsMember({"tet", "hex"}))
      ->capture_default_str();
  cmd->add_option("--pillow", a->pillow, "hex: insert a pillow layer along every material boundary (no doublets): on | off")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--repair", a->repair,
                  "hex: relabel voxels whose material boundary is not a manifold (off: such labels are an error naming the voxel)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--hex-mass-centre", a->hex_mass_centre,
                  "hex: move boundary vertices this far (0..1) towards the mass centres as quality allows")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_flag("--mesh-background", a->dc.mesh_background, "also mesh label 0");
  cmd->add_flag("--head", a->head,
                "the labels are a head model's (segment --head: 1 scalp, 2 skull, 3 CSF, 4 GM, 5 WM, 6 eyes, 7 air): the head's "
                "topology rules are enforced on the meshing grid (as run --head does), and the hex repair keeps the tissues the "
                "rules forbid to touch apart");
  cmd->add_option("--step", a->step,
                  "mesh the labels on a grid this many voxels coarser (majority vote keeping each label's volume; on anisotropic voxels per axis, for cells of this many times the finest spacing); volumes are "
                  "reported against the input's voxels; 1 = full resolution")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  cmd->add_option("--memory-limit", a->memory_limit,
                  "the memory a uniform mesh may use (bytes, or with K, M, G, T): a mesh estimated past it (80 bytes per tet, "
                  "300 with --flow or --improve; 420 per hex, 540 with --flow) is refused before it is made, with the --step "
                  "that fits, and so is an adaptive tet mesh whose octree alone (48 bytes per grid voxel) is past it; default: "
                  "the machine's available memory");
  add_flow_options(cmd, a->flow, "none");
  cmd->add_option("--improve", a->improve, "tet: quality improvement after the smoothing (as hewmesh improve): on | off")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--mass-centre", a->dc.mass_centre_weight,
                  "move boundary cells' dual vertices this far (0..1) towards the mass centre of their material change "
                  "edges' midpoints (0 keeps voxel-exact volumes)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  auto* adaptive = cmd->add_flag("--adaptive", a->adaptive,
                                 "tet: mesh on a 2:1 balanced octree of voxels: one voxel at material interfaces (the same "
                                 "interfaces and volumes as the uniform mesh), up to 2^max-level voxels a side inside; "
                                 "needs --mass-centre 0. hex: voxel cubes at interfaces, coarser cubes inside, by "
                                 "--adaptive-scheme");
  cmd->add_option("--adaptive-scheme", a->adaptive_scheme,
                  "hex --adaptive: octree (2:1 refinement by paired sheets, mesh_hex_octree.h, up to 2^max-level voxels, "
                  "default 3) or sheets (3-refinement by pillowed sheets, mesh_hex_adaptive.h, up to 3^max-level voxels, "
                  "default 2)")
      ->check(CLI::IsMember({"sheets", "octree"}))
      ->needs(adaptive)
      ->capture_default_str();
  auto* max_level = cmd->add_option("--max-level", a->max_level, "with --adaptive: coarsest cell 2^B (tet, hex octree) or 3^B (hex sheets) voxels a side (0: a voxel mesh)")
      ->check(CLI::Range(0, 12))
      ->needs(adaptive)
      ->type_name("B")
      ->capture_default_str();
  cmd->add_option("--size", a->size,
                  "tet --adaptive: per-tissue element size, the longest leaf edge in mm: NAME=MM,... with names from "
                  "--tissues (or --head's: scalp, skull, CSF, GM, WM, eyes, air) or label numbers, and default=MM for the "
                  "rest (without it, --max-level caps them); tets stay within √3 × the size (the leaf diagonal), sizes "
                  "below one voxel clamp to one voxel; interfaces and volumes are unchanged")
      ->needs(adaptive)
      ->type_name("SPEC");
  cmd->add_option("--surfaces", a->surfaces, "also write each material's boundary surface to PREFIX_<material>.{stl,ply,obj}")
      ->type_name("PREFIX.EXT");
  cmd->add_option("--report", a->report, "write a JSON report (counts, per-material volumes, quality, histogram, seconds)");
  add_tissue_options(cmd, a->tissues);
  cmd->callback([&g, a, max_level] {
    a->max_level_set = max_level->count() > 0;
    run_mesh(g, *a);
  });
}

void register_quality(CLI::App& app, GlobalOptions&) {
  auto in = std::make_shared<std::string>();
  auto js = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("quality", "Mesh quality: tets' dihedral angles and Joe-Liu, hexes' scaled Jacobian and condition number, volumes per material (reads .vtu, .mesh)");
  cmd->add_option("MESH", *in, "tetrahedral or hexahedral mesh")->required();
  cmd->add_flag("--json", *js, "print the report as JSON");
  cmd->callback([in, js] { run_quality(*in, *js); });
}

void register_check(CLI::App& app, GlobalOptions&) {
  auto in = std::make_shared<std::string>();
  auto js = std::make_shared<bool>(false);
  auto no_x = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("check", "Check a tet or hex mesh's invariants: positive cells, conforming faces, closed manifold material surfaces, no two surface faces intersecting (exit 2 when broken)");
  cmd->add_option("MESH", *in, "tetrahedral or hexahedral mesh (.vtu, .mesh)")->required();
  cmd->add_flag("--json", *js, "print the report as JSON");
  cmd->add_flag("--no-intersections", *no_x, "tets: skip the search for intersecting boundary/interface faces");
  auto forbid = std::make_shared<std::string>();
  cmd->add_option("--forbid", *forbid,
                  "material contacts that must not occur: head (the head model's rules on its labels: GM/WM only with GM, WM, CSF; CSF "
                  "not with the outside, scalp, eyes, air), head-simnibs (the same on SimNIBS tags), or pairs A:B,C:D of head tissue "
                  "names, material numbers or outside (exit 2 when one occurs)");
  cmd->callback([in, js, no_x, forbid] { run_check(*in, *js, !*no_x, *forbid); });
}

}  // namespace hewmesh::tool
