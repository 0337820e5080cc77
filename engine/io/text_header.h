// Internal to engine/io: small strict parsers for the text headers of NRRD and MetaImage.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hewmesh::io::detail {

std::string_view trim(std::string_view s);
std::string to_lower(std::string_view s);
// Splits on spaces/tabs, dropping empty pieces.
std::vector<std::string> split_ws(std::string_view s);
// Whole-string numbers (no trailing garbage); nullopt when malformed.
std::optional<int64_t> parse_int(std::string_view s);
std::optional<double> parse_double(std::string_view s);  // accepts nan/inf spellings
// Formats a double so that it reads back bit-identical.
std::string format_double(double v);

}  // namespace hewmesh::io::detail
