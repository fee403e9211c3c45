#include "evovox/core/evolution.h"

#include <algorithm>
#include <cassert>

#include "evovox/materials/input_error.h"

namespace evovox::core {

void Evolution::append_stats(int generation, const std::vector<Evaluation>& evaluations, int species, long solves,
                             long hits) {
  GenerationStats stats;
  stats.generation = generation;
  std::vector<double> fitness;
  for (const Evaluation& e : evaluations) fitness.push_back(e.valid ? e.fitness : 0.0);
  if (generation_best_) {
    assert(generation_best_->generation == generation && "update_best must run first");
    stats.best_objectives = generation_best_->evaluation.objectives;
    stats.best_measurements = generation_best_->evaluation.measurements;
  }
  std::sort(fitness.begin(), fitness.end());
  const std::size_t n = fitness.size();
  stats.best_fitness = fitness.back();
  stats.median_fitness = n % 2 == 1 ? fitness[n / 2] : 0.5 * (fitness[n / 2 - 1] + fitness[n / 2]);
  stats.species = species;
  if (best_) {
    stats.best_ever_fitness = best_->evaluation.fitness;
    stats.best_ever_objectives = best_->evaluation.objectives;
  }
  stats.evaluations = solves;
  stats.cache_hits = hits;
  history_.push_back(stats);
}

nlohmann::json Evolution::history_and_best_json() const {
  nlohmann::json doc;
  doc["history"] = nlohmann::json::array();
  for (const GenerationStats& s : history_) {
    doc["history"].push_back({{"generation", s.generation},
                              {"best_fitness", s.best_fitness},
                              {"median_fitness", s.median_fitness},
                              {"species", s.species},
                              {"best_objectives", s.best_objectives},
                              {"best_measurements", s.best_measurements},
                              {"best_ever_fitness", s.best_ever_fitness},
                              {"best_ever_objectives", s.best_ever_objectives},
                              {"evaluations", s.evaluations},
                              {"cache_hits", s.cache_hits}});
  }
  if (best_) {
    doc["best"] = {{"genome", best_->genome},
                   {"generation", best_->generation},
                   {"fitness", best_->evaluation.fitness},
                   {"objectives", best_->evaluation.objectives},
                   {"measurements", best_->evaluation.measurements}};
  }
  return doc;
}

void Evolution::restore_history_and_best(const nlohmann::json& doc, const std::string& origin) {
  try {
    history_.clear();
    for (const auto& h : doc.at("history")) {
      GenerationStats s;
      s.generation = h.at("generation").get<int>();
      s.best_fitness = h.at("best_fitness").get<double>();
      s.median_fitness = h.at("median_fitness").get<double>();
      s.species = h.at("species").get<int>();
      // Absent from checkpoints written before evovox recorded them.
      if (h.contains("best_objectives")) s.best_objectives = h.at("best_objectives").get<std::vector<double>>();
      if (h.contains("best_measurements")) s.best_measurements = h.at("best_measurements").get<std::vector<double>>();
      s.best_ever_fitness = h.at("best_ever_fitness").get<double>();
      s.best_ever_objectives = h.at("best_ever_objectives").get<std::vector<double>>();
      s.evaluations = h.at("evaluations").get<long>();
      s.cache_hits = h.at("cache_hits").get<long>();
      history_.push_back(s);
    }
    best_.reset();
    generation_best_.reset();  // not in checkpoints
    if (doc.contains("best")) {
      const auto& b = doc.at("best");
      BestIndividual best;
      best.genome = b.at("genome");
      best.generation = b.at("generation").get<int>();
      best.evaluation.fitness = b.at("fitness").get<double>();
      best.evaluation.objectives = b.at("objectives").get<std::vector<double>>();
      best.evaluation.measurements = b.at("measurements").get<std::vector<double>>();
      best.evaluation.valid = true;
      best.evaluation.status = "ok";
      best_ = std::move(best);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(origin + ": corrupt checkpoint: " + e.what());
  }
}

}  // namespace evovox::core
