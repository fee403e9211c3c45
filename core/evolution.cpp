#include "evovox/core/evolution.h"

#include <algorithm>
#include <cassert>
#include <limits>

#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"

namespace evovox::core {

bool run_size_is_valid(int generations, int population, std::string* error) {
  if (generations < 1 || generations > kMaxGenerations) {
    if (error) {
      *error = "generations = " + std::to_string(generations) + " is outside the allowed range 1.." +
               std::to_string(kMaxGenerations);
    }
    return false;
  }
  if (population < 2 || population > kMaxPopulation) {
    if (error) {
      *error = "population = " + std::to_string(population) + " is outside the allowed range 2.." +
               std::to_string(kMaxPopulation);
    }
    return false;
  }
  return true;
}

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
  stats.evaluations = solves_offset_ + solves;
  stats.cache_hits = hits_offset_ + hits;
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

void Evolution::check_restored_against(const TaskDescription& task, const std::string& origin) const {
  const std::size_t objectives = task.objectives.size(), measurements = task.measurements.size();
  const auto check = [&](std::size_t size, std::size_t expected, bool may_be_empty, const std::string& pointer) {
    if (size == expected || (may_be_empty && size == 0)) return;
    throw InputError(origin + ": field '" + pointer + "' holds " + std::to_string(size) + " values but the " + task.name +
                     " task of this run's config.json has " + std::to_string(expected) +
                     " (the checkpoint belongs to another configuration)");
  };
  for (std::size_t k = 0; k < history_.size(); ++k) {
    const GenerationStats& s = history_[k];
    const std::string at = "/history/" + std::to_string(k);
    check(s.best_objectives.size(), objectives, true, at + "/best_objectives");
    check(s.best_measurements.size(), measurements, true, at + "/best_measurements");
    check(s.best_ever_objectives.size(), objectives, true, at + "/best_ever_objectives");
  }
  if (best_) {
    check(best_->evaluation.objectives.size(), objectives, false, "/best/objectives");
    check(best_->evaluation.measurements.size(), measurements, false, "/best/measurements");
  }
}

void Evolution::restore_history_and_best(const nlohmann::json& doc, int generations, const std::string& origin, long solves,
                                         long hits) {
  const auto field = [&](const std::string& pointer) { return origin + ": field '" + pointer + "'"; };
  const double kHuge = std::numeric_limits<double>::max();
  const auto numbers = [&](const nlohmann::json& list, const std::string& pointer) {
    if (!list.is_array()) throw InputError(field(pointer) + " must be an array of numbers");
    std::vector<double> values;
    for (std::size_t i = 0; i < list.size(); ++i) {
      values.push_back(json_number(list[i], field(pointer + "/" + std::to_string(i)), -kHuge, kHuge));
    }
    return values;
  };
  try {
    history_.clear();
    const auto& history = doc.at("history");
    if (!history.is_array()) throw InputError(field("/history") + " must be an array");
    if (history.size() != static_cast<std::size_t>(generations)) {
      throw InputError(field("/history") + " holds " + std::to_string(history.size()) +
                       " generations but the engine has evaluated " + std::to_string(generations));
    }
    long evaluations = 0;
    for (std::size_t k = 0; k < history.size(); ++k) {
      const auto& h = history[k];
      const std::string at = "/history/" + std::to_string(k);
      GenerationStats s;
      s.generation = json_int(h.at("generation"), field(at + "/generation"), static_cast<int>(k), static_cast<int>(k));
      s.best_fitness = json_number(h.at("best_fitness"), field(at + "/best_fitness"), 0.0, kHuge);
      s.median_fitness = json_number(h.at("median_fitness"), field(at + "/median_fitness"), 0.0, kHuge);
      s.species = json_int(h.at("species"), field(at + "/species"), 0, kMaxPopulation);
      // Absent from checkpoints written before evovox recorded them.
      if (h.contains("best_objectives")) s.best_objectives = numbers(h.at("best_objectives"), at + "/best_objectives");
      if (h.contains("best_measurements")) s.best_measurements = numbers(h.at("best_measurements"), at + "/best_measurements");
      s.best_ever_fitness = json_number(h.at("best_ever_fitness"), field(at + "/best_ever_fitness"), 0.0, kHuge);
      s.best_ever_objectives = numbers(h.at("best_ever_objectives"), at + "/best_ever_objectives");
      // Counts never decrease from one generation to the next.
      s.evaluations = static_cast<long>(
          json_integer(h.at("evaluations"), field(at + "/evaluations"), evaluations, std::numeric_limits<long>::max()));
      s.cache_hits = static_cast<long>(json_integer(h.at("cache_hits"), field(at + "/cache_hits"), 0, std::numeric_limits<long>::max()));
      evaluations = s.evaluations;
      history_.push_back(std::move(s));
    }
    solves_offset_ = history_.empty() ? -solves : history_.back().evaluations - solves;
    hits_offset_ = history_.empty() ? -hits : history_.back().cache_hits - hits;
    best_.reset();
    generation_best_.reset();  // not in checkpoints
    if (doc.contains("best")) {
      const auto& b = doc.at("best");
      if (generations == 0) throw InputError(field("/best") + ": a best individual before any generation was evaluated");
      BestIndividual best;
      best.genome = b.at("genome");
      best.generation = json_int(b.at("generation"), field("/best/generation"), 0, generations - 1);
      best.evaluation.fitness = json_number(b.at("fitness"), field("/best/fitness"), 0.0, kHuge);
      best.evaluation.objectives = numbers(b.at("objectives"), "/best/objectives");
      best.evaluation.measurements = numbers(b.at("measurements"), "/best/measurements");
      best.evaluation.valid = true;
      best.evaluation.status = "ok";
      best_ = std::move(best);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(origin + ": corrupt checkpoint: " + describe_json_error(e));
  }
}

}  // namespace evovox::core
