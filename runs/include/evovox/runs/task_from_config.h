#pragma once
// A run's task rebuilt from its config.json alone, by the "task" the file names: what a worker
// process (another rank, another machine) needs to evaluate phenotypes for that run. Each task
// registers its factory with one line in task_from_config.cpp.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "evovox/core/task.h"

namespace evovox::runs {

// Throws InputError naming `origin` when the config names no known task or is invalid.
std::shared_ptr<core::Task> task_from_config(const nlohmann::json& config, const std::string& origin);
std::shared_ptr<core::Task> task_from_config_file(const std::filesystem::path& config_json);

// The names task_from_config knows.
std::vector<std::string> registered_tasks();

}  // namespace evovox::runs
