#pragma once
// Enums named once. An enum E gets its names by specialising EnumNames<E> with a `pairs` array;
// from that one table come parsing with an error that lists the choices, the map CLI11's
// CheckedTransformer takes, and nlohmann JSON conversion that refuses unknown names (nlohmann's
// own enum macro would silently map them to the first value).

#include <array>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

#include "evovox/materials/input_error.h"

namespace evovox::core {

template <typename E>
struct EnumNames;  // static constexpr std::array<std::pair<E, std::string_view>, N> pairs;

template <typename E>
concept NamedEnum = std::is_enum_v<E> && requires { EnumNames<E>::pairs; };

template <NamedEnum E>
std::string_view name_of(E value) {
  for (const auto& [v, name] : EnumNames<E>::pairs) {
    if (v == value) return name;
  }
  return "?";  // unreachable for values of the table
}

template <NamedEnum E>
std::optional<E> value_of(std::string_view name) {
  for (const auto& [v, n] : EnumNames<E>::pairs) {
    if (n == name) return v;
  }
  return std::nullopt;
}

// "a, b, c": the allowed names, for messages and help texts.
template <NamedEnum E>
std::string choices() {
  std::string text;
  for (const auto& [v, name] : EnumNames<E>::pairs) text += (text.empty() ? "" : ", ") + std::string(name);
  return text;
}

// Throws InputError "FIELD = 'TEXT' (allowed: ...)" for an unknown name.
template <NamedEnum E>
E parse_enum(const std::string& text, const std::string& field) {
  if (const std::optional<E> v = value_of<E>(text)) return *v;
  throw InputError(field + " = '" + text + "' (allowed: " + choices<E>() + ")");
}

// For CLI::CheckedTransformer.
template <NamedEnum E>
std::map<std::string, E> name_map() {
  std::map<std::string, E> map;
  for (const auto& [v, name] : EnumNames<E>::pairs) map.emplace(std::string(name), v);
  return map;
}

}  // namespace evovox::core

template <evovox::core::NamedEnum E>
struct nlohmann::adl_serializer<E> {
  static void to_json(nlohmann::json& j, E value) { j = std::string(evovox::core::name_of(value)); }
  // An unknown name throws InputError "'NAME' (allowed: ...)"; a reader adds where it stood.
  static void from_json(const nlohmann::json& j, E& value) {
    const std::string name = j.is_string() ? j.get<std::string>() : j.dump();
    const std::optional<E> v = j.is_string() ? evovox::core::value_of<E>(name) : std::nullopt;
    if (!v) throw evovox::InputError("'" + name + "' (allowed: " + evovox::core::choices<E>() + ")");
    value = *v;
  }
};
