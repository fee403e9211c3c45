#pragma once
// The generational loop every evolving command runs: step, show progress, checkpoint.

#include <functional>
#include <string>

#include "evovox/core/evolution.h"
#include "progress.h"

namespace evovox::cli {

// Steps `evolution` until it holds `generations` generations, showing each on `progress` with
// status(stats), calling save() every `checkpoint_every` generations and once at the end.
// Returns the wall time of the loop in seconds.
double run_generations(core::Evolution& evolution, int generations, int checkpoint_every, const Progress& progress,
                       const std::function<std::string(const core::GenerationStats&)>& status,
                       const std::function<void()>& save);

}  // namespace evovox::cli
