#pragma once
// Inputs several commands read the same way: a run's checkpoint, and a voxel layout that may
// come as a layout JSON or as a VoxCad file with its own palette and environment.

#include <filesystem>
#include <optional>
#include <string>

#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"
#include "evovox/materials/vxa.h"
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "evovox/core/evolution.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"
#include "evovox/runs/settings_table.h"

namespace evovox::cli {

// The settings an evolving command runs with. With --resume (settings.resume_dir), the run's
// saved config.json: only how the run is shown and executed may change (quiet, threads,
// --max-memory, which never change a result), and --generations may extend a finished run (the
// result equals one run for the larger count). Otherwise --config's settings wherever the command line gave none.
// Returns whether the run resumes.
template <typename Settings>
bool settings_for_run(const runs::SettingsTable<Settings>& table, Settings& settings, const CLI::App& command) {
  if (settings.resume_dir.empty()) {
    if (!settings.config_file.empty()) {
      table.apply_file(settings, settings.config_file,
                       [&](const std::string& option) { return !option.empty() && command.count(option) > 0; });
    }
    return false;
  }
  const std::filesystem::path config = std::filesystem::path(settings.resume_dir) / "config.json";
  if (!std::filesystem::exists(config)) {
    throw InputError(config.string() + ": no run to resume here (config.json missing)");
  }
  // Any other setting would be ignored: the run continues as it was started.
  for (const std::string& option : table.options()) {
    if (option == "--generations" || option == "--threads" || option == "--max-memory") continue;
    if (command.count(option) > 0) {
      throw InputError(option + ": a resumed run keeps the settings it was started with (" + config.string() +
                       "); with --resume only --generations (to extend it), --threads, --max-memory and --quiet may be given");
    }
  }
  for (const char* option : {"--config", "--out"}) {
    if (command.count(option) > 0) {
      throw InputError(std::string(option) + ": a resumed run keeps its settings and directory (" + config.string() + ")");
    }
  }
  Settings saved = table.from_file(config, Settings{});
  saved.quiet = settings.quiet;
  saved.threads = settings.threads;
  // How much memory the run may take never changes its result either.
  if constexpr (requires { settings.max_memory_gib; }) {
    if (command.count("--max-memory") > 0) saved.max_memory_gib = settings.max_memory_gib;
  }
  if (command.count("--generations") > 0) saved.generations = settings.generations;
  saved.resume_dir = settings.resume_dir;
  saved.out = settings.resume_dir;
  settings = saved;
  return true;
}

// Where a run's settings came from, for messages: the resumed run's config.json, the --config
// file, or empty (the command line only).
template <typename Settings>
std::string settings_origin(const Settings& settings) {
  if (!settings.resume_dir.empty()) return (std::filesystem::path(settings.resume_dir) / "config.json").string();
  return settings.config_file;
}

// Whether `message` already begins by naming `origin` or another file beside it (a resumed run's
// checkpoint.json beside its config.json): such a message says where it comes from, and a second
// file name in front would point at the wrong one.
bool names_origin_or_a_file_beside_it(const std::string& message, const std::string& origin);

// build(), with an InputError about a setting (or a computation's failure) prefixed by the
// settings file it may come from: the checks run once the file and the command line are merged,
// when a value's source is no longer known (option checks have already refused bad
// command-line values).
template <typename Build>
auto with_settings_origin(const std::string& origin, Build&& build) -> decltype(build()) {
  try {
    return build();
  } catch (const InputError& e) {
    const std::string what = e.what();
    if (origin.empty() || names_origin_or_a_file_beside_it(what, origin)) throw;
    throw InputError(origin + ": " + what);
  } catch (const std::runtime_error& e) {  // a computation that failed on these settings: name them too
    const std::string what = e.what();
    if (origin.empty() || names_origin_or_a_file_beside_it(what, origin)) throw;
    throw std::runtime_error(origin + ": " + what);
  }
}

// A run's checkpoint file as a JSON object; InputError naming the file when it is not one
// ("corrupt checkpoint").
nlohmann::json read_checkpoint_json(const std::filesystem::path& checkpoint);

// restore(): a JSON type or key error the engine's own checks did not name becomes an InputError
// naming the checkpoint and the field (its JSON pointer).
template <typename Restore>
void with_checkpoint_context(const std::filesystem::path& checkpoint, Restore&& restore) {
  try {
    restore();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(checkpoint.string() + ": corrupt checkpoint: " + describe_json_error(e));
  }
}

// Restores `evolution` from `checkpoint`. Throws InputError naming the file and the field when it
// is not valid JSON, the engine's restore() rejects it, or a recorded evaluation does not fit
// `task` (its objectives and measurements).
void restore_checkpoint(core::Evolution& evolution, const core::TaskDescription& task,
                        const std::filesystem::path& checkpoint, bool quiet);

// A resumed run asked for fewer generations than it has finished: refused (the result of a
// shorter run cannot be recovered from a longer one's checkpoint).
void refuse_fewer_generations(const core::Evolution& evolution, int generations, const std::filesystem::path& checkpoint);

struct LoadedLayout {
  VoxelLayout layout;
  MaterialLibrary library;
  std::optional<VxaEnvironment> environment;  // from a .vxa file
};

// A layout JSON or a .vxa/.vxc file. The library the file records (a layout's "materials", a
// VoxCad palette) is used unless `override_materials` is set; then, or when a layout records
// none, `materials` (a built-in name or file).
LoadedLayout load_layout_or_vxa(const std::string& path, const std::string& materials, bool override_materials);

}  // namespace evovox::cli
