#include "generation_loop.h"

#include <chrono>

namespace evovox::cli {

double run_generations(optimize::Evolution& evolution, int generations, int checkpoint_every, const Progress& progress,
                       const std::function<std::string(const optimize::GenerationStats&)>& status,
                       const std::function<void()>& save) {
  const auto start = std::chrono::steady_clock::now();
  while (evolution.generation() < generations) {
    const optimize::GenerationStats& stats = evolution.step();
    progress.update(stats.generation + 1, status(stats));
    if (evolution.generation() % checkpoint_every == 0) save();
  }
  save();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace evovox::cli
