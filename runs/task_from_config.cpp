#include "evovox/runs/task_from_config.h"

#include <functional>
#include <type_traits>
#include <utility>

#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/runs/robot_settings.h"
#include "evovox/runs/tune_settings.h"
#include "evovox/materials/json_input.h"

namespace evovox::runs {
namespace {

using Factory = std::function<std::shared_ptr<core::Task>(const nlohmann::json&, const std::string&)>;

template <typename Settings>
std::shared_ptr<core::Task> build_from(const SettingsTable<Settings>& table, const nlohmann::json& config,
                                       const std::string& origin) {
  Settings settings;
  table.apply(settings, config, origin);
  if constexpr (std::is_same_v<Settings, RobotSettings>) keep_saved_run_semantics(settings, config);
  return build_problem(settings).task;
}

// One line per task.
const std::vector<std::pair<std::string, Factory>>& registry() {
  static const std::vector<std::pair<std::string, Factory>> all = {
      {"resonance", [](const auto& c, const auto& o) { return build_from(tune_settings_table(), c, o); }},
      {"locomotion", [](const auto& c, const auto& o) { return build_from(robot_settings_table(), c, o); }},
      {"cage-reach", [](const auto& c, const auto& o) { return build_from(robot_settings_table(), c, o); }},
      {"cage-move", [](const auto& c, const auto& o) { return build_from(robot_settings_table(), c, o); }},
      {"electro", [](const auto& c, const auto& o) { return build_from(robot_settings_table(), c, o); }},
  };
  return all;
}

}  // namespace

std::vector<std::string> registered_tasks() {
  std::vector<std::string> names;
  for (const auto& [name, factory] : registry()) names.push_back(name);
  return names;
}

std::shared_ptr<core::Task> task_from_config(const nlohmann::json& config, const std::string& origin) {
  std::string known;
  for (const std::string& name : registered_tasks()) known += (known.empty() ? "" : ", ") + name;
  if (!config.is_object() || !config.contains("task") || !config.at("task").is_string()) {
    throw InputError(origin + ": field 'task' is missing (allowed: " + known + ")");
  }
  const std::string task = config.at("task").get<std::string>();
  for (const auto& [name, factory] : registry()) {
    if (name == task) return factory(config, origin);
  }
  throw InputError(origin + ": field 'task' = '" + task + "' (allowed: " + known + ")");
}

std::shared_ptr<core::Task> task_from_config_file(const std::filesystem::path& config_json) {
  return task_from_config(read_json_file(config_json), config_json.string());
}

}  // namespace evovox::runs
