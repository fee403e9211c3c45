#include "evovox/core/run_files.h"

#include <cassert>
#include <sstream>

namespace evovox::core {

using nlohmann::json;

std::string generations_csv(const TaskDescription& task, const std::vector<GenerationStats>& history) {
  std::ostringstream out;
  out << "generation,best_fitness,median_fitness,species,best_ever_fitness,evaluations,cache_hits";
  for (const Quantity& q : task.objectives) out << ",best_" << q.name;
  for (const Quantity& q : task.objectives) out << ",generation_best_" << q.name;
  out << "\n";
  out.precision(10);
  const std::size_t n = task.objectives.size();
  // A generation without a valid individual leaves its objective cells empty.
  const auto cells = [&](const std::vector<double>& values) {
    for (std::size_t i = 0; i < n; ++i) {
      out << ",";
      if (i < values.size()) out << values[i];
    }
  };
  for (const GenerationStats& s : history) {
    out << s.generation << "," << s.best_fitness << "," << s.median_fitness << "," << s.species << ","
        << s.best_ever_fitness << "," << s.evaluations << "," << s.cache_hits;
    cells(s.best_ever_objectives);
    cells(s.best_objectives);
    out << "\n";
  }
  return out.str();
}

namespace {

json merged(json doc, const json& report) {
  for (const auto& [key, value] : report.items()) doc[key] = value;
  return doc;
}

}  // namespace

json best_record(const Task& task, const BestIndividual& best) {
  const TaskDescription& d = task.description();
  json doc{{"generation", best.generation},
           {"fitness", best.evaluation.fitness},
           {"objectives", named_values(d.objectives, best.evaluation.objectives)},
           {"measurements", named_values(d.measurements, best.evaluation.measurements)}};
  doc = merged(std::move(doc), task.report(best.evaluation));
  doc["genome"] = best.genome;
  return doc;
}

json run_summary(const Task& task, const Evolution& evolution, const RunIdentity& run) {
  assert(evolution.best() && !evolution.history().empty() && "a summary needs a best individual");
  const TaskDescription& d = task.description();
  const BestIndividual& best = *evolution.best();
  json summary{{"task", d.name},
               {"objectives", d.objectives},
               {"measurements", d.measurements},
               {"seed", run.seed},
               {"generations", run.generations},
               {"population", run.population},
               {"selection", run.selection},
               {"encoding", run.encoding},
               {"best_fitness", best.evaluation.fitness},
               {"best_generation", best.generation},
               {"fitness_scale", d.fitness_spans_decades ? "log" : "linear"}};
  for (std::size_t i = 0; i < d.objectives.size(); ++i) {
    summary["best_" + d.objectives[i].name] = best.evaluation.objectives[i];
  }
  summary["best_measurements"] = named_values(d.measurements, best.evaluation.measurements);
  summary = merged(std::move(summary), task.report(best.evaluation));
  // The last generation's best: the seed's "resulting structure" of a run (7.3.5), which differs
  // from the best-ever one where nothing keeps that alive (the control treatment).
  const GenerationStats& last = evolution.history().back();
  if (last.best_objectives.size() == d.objectives.size() && last.best_measurements.size() == d.measurements.size()) {
    Evaluation final_best;
    final_best.valid = true;
    final_best.fitness = last.best_fitness;
    final_best.objectives = last.best_objectives;
    final_best.measurements = last.best_measurements;
    json final_doc{{"generation", last.generation},
                   {"best_fitness", last.best_fitness},
                   {"objectives", named_values(d.objectives, last.best_objectives)},
                   {"measurements", named_values(d.measurements, last.best_measurements)}};
    summary["final_generation"] = merged(std::move(final_doc), task.report(final_best));
  }
  summary["evaluations"] = last.evaluations;
  summary["cache_hits"] = last.cache_hits;
  summary["threads"] = run.workers;
  summary["wall_seconds_this_session"] = run.wall_seconds;
  return summary;
}

json design_summary(const Task& task, const Evaluation& best, const json& run) {
  assert(best.valid && "a summary needs a valid design");
  const TaskDescription& d = task.description();
  json summary{{"task", d.name},
               {"objectives", d.objectives},
               {"measurements", d.measurements},
               {"best_fitness", best.fitness},
               {"fitness_scale", d.fitness_spans_decades ? "log" : "linear"}};
  for (std::size_t i = 0; i < d.objectives.size(); ++i) summary["best_" + d.objectives[i].name] = best.objectives[i];
  summary["best_measurements"] = named_values(d.measurements, best.measurements);
  summary = merged(std::move(summary), task.report(best));
  json final_doc{{"best_fitness", best.fitness},
                 {"objectives", named_values(d.objectives, best.objectives)},
                 {"measurements", named_values(d.measurements, best.measurements)}};
  summary["final_generation"] = merged(std::move(final_doc), task.report(best));
  for (const auto& [key, value] : run.items()) summary[key] = value;
  return summary;
}

}  // namespace evovox::core
