// hewmesh report DIR: rebuilds DIR/report.html from DIR/report.json and the pictures beside it, so that
// a changed report page applies to the folders of earlier runs.
#include <hewmesh/pipeline/run_report.h>

#include <memory>
#include <string>

#include "commands.h"
#include "terminal.h"

namespace hewmesh::tool {

void register_report(CLI::App& app, GlobalOptions& g) {
  auto dir = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("report", "Rebuild DIR/report.html from DIR/report.json (the output folder of hewmesh run)");
  cmd->add_option("DIR", *dir, "the output folder of a hewmesh run")->required();
  cmd->callback([&g, dir] {
    pipeline::rebuild_report_html(*dir);
    notice(g, "hewmesh report: wrote " + (std::filesystem::path(*dir) / "report.html").string());
  });
}

}  // namespace hewmesh::tool
