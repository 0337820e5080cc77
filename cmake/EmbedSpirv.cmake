# Script mode: turn a SPIR-V binary into a C++ source with a uint32_t array.
#   cmake -DSPV=in.spv -DOUT=out.cpp -DNAME=reduce_stats -P EmbedSpirv.cmake
file(READ "${SPV}" hex HEX)
string(LENGTH "${hex}" nhex)
math(EXPR rem "${nhex} % 8")
if(NOT rem EQUAL 0 OR nhex EQUAL 0)
  message(FATAL_ERROR "${SPV}: not a SPIR-V word stream (${nhex} hex digits)")
endif()
# SPIR-V words are little-endian in the file: bytes b0 b1 b2 b3 -> 0xb3b2b1b0.
string(REGEX REPLACE "([0-9a-f][0-9a-f])([0-9a-f][0-9a-f])([0-9a-f][0-9a-f])([0-9a-f][0-9a-f])"
       "0x\\4\\3\\2\\1u," words "${hex}")
string(REGEX REPLACE "((0x[0-9a-f]+u,){8})" "\\1\n" words "${words}")
file(WRITE "${OUT}.tmp"
"// Generated from ${SPV} by cmake/EmbedSpirv.cmake. Do not edit.\n#include <cstdint>\n#include <cstddef>\nnamespace hewmesh::shaders::detail {\nextern const uint32_t spv_${NAME}[];\nextern const std::size_t spv_${NAME}_words;\nconst uint32_t spv_${NAME}[] = {\n${words}\n};\nconst std::size_t spv_${NAME}_words = sizeof(spv_${NAME}) / sizeof(uint32_t);\n}\n")
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUT}.tmp")
