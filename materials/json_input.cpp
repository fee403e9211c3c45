#include "evovox/materials/json_input.h"

#include <cmath>
#include <limits>

#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"

namespace evovox {
namespace {

// Depth of the deepest array or object, counting only brackets outside strings; stops early.
bool nesting_exceeds(const std::string& text, std::size_t limit, std::size_t* offset) {
  std::size_t depth = 0;
  bool in_string = false, escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > limit) {
        *offset = i;
        return true;
      }
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return false;
}

std::string without_tag(const std::string& what) {
  // "[json.exception.type_error.302] text" -> "text"
  if (!what.empty() && what.front() == '[') {
    const auto close = what.find("] ");
    if (close != std::string::npos) return what.substr(close + 2);
  }
  return what;
}

}  // namespace

nlohmann::json parse_json_text(const std::string& text, const std::string& origin) {
  std::size_t offset = 0;
  if (nesting_exceeds(text, kMaxJsonDepth, &offset)) {
    throw InputError(origin + ": malformed JSON: nested deeper than " + std::to_string(kMaxJsonDepth) +
                     " arrays or objects (at byte " + std::to_string(offset) + ")");
  }
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::out_of_range& e) {
    // The parser's only out_of_range: a number beyond double ("1e400").
    throw InputError(origin + ": malformed JSON: " + without_tag(e.what()) + " (outside the range of double, about 1.8e308)");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(origin + ": malformed JSON: " + without_tag(e.what()));
  }
}

nlohmann::json read_json_file(const std::filesystem::path& path) { return parse_json_text(read_text_file(path), path.string()); }

std::string describe_json_error(const nlohmann::json::exception& error) {
  std::string text = without_tag(error.what());
  // JSON_DIAGNOSTICS puts the pointer of the value first: "(/a/0) type must be ...".
  if (text.size() > 2 && text.front() == '(') {
    const auto close = text.find(") ");
    if (close != std::string::npos) {
      const std::string pointer = text.substr(1, close - 1);
      return "field '" + (pointer.empty() ? std::string("/") : pointer) + "': " + text.substr(close + 2);
    }
  }
  return text;
}

std::int64_t json_integer(const nlohmann::json& value, const std::string& where, std::int64_t min, std::int64_t max) {
  const std::string range = " (allowed: an integer from " + std::to_string(min) + " to " + std::to_string(max) + ")";
  if (!value.is_number_integer()) {
    throw InputError(where + " must be an integer, not " + (value.is_number() ? value.dump() : std::string(value.type_name())) + range);
  }
  if (value.is_number_unsigned()) {
    const auto u = value.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(max) || (min > 0 && u < static_cast<std::uint64_t>(min))) {
      throw InputError(where + " = " + value.dump() + " is out of range" + range);
    }
    return static_cast<std::int64_t>(u);
  }
  const auto v = value.get<std::int64_t>();
  if (v < min || v > max) throw InputError(where + " = " + value.dump() + " is out of range" + range);
  return v;
}

int json_int(const nlohmann::json& value, const std::string& where, int min, int max) {
  return static_cast<int>(json_integer(value, where, min, max));
}

double json_number(const nlohmann::json& value, const std::string& where, double min, double max) {
  if (!value.is_number()) throw InputError(where + " must be a number, not " + std::string(value.type_name()));
  const double v = value.get<double>();
  if (!std::isfinite(v) || v < min || v > max) {
    throw InputError(where + " = " + value.dump() + " is out of range (allowed: " + nlohmann::json(min).dump() + " to " +
                     nlohmann::json(max).dump() + ")");
  }
  return v;
}

}  // namespace evovox
