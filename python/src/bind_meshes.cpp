// smooth, improve, check, quality: hewmesh smooth / improve / check / quality (tools/hewmesh/cmd_smooth.cpp,
// cmd_improve.cpp, cmd_mesh.cpp, mesh_hex_commands.cpp) on mesh arrays: the same engine calls,
// parameters, checks and report keys.
#include <hewmesh/core/check_hex_mesh.h>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/core/surface_intersections.h>
#include <hewmesh/core/tet_quality.h>
#include <hewmesh/error.h>
#include <hewmesh/pipeline/command_reports.h>
#include <hewmesh/pipeline/mesh_postprocess.h>
#include <hewmesh/quality/improve_tet_mesh.h>

#include <fmt/format.h>
#include <pybind11/stl.h>

#include <array>

#include "args.h"
#include "arrays.h"
#include "bindings.h"
#include "json_object.h"

namespace hewmesh::python {

namespace {

using json = nlohmann::json;

py::tuple smooth(const py::tuple& mesh, const std::string& flow_kind, std::optional<int> steps, double dt, const std::string& device,
                 const py::object& progress) {
  LongCall call(progress);
  const flow::SmoothInterfacesParams p = flow_arg(flow_kind, steps, dt);
  const gpu::DeviceChoice choice = device_arg(device);
  MeshArg m = mesh_arg(mesh, "mesh");
  const std::size_t elements = m.elements();
  if (elements == 0) fail(ErrorKind::InvalidInput, "mesh: no tetrahedra or hexahedra to smooth");
  json j = call.run([&] {
    const core::Stopwatch clock;
    const DeviceFlow device_flow = open_surface_flow(choice, call);
    json out = {{"type", m.hexahedral ? "hex" : "tet"}, {"elements", elements}};
    if (m.hexahedral) {
      flow::SmoothHexInterfacesParams hp;
      hp.flow = p.flow;
      const flow::SmoothHexInterfacesReport r = call.call_stage(
          "smooth", [&](const Progress& pr) { return pipeline::smooth_hex_mesh(m.hexes, hp, device_flow.flow, pr); });
      out.update(pipeline::smooth_report_json(r, clock.seconds()));
    } else {
      const flow::SmoothInterfacesReport r = call.call_stage(
          "smooth", [&](const Progress& pr) { return pipeline::smooth_tet_mesh(m.tets, p, device_flow.flow, pr); });
      out.update(pipeline::smooth_report_json(r, clock.seconds()));
    }
    return out;
  });
  py::tuple arrays = m.hexahedral ? hex_mesh_arrays(std::move(m.hexes)) : tet_mesh_arrays(std::move(m.tets));
  return py::make_tuple(arrays, to_python(j));
}

struct ImproveArgs {
  double target_min_dihedral = 0, volume_budget = 0;
  int max_passes = 0, parts = 0, threads = 0, part_passes = 0, cleanup_rounds = 0;
  bool restore_volumes = true, surface_offsets = true;
  std::array<double, 3> cleanup_targets{};
};

// hewmesh improve's option checks (CLI11's ranges, then its own) and parameters.
quality::ImproveTetMeshParams improve_params(const ImproveArgs& a) {
  check_range("--target-min-dihedral", a.target_min_dihedral, 0.0, 70.0);
  check_range("--max-passes", a.max_passes, 1, 1000);
  check_range("--volume-budget", a.volume_budget, 0.0, 0.05);
  check_range("--parts", a.parts, 1, 64);
  check_range("--threads", a.threads, 0, 256);
  check_range("--part-passes", a.part_passes, 0, 1000);
  check_range("--cleanup-rounds", a.cleanup_rounds, 0, 100);
  const auto& ct = a.cleanup_targets;
  if (!(ct[0] > 0 && ct[0] <= 1) || !(ct[1] >= 0 && ct[1] < ct[2] && ct[2] <= 180))
    fail(ErrorKind::InvalidInput,
         fmt::format("--cleanup-targets {},{},{}: expected JL in (0, 1] and 0 <= MIN < MAX <= 180", ct[0], ct[1], ct[2]));
  quality::ImproveTetMeshParams p;
  p.max_passes = a.max_passes;
  p.target_min_dihedral = a.target_min_dihedral;
  p.max_volume_change = a.volume_budget;
  p.restore_volumes = a.restore_volumes;
  p.surface_offsets = a.surface_offsets;
  p.parts = a.parts;
  p.threads = a.threads;
  p.part_passes = a.part_passes;
  p.cleanup_joe_liu = ct[0];
  p.cleanup_min_dihedral = ct[1];
  p.cleanup_max_dihedral = ct[2];
  p.cleanup_rounds = a.cleanup_rounds;
  return p;
}

py::tuple improve(const py::tuple& mesh, const ImproveArgs& a, const py::object& progress) {
  LongCall call(progress);
  const quality::ImproveTetMeshParams p = improve_params(a);
  MeshArg in = mesh_arg(mesh, "mesh");
  if (in.hexahedral) fail(ErrorKind::InvalidInput, "mesh: improve takes a tet mesh (hex meshes are optimised when they are made)");
  json j;
  TetMesh out = call.run([&] {
    const core::Stopwatch clock;
    const auto chk = core::check_tet_mesh(in.tets);
    if (!chk.ok()) fail(ErrorKind::InvalidInput, "mesh: not a valid tet mesh: " + chk.summary());
    quality::ImproveTetMeshReport r;
    TetMesh m = call.call_stage("improve", [&](const Progress&) {
      try {
        return quality::improve_tet_mesh(in.tets, p, &r);
      } catch (const Error& e) {
        if (e.kind() != ErrorKind::InvalidInput) throw;
        fail(ErrorKind::InvalidInput, std::string("mesh: ") + e.what());
      }
    });
    const auto after = core::check_tet_mesh(m);
    if (!after.ok()) fail(ErrorKind::Internal, "improvement broke the mesh; nothing written: " + after.summary());
    j = pipeline::improve_report_json(r);
    j["seconds"] = clock.seconds();
    return m;
  });
  return py::make_tuple(tet_mesh_arrays(std::move(out)), to_python(j));
}

py::object check(const py::tuple& mesh, bool intersections, bool strict) {
  MeshArg m = mesh_arg(mesh, "mesh");
  LongCall call{py::none()};
  json j;
  std::string failure;
  call.run([&] {
    if (m.hexahedral) {
      const auto c = core::check_hex_mesh(m.hexes);
      j = pipeline::hex_check_report_json(c);
      if (!c.ok()) failure = pipeline::hex_check_failure("mesh", c);
      return;
    }
    const auto c = core::check_tet_mesh(m.tets);
    j = pipeline::tet_check_report_json(c);
    if (!c.ok()) failure = pipeline::tet_check_failure("mesh", c);
    if (!intersections) return;
    const core::TetSurfaceIntersectionReport x = core::find_tet_surface_intersections(m.tets);
    j["surface_intersections"] = pipeline::tet_intersections_report_json(x);
    j["ok"] = c.ok() && x.search.count() == 0;
    if (failure.empty() && x.search.count() > 0) failure = pipeline::tet_intersections_failure("mesh", x);
  });
  if (strict && !failure.empty()) fail(ErrorKind::InvalidInput, failure);
  return to_python(j);
}

py::object quality(const py::tuple& mesh) {
  MeshArg m = mesh_arg(mesh, "mesh");
  LongCall call{py::none()};
  const json j = call.run([&] {
    return m.hexahedral ? pipeline::hex_quality_report_json(core::measure_hex_quality(m.hexes))
                        : pipeline::tet_quality_report_json(core::measure_tet_quality(m.tets));
  });
  return to_python(j);
}

}  // namespace

void bind_meshes(py::module_& m) {
  m.def("smooth", &smooth, py::arg("mesh"), py::arg("flow"), py::arg("steps"), py::arg("dt"), py::arg("device"), py::arg("progress"),
        "hewmesh smooth on a mesh tuple; see hewmesh.smooth.");
  m.def(
      "improve",
      [](const py::tuple& mesh, double target_min_dihedral, int max_passes, double volume_budget, bool restore_volumes,
         bool surface_offsets, int parts, int threads, int part_passes, std::array<double, 3> cleanup_targets, int cleanup_rounds,
         const py::object& progress) {
        ImproveArgs a;
        a.target_min_dihedral = target_min_dihedral, a.max_passes = max_passes, a.volume_budget = volume_budget;
        a.restore_volumes = restore_volumes, a.surface_offsets = surface_offsets, a.parts = parts, a.threads = threads;
        a.part_passes = part_passes, a.cleanup_targets = cleanup_targets, a.cleanup_rounds = cleanup_rounds;
        return improve(mesh, a, progress);
      },
      py::arg("mesh"), py::arg("target_min_dihedral"), py::arg("max_passes"), py::arg("volume_budget"), py::arg("restore_volumes"),
      py::arg("surface_offsets"), py::arg("parts"), py::arg("threads"), py::arg("part_passes"), py::arg("cleanup_targets"),
      py::arg("cleanup_rounds"), py::arg("progress"), "hewmesh improve on a mesh tuple; see hewmesh.improve.");
  m.def("check", &check, py::arg("mesh"), py::arg("intersections"), py::arg("strict"), "hewmesh check --json on a mesh tuple.");
  m.def("quality", &quality, py::arg("mesh"), "hewmesh quality --json on a mesh tuple.");
}

}  // namespace hewmesh::python
