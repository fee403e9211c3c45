#include "unknown_options.h"

#include <algorithm>
#include <string_view>
#include <vector>

#include "evovox/runs/nearest_names.h"

namespace evovox::cli {

std::optional<std::string> unknown_long_option(const CLI::App& app, int argc, const char* const* argv) {
  const CLI::App* command = nullptr;
  int first = argc;
  for (int i = 1; i < argc; ++i) {
    const std::string_view token = argv[i];
    if (token.starts_with("-")) continue;  // the program's own --help, --version
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
      if (sub->check_name(std::string(token))) command = sub;
    }
    first = i + 1;
    break;
  }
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

}  // namespace evovox::cli
