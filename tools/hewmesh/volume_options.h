// The options every command that reads a volume takes: --dims, --type, --spacing for headerless raw
// input and --volume for 4D files; and those of commands that write one as OME-Zarr. Values are parsed by the engine's parsers, so a bad value is one
// clear line and exit code 2.
#pragma once
#include <hewmesh/io/volume_io.h>

#include <CLI/CLI.hpp>

namespace hewmesh::tool {

void add_read_options(CLI::App* cmd, hewmesh::io::ReadOptions& o);

// The options of commands that write a volume: --chunks, --compressor and --pyramid-levels for .zarr output.
void add_write_options(CLI::App* cmd, hewmesh::io::WriteOptions& o);

// --memory-limit SIZE: bytes, or a number with K, M, G or T (powers of 1024; a trailing B or iB allowed).
// Throws Error(InvalidInput) naming --memory-limit.
uint64_t parse_memory_size(const std::string& text);

}  // namespace hewmesh::tool
