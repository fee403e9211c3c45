#pragma once
// The records every evolving command writes into its run directory, built from the task's
// description so that they name each objective: generations.csv (one row a generation),
// summary.json (how the run went and its best individual) and best.json (the best individual).
// `evovox stats` and every later report read them by these names.

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "evovox/core/evolution.h"
#include "evovox/core/task.h"

namespace evovox::core {

// Columns: generation, best_fitness, median_fitness, species, best_ever_fitness, evaluations,
// cache_hits, then best_<objective> for the best individual ever seen and
// generation_best_<objective> for the generation's best, in the description's order.
std::string generations_csv(const TaskDescription& task, const std::vector<GenerationStats>& history);

// What a run was asked and what it used, for summary.json.
struct RunIdentity {
  long seed = 0;
  int generations = 0;
  int population = 0;
  std::string selection;
  std::string encoding;
  int workers = 1;
  double wall_seconds = 0.0;  // of this session
};

// summary.json: the task and its quantities, the run's identity, the best individual's fitness,
// generation and best_<objective> values with the task's report, final_generation (the last
// generation's best, when it was evaluated), and the work done. Needs a best individual.
nlohmann::json run_summary(const Task& task, const Evolution& evolution, const RunIdentity& run);

// summary.json of a run that ends in one design instead of a last generation (the gradient
// methods): task, quantities, best_fitness, best_<objective>, best_measurements and the task's
// report as in run_summary, final_generation the same design, then every field of `run` (what
// was asked and used, how it ended). `best` must be valid.
nlohmann::json design_summary(const Task& task, const Evaluation& best, const nlohmann::json& run);

// best.json without the layout: generation, fitness, objectives and measurements by name, the
// task's report and the genome.
nlohmann::json best_record(const Task& task, const BestIndividual& best);

}  // namespace evovox::core
