#pragma once
// What an engine optimizes: a Task turns a phenotype (a voxel layout) into a fitness and named
// objectives and measurements. Engines never know which task they run. Each thread evaluates
// through its own TaskEvaluator, which may hold expensive state (a modal model, a simulator).

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "evovox/core/quantity.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::core {

// Values in the order of the task's description: objectives[i] is description().objectives[i].
struct Evaluation {
  double fitness = 0.0;  // >= 0, larger is better; 0 for an invalid phenotype
  bool valid = false;    // false when the phenotype could not be evaluated
  std::vector<double> objectives;
  std::vector<double> measurements;
  std::string status;  // why it is invalid, or "ok"
};

// A task describes itself, so that every run file and report can be written without knowing it.
struct TaskDescription {
  std::string name;  // "resonance", "locomotion"
  std::vector<Quantity> objectives;
  std::vector<Quantity> measurements;
  // What a phenotype must satisfy, in words (the grid, the materials, what is kept).
  std::string phenotype;
  // Fitness values span decades (1 / squared error): plot them on a log scale.
  bool fitness_spans_decades = false;
};

class TaskEvaluator {
 public:
  virtual ~TaskEvaluator() = default;
  virtual Evaluation evaluate(const VoxelLayout& phenotype) = 0;
};

class Task {
 public:
  virtual ~Task() = default;
  virtual const TaskDescription& description() const = 0;
  std::string name() const { return description().name; }
  virtual std::unique_ptr<TaskEvaluator> make_evaluator() const = 0;
  // The task's own additions to a run's reports about one evaluation (the resonance task: the
  // per-mode table with targets); a JSON object merged into best.json and summary.json.
  virtual nlohmann::json report(const Evaluation& evaluation) const;
  // How long evaluating `phenotype` takes, relative to other phenotypes of this task (any unit):
  // work shared with other processes is handed out most expensive first, so that one slow
  // evaluation does not finish alone at the end of a generation. Never changes a result.
  virtual double relative_cost(const VoxelLayout& phenotype) const {
    (void)phenotype;
    return 1.0;
  }
};

}  // namespace evovox::core
