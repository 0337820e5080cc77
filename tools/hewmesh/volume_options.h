// The options every command that reads a volume takes: --dims, --type, --spacing for headerless raw
// input and --volume for 4D files. Values are parsed by the engine's parsers, so a bad value is one
// clear line and exit code 2.
#pragma once
#include <hewmesh/io/volume_io.h>

#include <CLI/CLI.hpp>

namespace hewmesh::tool {

void add_read_options(CLI::App* cmd, hewmesh::io::ReadOptions& o);

}  // namespace hewmesh::tool
