#pragma once
// A command-line option holding a named enum: CLI11 checks the name against the enum's one
// table of names (core::EnumNames) and the help shows the choices and the default by name.

#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "evovox/core/enum_names.h"

namespace evovox::cli {

template <core::NamedEnum E>
std::vector<std::string> enum_names() {
  std::vector<std::string> names;
  for (const auto& [v, n] : core::EnumNames<E>::pairs) names.emplace_back(n);
  return names;
}

template <core::NamedEnum E>
CLI::Option* add_enum_option(CLI::App& command, const std::string& name, E& value, const std::string& description) {
  return command
      .add_option_function<std::string>(
          name, [&value](const std::string& text) { value = *core::value_of<E>(text); }, description)
      ->check(CLI::IsMember(enum_names<E>()))
      ->type_name("NAME")
      ->default_str(std::string(core::name_of(value)));
}

// The same for a setting that may stay unset (its default then comes from elsewhere, e.g. the
// task); `unset_means` is shown as the default.
template <core::NamedEnum E>
CLI::Option* add_enum_option(CLI::App& command, const std::string& name, std::optional<E>& value,
                             const std::string& description, const std::string& unset_means) {
  return command
      .add_option_function<std::string>(
          name, [&value](const std::string& text) { value = *core::value_of<E>(text); }, description)
      ->check(CLI::IsMember(enum_names<E>()))
      ->type_name("NAME")
      ->default_str(unset_means);
}

}  // namespace evovox::cli
