#include "tissue_options.h"

#include <hewmesh/io/tissue_table_io.h>

namespace hewmesh::tool {

void add_tissue_options(CLI::App* cmd, TissueOptions& o) {
  cmd->add_option("--tissues", o.tissues,
                  "tissue table: the labels' names and merges (hewmesh rows 'NUMBER NAME [#rrggbb] [simnibs=TAG] "
                  "[merge: a,b,...]', a FreeSurfer colour table, an ITK-SNAP label file, or JSON); the labels are "
                  "relabelled by it and every mesh file names the tissues and their interfaces")
      ->type_name("FILE");
  cmd->add_option("--unlisted", o.unlisted, "labels not in the tissue table: error | background")
      ->check(CLI::IsMember({"error", "background"}))
      ->capture_default_str();
  cmd->add_option("--prob", o.prob,
                  "tissue probability maps instead of labels: NAME=FILE,NAME=FILE,... (3D maps) or FILE (one 4D file "
                  "whose volumes are --tissues' tissues in ascending label order); labels by arg-max")
      ->type_name("SPEC");
  cmd->add_option("--prob-threshold", o.prob_threshold, "with --prob: background where the largest probability is below this")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--tags", o.tags,
                  "numbers in the mesh files: labels, or simnibs (SimNIBS's tissue tags, surfaces 1000 + tissue; "
                  "without --tissues the labels are taken as SimNIBS tags)")
      ->check(CLI::IsMember({"labels", "simnibs"}))
      ->capture_default_str();
  cmd->add_option("--msh-version", o.msh_version, ".msh layout: 4.1 (with physical names) or 2.2 (the layout SimNIBS reads)")
      ->check(CLI::IsMember({"4.1", "2.2"}))
      ->capture_default_str();
}

core::TissueTable tissue_table(const TissueOptions& o) {
  return o.tissues.empty() ? core::TissueTable{} : io::read_tissue_table(o.tissues);
}

pipeline::TissueSource tissue_source(const TissueOptions& o, const std::string& labels) {
  pipeline::TissueSource s;
  s.labels = labels;
  s.prob = o.prob;
  s.prob_threshold = o.prob_threshold;
  s.unlisted = core::parse_unlisted_labels(o.unlisted);
  return s;
}

io::MeshWriteOptions mesh_write_options(const TissueOptions& o, const core::TissueTable& table) {
  io::MeshWriteOptions w;
  w.tissues = table;
  w.tags = io::parse_mesh_tags(o.tags);
  w.msh = io::parse_gmsh_version(o.msh_version);
  return w;
}

}  // namespace hewmesh::tool
