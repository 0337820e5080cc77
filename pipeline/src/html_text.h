// Private to the report writer: HTML escaping and the number formats report.html uses (counts with
// thin-space thousands, seconds, percentages, degrees, sensible digits).
#pragma once
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <string_view>

namespace hewmesh::pipeline::html {

// &, <, >, " and ' as entities.
std::string escape(std::string_view s);

// 2175023 -> "2 175 023" (narrow no-break spaces, so a count never breaks across lines).
std::string count(int64_t n);

// v with `significant` significant digits, but no exponent and no more than `max_decimals` decimals:
// fixed(21.0702, 4) = "21.07", fixed(0.31426, 3) = "0.314", fixed(926364.66, 4) = "926 365".
std::string fixed(double v, int significant = 3, int max_decimals = 6);

// v with at most max_decimals decimals and no trailing zeros: trimmed(20) = "20", trimmed(0.3) = "0.3",
// trimmed(1.5) = "1.5" (bounds, spacings).
std::string trimmed(double v, int max_decimals = 3);

// Seconds for a person: "< 0.01 s", "0.02 s", "2.59 s", "38.9 s", "2 min 5 s" (no-break spaces).
std::string seconds(double s);

// A percentage with a sign: percent(-0.6017) = "−0.60%" (the argument is already in percent).
std::string signed_percent(double percent, int decimals = 2);

// A JSON value as plain text for a details table: numbers by fixed(), booleans yes/no, strings as they
// are, arrays of scalars as a comma list (at most `max_items`, then "… (n values)"), pairs of numbers as
// "a / b"; null as "–". Objects are not scalars: the caller makes a nested table of them.
std::string value(const nlohmann::json& v, std::size_t max_items = 12);

// "#rrggbb" of an 8-bit colour.
std::string hex_colour(int r, int g, int b);

}  // namespace hewmesh::pipeline::html
