#include "unknown_options.h"

#include <algorithm>
#include <string_view>
#include <vector>

#include "evovox/runs/nearest_names.h"

namespace evovox::cli {

namespace {

// The subcommand named on the command line and the index of the argument after its name; null
// when the first word is not a subcommand.
std::pair<const CLI::App*, int> named_subcommand(const CLI::App& app, int argc, const char* const* argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view token = argv[i];
    if (token.starts_with("-")) continue;  // the program's own --help, --version
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
      if (sub->check_name(std::string(token))) return {sub, i + 1};
    }
    break;
  }
  return {nullptr, argc};
}

}  // namespace

std::optional<std::string> unknown_long_option(const CLI::App& app, int argc, const char* const* argv) {
  const auto [command, first] = named_subcommand(app, argc, argv);
  if (command == nullptr) return std::nullopt;
  std::vector<std::string> names;
  for (const CLI::Option* option : command->get_options()) {
    for (const std::string& name : option->get_lnames()) names.push_back("--" + name);
  }
  for (int i = first; i < argc; ++i) {
    const std::string_view token = argv[i];
    if (token == "--") break;  // what follows are values, whatever they look like
    if (!token.starts_with("--") || token.size() == 2) continue;
    const std::string name(token.substr(0, token.find('=')));
    if (std::find(names.begin(), names.end(), name) != names.end()) continue;
    return name + " is not an option of `evovox " + command->get_name() + "`" + runs::did_you_mean(name, names) +
           " (all of its options: evovox " + command->get_name() + " --help)";
  }
  return std::nullopt;
}

std::optional<std::string> value_after_flag(const CLI::App& app, int argc, const char* const* argv,
                                            const std::vector<std::string>& remaining) {
  const auto [command, first] = named_subcommand(app, argc, argv);
  if (command == nullptr || remaining.empty()) return std::nullopt;
  for (int i = first; i + 1 < argc; ++i) {
    const std::string_view token = argv[i];
    if (token == "--") break;
    if (!token.starts_with("--") || token.find('=') != std::string_view::npos) continue;
    if (argv[i + 1] != remaining.front()) continue;
    const CLI::Option* option = command->get_option_no_throw(std::string(token));
    if (option == nullptr || option->get_expected_max() != 0) continue;
    return std::string(token) + " takes no value, so '" + remaining.front() + "' was not expected (" +
           std::string(token) + ": " + option->get_description() + "; evovox " + command->get_name() + " --help)";
  }
  return std::nullopt;
}

}  // namespace evovox::cli
