#include "generation_loop.h"

#include <chrono>

namespace evovox::cli {

double run_generations(core::Evolution& evolution, int generations, int checkpoint_every, const Progress& progress,
                       const std::function<std::string(const core::GenerationStats&)>& status,
                       const std::function<void()>& save) {
  const auto start = std::chrono::steady_clock::now();
  while (evolution.generation() < generations) {
    const core::GenerationStats& stats = evolution.step();
    progress.update(stats.generation + 1, status(stats));
    if (evolution.generation() % checkpoint_every == 0) save();
  }
  save();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace evovox::cli
