// The head model's report sections (segment::segment_head, hewmesh segment --head and run --head):
// JSON of the HeadReport, of the head tissues with their names and picture colours, and of material
// contacts. No algorithms here.
#pragma once
#include <hewmesh/core/material_contacts.h>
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

}  // namespace hewmesh::pipeline
