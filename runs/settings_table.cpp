#include "evovox/runs/settings_table.h"

#include <sstream>

#include <CLI/CLI.hpp>

#include "evovox/materials/atomic_file.h"
#include "evovox/materials/json_input.h"
#include "evovox/runs/nearest_names.h"

namespace evovox::runs {
namespace {

using nlohmann::json;

json optional_literal(const std::string& text) {
  std::size_t used = 0;
  try {
    const long integer = std::stol(text, &used);
    if (used == text.size()) return integer;
  } catch (const std::logic_error&) {
  }
  try {
    const double number = std::stod(text, &used);
    if (used == text.size()) return number;
  } catch (const std::logic_error&) {
  }
  return text;
}

// TOML through CLI11's parser; each value takes the type of the setting's default.
json read_toml_object(const std::filesystem::path& path, const json& defaults) {
  std::vector<CLI::ConfigItem> items;
  // Read by evovox first: regular files only, with the size limit (CLI11 would read a FIFO or
  // /dev/zero until memory runs out).
  std::istringstream text(read_text_file(path));
  try {
    items = CLI::ConfigTOML().from_config(text);
  } catch (const CLI::Error& e) {
    throw InputError(path.string() + ": malformed TOML: " + e.what());
  }
  json doc = json::object();
  for (const CLI::ConfigItem& item : items) {
    if (item.name == "++" || item.name == "--") continue;  // section markers
    const std::string key = item.fullname();
    if (!defaults.contains(key)) {
      std::vector<std::string> names;
      for (const auto& [k, v] : defaults.items()) names.push_back(k);
      throw_unknown_setting(path.string(), key, names);
    }
    const json& kind = defaults.at(key);
    try {
      if (kind.is_array()) {
        doc[key] = item.inputs;
      } else if (item.inputs.size() != 1) {
        throw InputError(path.string() + ": setting '" + key + "' takes one value");
      } else if (kind.is_boolean()) {
        const std::string& v = item.inputs[0];
        if (v != "true" && v != "false") throw std::invalid_argument("not a boolean");
        doc[key] = v == "true";
      } else if (kind.is_number_integer()) {
        std::size_t used = 0;
        doc[key] = std::stol(item.inputs[0], &used);
        if (used != item.inputs[0].size()) throw std::invalid_argument("trailing characters");
      } else if (kind.is_number()) {
        std::size_t used = 0;
        doc[key] = std::stod(item.inputs[0], &used);
        if (used != item.inputs[0].size()) throw std::invalid_argument("trailing characters");
      } else if (kind.is_null()) {
        // An optional setting, absent by default: its literal says its type (an integer, another
        // number, or text); the setting then refuses a type it does not take, naming the field.
        doc[key] = optional_literal(item.inputs[0]);
      } else {
        doc[key] = item.inputs[0];
      }
    } catch (const std::logic_error&) {
      throw InputError(path.string() + ": setting '" + key + "' = '" + item.inputs[0] + "' is not a " +
                       (kind.is_boolean() ? "boolean (true, false)" : "number"));
    }
  }
  return doc;
}

}  // namespace

json read_settings_object(const std::filesystem::path& path, const json& defaults) {
  if (path.extension() == ".toml") return read_toml_object(path, defaults);
  const json doc = read_json_file(path);
  if (!doc.is_object()) throw InputError(path.string() + ": the top level must be a JSON object of settings");
  return doc;
}

void throw_unknown_setting(const std::string& origin, const std::string& key, const std::vector<std::string>& known) {
  std::string list;
  for (const std::string& name : known) list += (list.empty() ? "" : ", ") + name;
  throw InputError(origin + ": unknown setting '" + key + "'" + did_you_mean(key, known) + " (known: " + list + ")");
}

}  // namespace evovox::runs
