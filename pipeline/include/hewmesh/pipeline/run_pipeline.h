// run_pipeline: the whole pipeline in one call, image -> segmentation -> meshes -> smoothing ->
// improvement, with report.json, report.html and pictures in one output folder. The CLI (`hewmesh run`),
// the viewer and later the Python module and an MPI driver call it; they inject progress display,
// cancellation, live views and the picture renderer through PipelineHooks. The library prints nothing.
//
// Stages, in this order; each name is the key of report.json's totals.stage_seconds and the name
// hooks.stage_started gets:
//   load       read params.input (report "input": path, format, type, dims, spacing, checksum), or take
//              the image given in memory
//   segment    segment the image -> labels.nii.gz (with params.head: the head model's tissues by
//              segment::segment_head, named by head_tissue_table; report "head": its report, and
//              "head_mesh_contacts" the tissue contacts of each mesh, forbidden ones apart; with SimNIBS tags
//              the air cavities become background, as SimNIBS leaves them out); from Mesh or Smooth: read output_dir/labels.nii.gz back,
//              or from Mesh with params.labels_from: another tool's labels or probability maps
//              (tissue_labels.h) -> labels.nii.gz; with params.tissues the labels are relabelled by
//              the table first (report "tissues" then names them after it)
//   mesh_grid  the labels downsampled by mesh_step (majority vote), the grid both meshes are made on
//              (with params.head its topology enforced again: report "head_topology")
//   mesh_tet   dual contouring (on a 2:1 voxel octree with adaptive, its leaves capped per tissue by
//              tet_sizes: report "adaptive"."sizes") -> tet_raw.vtu when a later stage changes the mesh;
//              from Smooth: read output_dir/tet_raw.vtu back                          (tet only)
//   smooth     interface smoothing by params.flow                         (tet only, flow not None)
//   improve    tet quality improvement                                    (tet only, improve)
//   write_tet  tet.vtu and params.formats                                 (tet only)
//   mesh_hex   hex meshing, its interfaces smoothed by params.flow -> hex.vtu and params.formats (hex
//              only). With both meshes it runs beside the tet stages, on a thread and device context
//              of its own, from mesh_grid on (not when hooks.show_tet or show_hex is set: live views
//              follow the stages in order); the mesh_hex stage is then its join, and its seconds are the
//              hex work's own (overlapped; report totals.overlapped_stages).
//   pictures   PNGs by hooks.write_pictures, or CPU slice overlays without it
// then report.json and report.html. Each stage writes its files atomically when it ends (some on a
// thread beside the next stages), so an error or a cancellation keeps every finished stage's files and
// leaves no temporary; params.from resumes from them.
//
// Throws Error(InvalidInput) for bad params before any stage runs, Error(Io) when output_dir cannot be
// created, Error(kind, "stage <name>: ...") for a stage's error, and Error(Cancelled, "interrupted ...")
// once hooks.cancel_requested returns true (checked between stages and inside them through Progress).
#pragma once
#include <hewmesh/flow/gho_flow.h>
#include <hewmesh/flow/smooth_interfaces.h>
#include <hewmesh/gpu/context.h>
#include <hewmesh/hex_mesh.h>
#include <hewmesh/core/tissue_table.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/pipeline/pictures.h>
#include <hewmesh/pipeline/tissue_labels.h>
#include <hewmesh/progress.h>
#include <hewmesh/segment/head_model.h>
#include <hewmesh/segment/segment.h>
#include <hewmesh/tet_mesh.h>
#include <hewmesh/volume.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hewmesh::pipeline {

// Where a run starts: Segment (from the image), Mesh (reuses output_dir/labels.nii.gz), Smooth (reuses
// output_dir/tet_raw.vtu, which a run with smoothing or improvement writes).
enum class ResumeFrom { Segment, Mesh, Smooth };
ResumeFrom parse_resume_from(std::string_view s);  // "segment" | "mesh" | "smooth"; throws Error(InvalidInput)
const char* to_string(ResumeFrom f) noexcept;

