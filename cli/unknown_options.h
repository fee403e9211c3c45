#pragma once
// A misspelt long option is reported as such, before CLI11 parses. CLI11 checks for arguments
// it did not expect only after running the validators of the options and positionals it did
// match, so `evovox stats a b --foo bar` said "Directory does not exist: bar" and
// `evovox report run --out page.html` that --html is required, not that --foo or --out is not
// an option of the command.

#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace evovox::cli {

// The message for the first argument after the subcommand that looks like a long option
// ("--name" or "--name=value", before any lone "--") and is not one of that subcommand's,
// with the nearest option names as a suggestion; nothing when every one is known (or no
// subcommand is named: CLI11's own message applies).
std::optional<std::string> unknown_long_option(const CLI::App& app, int argc, const char* const* argv);

// After CLI11 refused arguments it did not expect (`app` parsed, `remaining` its leftovers):
// when the first of them directly follows a flag of the subcommand, as in `evovox simulate
// robot.vxa --json out.json`, the message says that the flag takes no value, with the flag's
// help text; nothing otherwise (CLI11's own message applies).
std::optional<std::string> value_after_flag(const CLI::App& app, int argc, const char* const* argv,
                                            const std::vector<std::string>& remaining);

}  // namespace evovox::cli
