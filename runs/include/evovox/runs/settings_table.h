#pragma once
// One serializer for the settings of every command: a table of (JSON key, command-line option,
// member) entries gives config.json, --config files (JSON or TOML) and resume, with errors that
// name the file and the field. Enums travel by name (core::EnumNames).

#include <filesystem>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "evovox/materials/input_error.h"

namespace evovox::runs {

// Throws InputError: `key` of `origin` is not one of the settings `known`; names the nearest
// ones (a misspelling) and lists them all.
[[noreturn]] void throw_unknown_setting(const std::string& origin, const std::string& key,
                                        const std::vector<std::string>& known);

template <typename Settings>
struct SettingField {
  std::string key;     // in JSON and TOML files
  std::string option;  // on the command line
  std::function<nlohmann::json(const Settings&)> get;
  std::function<void(Settings&, const nlohmann::json&)> set;
};

// A setting's value of type T; integers are range-checked (the library would wrap 4294967304 to 8
// in an int). The message completes "field 'key' = ...".
template <typename T>
T setting_value(const nlohmann::json& v) {
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    if (!v.is_number_integer()) {
      if (v.is_number()) throw InputError(v.dump() + " is not an integer");
      return v.template get<T>();  // the caller names the wrong type
    }
    const bool fits = v.is_number_unsigned()
                          ? v.template get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max())
                          : v.template get<std::int64_t>() >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
                                v.template get<std::int64_t>() <= static_cast<std::int64_t>(std::numeric_limits<T>::max());
    if (!fits) {
      throw InputError(v.dump() + " is out of range (allowed: an integer from " + std::to_string(std::numeric_limits<T>::min()) +
                       " to " + std::to_string(std::numeric_limits<T>::max()) + ")");
    }
  }
  return v.template get<T>();
}

template <typename Settings, typename T>
SettingField<Settings> setting(std::string key, std::string option, T Settings::*member) {
  return {std::move(key), std::move(option), [member](const Settings& s) { return nlohmann::json(s.*member); },
          [member](Settings& s, const nlohmann::json& v) { s.*member = setting_value<T>(v); }};
}

// An optional value: null in JSON when absent.
template <typename Settings, typename T>
SettingField<Settings> optional_setting(std::string key, std::string option, std::optional<T> Settings::*member) {
  return {std::move(key), std::move(option),
          [member](const Settings& s) { return (s.*member) ? nlohmann::json(*(s.*member)) : nlohmann::json(nullptr); },
          [member](Settings& s, const nlohmann::json& v) {
            if (v.is_null()) {
              s.*member = std::nullopt;
            } else {
              s.*member = setting_value<T>(v);
            }
          }};
}

// A JSON object of settings from a .json file, or from a .toml file (key = value) whose values
// take the JSON type of the same key in `defaults`. Throws InputError naming the file.
nlohmann::json read_settings_object(const std::filesystem::path& path, const nlohmann::json& defaults);

template <typename Settings>
class SettingsTable {
 public:
  explicit SettingsTable(std::vector<SettingField<Settings>> fields) : fields_(std::move(fields)) {}

  // The command-line option of every setting (those that have one).
  std::vector<std::string> options() const {
    std::vector<std::string> all;
    for (const auto& f : fields_) {
      if (!f.option.empty()) all.push_back(f.option);
    }
    return all;
  }

  nlohmann::json to_json(const Settings& settings) const {
    nlohmann::json doc = nlohmann::json::object();
    for (const auto& f : fields_) doc[f.key] = f.get(settings);
    return doc;
  }

  // Sets every key of `object` in `settings`, except those whose option `given(option)` says the
  // command line set. Unknown keys and wrong types or names are InputErrors naming `origin`.
  void apply(Settings& settings, const nlohmann::json& object, const std::string& origin,
             const std::function<bool(const std::string& option)>& given = {}) const {
    for (const auto& [key, value] : object.items()) {
      const SettingField<Settings>& f = find(key, origin);
      if (given && given(f.option)) continue;
      try {
        f.set(settings, value);
      } catch (const nlohmann::json::exception&) {
        throw InputError(origin + ": field '" + key + "' has the wrong type (" + std::string(value.type_name()) + ")");
      } catch (const InputError& e) {  // a name outside an enum's table
        throw InputError(origin + ": field '" + key + "' = " + e.what());
      }
    }
  }

  // Every setting of the file (JSON or TOML) into `settings`, except those `given` names.
  void apply_file(Settings& settings, const std::filesystem::path& path,
                  const std::function<bool(const std::string& option)>& given = {}) const {
    apply(settings, read_settings_object(path, to_json(Settings{})), path.string(), given);
  }

  // `base` with every setting of the file.
  Settings from_file(const std::filesystem::path& path, Settings base) const {
    apply_file(base, path);
    return base;
  }

 private:
  const SettingField<Settings>& find(const std::string& key, const std::string& origin) const {
    for (const auto& f : fields_) {
      if (f.key == key) return f;
    }
    std::vector<std::string> names;
    for (const auto& f : fields_) names.push_back(f.key);
    throw_unknown_setting(origin, key, names);
  }

  std::vector<SettingField<Settings>> fields_;
};

}  // namespace evovox::runs
