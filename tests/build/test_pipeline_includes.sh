#!/usr/bin/env bash
# The pipeline's place in the layering (cmake/CheckPipelineIncludes.cmake) holds on the tree, and the
# check fails, naming the file, when a pipeline file includes a tools or viewer header (by path, by a
# header name they hold, or the viewer's generated headers) or CLI11.
# Usage: test_pipeline_includes.sh SOURCE_DIR WORK_DIR (cmake wraps its messages: lines are joined before grep)
set -euo pipefail
src=$1 work=$2
rm -rf "$work"; mkdir -p "$work"
check() { cmake -DPIPELINE_DIR="$1" -DSOURCE_DIR="$src" -P "$src/cmake/CheckPipelineIncludes.cmake" > "$work/out.txt" 2>&1; }

check "$src/pipeline" || { cat "$work/out.txt"; echo "FAIL: the tree breaks its own layering"; exit 1; }

expect_refused() {  # name, file relative to pipeline/, line to add, text the error must contain
  local name=$1 file=$2 line=$3 want=$4
  rm -rf "$work/pipeline"; cp -r "$src/pipeline" "$work/pipeline"
  printf '%s\n' "$line" >> "$work/pipeline/$file"
  if check "$work/pipeline"; then echo "FAIL ($name): the check accepted '$line' in $file"; exit 1; fi
  tr -s ' \n' ' ' < "$work/out.txt" | grep -q "$file" || { cat "$work/out.txt"; echo "FAIL ($name): the error does not name $file"; exit 1; }
  tr -s ' \n' ' ' < "$work/out.txt" | grep -q -- "$want" || { cat "$work/out.txt"; echo "FAIL ($name): the error does not say '$want'"; exit 1; }
  echo "ok: $name refused"
}
expect_refused "a tools header by path" src/run_pipeline.cpp '#include "../../tools/hewmesh/terminal.h"' "a path into the tools or the viewer"
expect_refused "a tools header by name" src/hex_stage.cpp '#include "live.h"' "a header of the tools or the viewer"
expect_refused "a viewer header by name" include/hewmesh/pipeline/pictures.h '#include <session.h>' "a header of the tools or the viewer"
expect_refused "the viewer's generated header" src/pictures.cpp '#include <hewmesh/view/shaders.h>' "the viewer's header"
expect_refused "CLI11" src/run_state.cpp '#include <CLI/CLI.hpp>' "command-line parsing belongs to the tools"
echo "pipeline includes: ok"
