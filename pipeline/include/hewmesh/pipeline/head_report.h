// The head model's report sections (segment::segment_head, hewmesh segment --head and run --head):
// JSON of the HeadReport, of the head tissues with their names and picture colours, and of material
// contacts. No algorithms here.
#pragma once
#include <hewmesh/core/material_contacts.h>
#include <hewmesh/core/tissue_table.h>
#include <hewmesh/hex_mesh.h>
#include <hewmesh/mesh/balance_label_volumes.h>
#include <hewmesh/tet_mesh.h>
#include <hewmesh/segment/head_model.h>
#include <hewmesh/segment/head_topology.h>
#include <hewmesh/volume.h>

#include <nlohmann/json.hpp>

#include <vector>

namespace hewmesh::pipeline {

// Every section of the report: modality, the note, mask, layers (T1 or CT), eyes, topology, tissues,
// step seconds.
nlohmann::json head_report_json(const segment::HeadReport& r);

// report.json's "tissues" for head labels: one object per head tissue in label order, as tissues_json
// (run_report.h) gives them, with the head tissue names (head_tissues.h).
nlohmann::json head_tissues_json(const LabelVolume& labels);

// [{"a": "GM", "b": "skull", "labels": [4, 2], "count": n}, ...]; head tissue names where known, the
// label number otherwise, "outside" for core::kMeshOutside.
nlohmann::json contacts_json(const std::vector<core::MaterialContact>& contacts);

nlohmann::json topology_json(const segment::HeadTopologyReport& r);

// mesh::balance_label_volumes's report, tissues named as head_tissues.h names them: flips, unsupported,
// worst_before_percent, worst_after_percent, agreement_before, agreement_after, short (names), tissues [{name, label, source_mm3, before_mm3,
// after_mm3}], seconds.
nlohmann::json balance_json(const mesh::BalanceLabelVolumesReport& r);

// The head tissues as a tissue table: each its own source, named as head_tissues.h names them, with
// their picture colour and SimNIBS tag (scalp 5, skull 4 (Bone), CSF 3, GM 2, WM 1, eyes 6); air has
// no SimNIBS tag (SimNIBS has no air tissue; run_pipeline leaves air out of the mesh with SimNIBS tags).
core::TissueTable head_tissue_table();

// {"tet": {...}, "hex": {...}} for the meshes given (null: left out): each {"contacts": all interface
// contacts, "forbidden": those head_forbidden_contacts(allow_openings) lists, background read as the
// mesh's outside, "outside_rules": whether the rules with the outside apply (false for a mesh with no
// skull and no scalp: a brain-extracted image's brain, whose outside is where the skull was taken off)}.
nlohmann::json mesh_contacts_json(const TetMesh* tet, const HexMesh* hex, bool allow_openings);

}  // namespace hewmesh::pipeline
