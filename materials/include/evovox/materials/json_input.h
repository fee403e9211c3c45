#pragma once
// Reading JSON that a user (or a damaged file) hands the program: one parser entry point with a
// nesting limit and plain messages, and field readers that never wrap or truncate.
//
// The project compiles nlohmann::json with JSON_DIAGNOSTICS, so the library's type and key
// errors carry the JSON pointer of the offending value; describe_json_error() turns them into
// "field '/layers/0/3': type must be number, but is null" without the library's tag.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace evovox {

// Deeper documents are refused before parsing: evovox's own files nest at most 6 levels, and
// the library's recursive destructor overflows the stack on documents hundreds of thousands deep.
inline constexpr std::size_t kMaxJsonDepth = 64;

// Parses one JSON document. Throws InputError naming `origin` for malformed text (with line and
// column), nesting deeper than kMaxJsonDepth, and numbers outside the range of double.
nlohmann::json parse_json_text(const std::string& text, const std::string& origin);
// read_text_file() then parse_json_text().
nlohmann::json read_json_file(const std::filesystem::path& path);

// The library's message without its "[json.exception.…]" tag, the field named when known.
std::string describe_json_error(const nlohmann::json::exception& error);

// An integer in [min, max]: refuses non-integers (2.5, "3", null) and out-of-range values with a
// message naming `where` and the range, instead of the library's silent wrap-around
// (4294967304 read as an int is 8).
std::int64_t json_integer(const nlohmann::json& value, const std::string& where, std::int64_t min, std::int64_t max);
int json_int(const nlohmann::json& value, const std::string& where, int min, int max);
// A finite number in [min, max].
double json_number(const nlohmann::json& value, const std::string& where, double min, double max);

}  // namespace evovox
