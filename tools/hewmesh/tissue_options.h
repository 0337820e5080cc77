// The tissue options of `hewmesh mesh` and `hewmesh run`: --tissues FILE (a tissue table in any form
// io::read_tissue_table reads), --unlisted, --prob and --prob-threshold (probability maps), --tags and
// --msh-version (how the mesh files number and name the tissues). The work is the pipeline's
// (hewmesh/pipeline/tissue_labels.h) and the writers' (io/mesh_io.h).
#pragma once
#include <hewmesh/core/tissue_table.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/pipeline/tissue_labels.h>

#include <CLI/CLI.hpp>
#include <string>

namespace hewmesh::tool {

struct TissueOptions {
  std::string tissues;  // --tissues FILE
  std::string unlisted = "error";
  std::string prob;     // --prob NAME=FILE,... | FILE
  double prob_threshold = 0.5;
  std::string tags = "labels";
  std::string msh_version = "4.1";
};

void add_tissue_options(CLI::App* cmd, TissueOptions& o);

// The table of --tissues (empty without it); throws Error as io::read_tissue_table does.
core::TissueTable tissue_table(const TissueOptions& o);
// The labels' source: a label volume `labels` (may be empty) or --prob.
pipeline::TissueSource tissue_source(const TissueOptions& o, const std::string& labels);
// How the mesh files name the tissues of `table`.
io::MeshWriteOptions mesh_write_options(const TissueOptions& o, const core::TissueTable& table);

}  // namespace hewmesh::tool
