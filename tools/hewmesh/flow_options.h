// --flow / --steps / --dt of `hewmesh smooth` and `hewmesh mesh`, and the engine parameters they give.
// The smoothing itself and its report are the pipeline's (hewmesh/pipeline/mesh_postprocess.h).
#pragma once
#include <hewmesh/flow/smooth_hex_interfaces.h>
#include <hewmesh/flow/smooth_interfaces.h>

#include <CLI/CLI.hpp>
#include <string>

namespace hewmesh::tool {

// --flow / --steps / --dt / --features as the user gave them; steps < 0 means the paper's count (100, or
// 150 for gho-iso); features: the feature step after a gho flow (flow/sharpen_features.h).
struct FlowOptions {
  std::string flow = "gho";
  int steps = -1;
  double dt = 0.02;
  bool features = false;
  int gate_rounds = flow::SmoothInterfacesParams{}.gate_rounds;  // --gate-rounds (tet meshes)
};

// A validator for a finite number above 0 (strictly) or at least 0: "--dt 0: expected a number > 0".
CLI::Validator number_above(double lowest, bool strictly);

// Adds --flow, --steps, --dt and --features to a subcommand (default_flow shown in the help).
void add_flow_options(CLI::App* cmd, FlowOptions& o, const std::string& default_flow);
// Throws Error(InvalidInput) for a combination the flows do not take (--features without --flow gho);
// called before any work, and again by the two below.
void check_flow_options(const FlowOptions& o);
flow::SmoothInterfacesParams smooth_params(const FlowOptions& o);
flow::SmoothHexInterfacesParams smooth_hex_params(const FlowOptions& o);  // the same flow, for hex meshes

}  // namespace hewmesh::tool
