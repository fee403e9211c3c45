#pragma once
// Options that the rest of a command leaves unused are refused, not ignored: a user who gives
// --budget to a NEAT run, or --dpi-x to an STL export, asked for something that would not happen.

#include <initializer_list>
#include <string>

#include <CLI/CLI.hpp>

#include "evovox/materials/input_error.h"

namespace evovox::cli {

// When `unused`, the first of `options` given on `command` is refused: "OPTION: why".
inline void refuse_if_given(const CLI::App& command, std::initializer_list<const char*> options, bool unused,
                            const std::string& why) {
  if (!unused) return;
  for (const char* option : options) {
    if (command.count(option) > 0) throw InputError(std::string(option) + ": " + why);
  }
}

}  // namespace evovox::cli
