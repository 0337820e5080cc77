#include "flow_options.h"

#include <hewmesh/error.h>

#include <fmt/format.h>

#include <cmath>

namespace hewmesh::tool {

CLI::Validator number_above(double lowest, bool strictly) {
  const std::string want = std::string(strictly ? "a number > " : "a number >= ") + fmt::format("{:g}", lowest);
  return CLI::Validator(
      [lowest, strictly, want](std::string& s) -> std::string {
        std::size_t used = 0;
        double v = 0;
        try {
          v = std::stod(s, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        const bool ok = used == s.size() && std::isfinite(v) && (strictly ? v > lowest : v >= lowest);
        return ok ? std::string() : s + ": expected " + want;
      },
      strictly ? "NUMBER > " + fmt::format("{:g}", lowest) : "NUMBER >= " + fmt::format("{:g}", lowest));
}

void add_flow_options(CLI::App* cmd, FlowOptions& o, const std::string& default_flow) {
  o.flow = default_flow;
  cmd->add_option("--flow", o.flow, "interface smoothing: gho (anisotropic), gho-iso (chi = 1), laplace (umbrella, shrinks) or none")
      ->check(CLI::IsMember({"gho", "gho-iso", "laplace", "none"}))
      ->capture_default_str();
  cmd->add_option("--steps", o.steps, "flow steps (default 100 for gho, 150 for gho-iso)")->check(CLI::Range(0, 10000000));
  cmd->add_option("--dt", o.dt, "step in units of the mean edge length^5 (default 0.02)")->check(number_above(0, true));
  cmd->add_option("--gate-rounds", o.gate_rounds,
                  "tet meshes: the interface vertices go to the flow's positions in this many rounds, each move "
                  "stopping short where it would flatten tets (0: straight to them)")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  cmd->add_flag("--features", o.features,
                "after a gho flow, put back the sharp edges of flat faces (planes fitted, vertices snapped to "
                "their edge lines; for machined or off-grid solids, off by default)");
}

void check_flow_options(const FlowOptions& o) {
  if (o.features && o.flow != "gho")
    fail(ErrorKind::InvalidInput, "--features: the feature step follows the gho flow only (--flow " + o.flow + " given)");
}

flow::SmoothInterfacesParams smooth_params(const FlowOptions& o) {
  check_flow_options(o);
  flow::SmoothInterfacesParams p;
  p.flow.flow = flow::parse_flow_kind(o.flow);
  p.flow.steps = o.steps >= 0 ? o.steps : (p.flow.flow == flow::FlowKind::GhoIso ? 150 : 100);
  p.flow.dt = o.dt;
  p.flow.features.enabled = o.features;
  p.gate_rounds = o.gate_rounds;
  return p;
}

flow::SmoothHexInterfacesParams smooth_hex_params(const FlowOptions& o) {
  flow::SmoothHexInterfacesParams p;
  p.flow = smooth_params(o).flow;
  return p;
}

}  // namespace hewmesh::tool
