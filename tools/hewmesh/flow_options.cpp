#include "flow_options.h"

namespace hewmesh::tool {

void add_flow_options(CLI::App* cmd, FlowOptions& o, const std::string& default_flow) {
  o.flow = default_flow;
  cmd->add_option("--flow", o.flow, "interface smoothing: gho (anisotropic), gho-iso (chi = 1), laplace (umbrella, shrinks) or none")
      ->check(CLI::IsMember({"gho", "gho-iso", "laplace", "none"}))
      ->capture_default_str();
  cmd->add_option("--steps", o.steps, "flow steps (default 100 for gho, 150 for gho-iso)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--dt", o.dt, "step in units of the mean edge length^5 (default 0.02)")->check(CLI::PositiveNumber);
}

flow::SmoothInterfacesParams smooth_params(const FlowOptions& o) {
  flow::SmoothInterfacesParams p;
  p.flow.flow = flow::parse_flow_kind(o.flow);
  p.flow.steps = o.steps >= 0 ? o.steps : (p.flow.flow == flow::FlowKind::GhoIso ? 150 : 100);
  p.flow.dt = o.dt;
  return p;
}

flow::SmoothHexInterfacesParams smooth_hex_params(const FlowOptions& o) {
  flow::SmoothHexInterfacesParams p;
  p.flow = smooth_params(o).flow;
  return p;
}

}  // namespace hewmesh::tool
