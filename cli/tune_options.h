#pragma once
// The problem's options, shared by `tune` and `profile`.

#include <CLI/CLI.hpp>

#include "evovox/runs/tune_settings.h"

namespace evovox::cli {

void add_problem_options(CLI::App& command, runs::TuneSettings& settings);

}  // namespace evovox::cli