struct PipelineParams {
  std::filesystem::path input;                      // the image (any format io::read_volume reads); required
  io::ReadOptions read;                             // headerless raw input, 4D volumes
  std::filesystem::path output_dir = "hewmesh-out";  // created if missing
  // Segmentation (segment::SegmentParams).
  int classes = 4;  // tissue classes L, background included, 2..255
  segment::SegmentMethod method = segment::SegmentMethod::HEWCVT;
  std::optional<double> lambda;  // edge weight λ; default per method
  // Joint bias-field correction (segment::SegmentParams::bias, bias_select): on, with its degree chosen
  // by the data (auto, the default); bias_select = false forces the field (on); bias = false: none (off).
  bool bias = true;
  bool bias_select = true;
  uint64_t seed = 1;
  int max_iterations = 50;
  // Whole-head model instead of `classes` classes (segment_head; its intensity model takes method,
  // lambda, bias, seed and max_iterations from above). Not with tissues or labels_from.
  std::optional<segment::HeadParams> head;
  ResumeFrom from = ResumeFrom::Segment;
  // Meshes: at least one of tet and hex.
  bool tet = true;
  bool hex = true;
  std::vector<std::string> formats;  // mesh files besides .vtu: "msh", "mesh", "inp" ("vtu" is always written)
  // Mesh the labels on a grid this many voxels coarser; 1: full resolution; 0: auto (resolve_mesh_step).
  int mesh_step = 0;
  bool adaptive = false;             // tets on a 2:1 voxel octree, hexes by the 2:1 octree of pillowed sheets
  // Per-tissue leaf sizes of the adaptive tet mesh (mesh::parse_tissue_sizes: "GM=1,WM=3,default=4", mm),
  // names by the run's tissues (the head model's with head, else params.tissues; label numbers always);
  // empty: none. Needs adaptive and tet. In mm on the meshing grid (mesh_step voxels a side).
  std::string tet_sizes;
  flow::FlowKind flow = flow::FlowKind::Gho;  // interface smoothing of both meshes; None: none
  int flow_steps = 100;
  // The tet mesh's interface vertices go to the flow's positions in this many quality-gated rounds
  // (flow::SmoothInterfacesParams::gate_rounds; 0: straight to them).
  int flow_gate_rounds = flow::SmoothInterfacesParams{}.gate_rounds;
  // With head, mesh_step > 1 and a volume-keeping flow: the flow of both meshes (and the hex mesh's
  // final volume restoration) takes each tissue to its volume in the labels (the segmentation's voxels)
  // instead of keeping the meshing grid's. The grid is balanced to those volumes in whole cells already
  // (head_meshing_grid); this makes up what the head's one-cell layers leave (a skull thinner than its
  // one-cell shell) and the sub-cell rest (flow::GhoFlowParams::target_volumes). false: the grid's
  // volumes are kept.
  bool segmentation_volumes = true;
  double segmentation_volume_max_change = 0.1;  // each tissue moves at most this fraction of its grid volume
  bool improve = true;  // tet quality improvement after the smoothing
  bool pillow = true;   // hex pillowing
  gpu::DeviceChoice device = gpu::DeviceChoice::Auto;  // device_policy.h
  // Tissues. A table relabels the run's labels (merging classes or another tool's labels into tissues)
  // and names them in the report and in every mesh file (io::MeshWriteOptions); without one the classes
  // keep their labels, the report names them by tissue_name and the mesh files number them only.
  std::optional<core::TissueTable> tissues;
  TissueSource labels_from;  // from Mesh: labels made by another tool (its unlisted also applies to tissues)
  io::MeshTags tags = io::MeshTags::Labels;          // SimNIBS: SimNIBS's numbers in the mesh files
  io::GmshVersion msh_version = io::GmshVersion::V41;
};

// What a caller sees of one stage; both members optional. If the stage throws, finished is not called
// and the observer is destroyed (so a display can end its line in a destructor).
struct StageObserver {
  // fraction in [0, 1]; detail a short line ("iteration 7: energy 0.0123, change 1.2e-03, ...").
  std::function<void(double fraction, const std::string& detail)> progress;
  // The stage ended: a one-line summary ("1640335 tets -> tet_raw.vtu") and its seconds.
  std::function<void(const std::string& summary, double seconds)> finished;
};

// Everything a caller injects; every member is optional. stage_started, the observers' finished, notice,
// the live views and write_pictures are called on the thread that called run_pipeline; an observer's
// progress and cancel_requested may also be called from a stage's worker threads (cancel_requested from
// the hex stage beside the tet stages), so they must be thread-safe.
struct PipelineHooks {
  // A stage starts (its name as listed above); the observer returned follows it.
  std::function<StageObserver(const std::string& stage)> stage_started;
  // A line for the person: the device fallback notice, the hex stage starting beside the tet stages.
  std::function<void(const std::string& line)> notice;
  // True once the run should stop: Error(Cancelled) at the next stage boundary or check_cancelled().
  std::function<bool()> cancel_requested;
  // Live views: the image, the labels (also the segmentation's partition while it iterates), and each
  // mesh after every stage that changes it.
  std::function<void(const Volume&)> show_image;
  std::function<void(const LabelVolume&)> show_labels;
  std::function<void(const TetMesh&)> show_tet;
  std::function<void(const HexMesh&)> show_hex;
  // The pictures stage's renderer (pictures.h); without it, write_slice_pictures.
  PictureWriter write_pictures;
};

struct StageTime {
  std::string stage;
  double seconds = 0;
  bool overlapped = false;  // ran beside other stages (the hex stage beside the tet stages)
};

struct PipelineReport {
  nlohmann::json json = nlohmann::json::object();  // report.json's content, filled stage by stage
  std::vector<StageTime> stages;     // the stages that finished, in order
  std::vector<std::string> outputs;  // file names in output_dir, report.json and report.html included
  std::string device;                // "cpu-reference" or the Vulkan device's name
  double seconds = 0;                // the whole run, report files included
};

// The meshing grid's step for labels on grid g: p.mesh_step when set; auto (0): 3 voxels, and with head
// the step whose cells come nearest kHeadMeshCellMm along the finest axis (3 at 1 mm, 2 at 1.5–2.4 mm,
// 1 from 2.5 mm, 6 at 0.5 mm): a head's layers (a 2–3 mm CSF, a 4–7 mm skull) are as thick in mm
// whatever the scan's resolution, and 6 mm cells on a 2 mm scan made the skull +78% and GM −19%.
inline constexpr double kHeadMeshCellMm = 3.0;
int resolve_mesh_step(const PipelineParams& p, const Grid& g);

// Runs the pipeline; report (may be null) is filled as the stages finish, so after an error it holds
// what finished. See the top of this file for the stages, files and errors.
void run_pipeline(const PipelineParams& params, PipelineReport* report, const PipelineHooks& hooks = {});

// The same on an image already in memory (a caller's array) instead of the file params.input: the
// image is moved into the run and the load stage takes it as it is (params.read is not used); the
// report's input has path params.input ("<memory>" when empty), format "memory", the image's
// source_type and the checksum of its float voxels. Throws as above, and Error(InvalidInput) for an
// image without voxels or with NaN/Inf voxels (as read_volume refuses them).
void run_pipeline(const PipelineParams& params, Volume image, PipelineReport* report, const PipelineHooks& hooks = {});

}  // namespace hewmesh::pipeline
