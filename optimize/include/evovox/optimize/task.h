#pragma once
// What an engine optimizes: a Task turns a phenotype (a voxel layout) into a fitness and a
// report. Engines never know which task they run. Each thread evaluates through its own
// TaskEvaluator, which may hold expensive state (a modal model, a simulator).

#include <memory>
#include <string>
#include <vector>

#include "evovox/materials/voxel_layout.h"

namespace evovox::optimize {

struct Evaluation {
  double fitness = 0.0;            // >= 0, larger is better; 0 for an invalid phenotype
  bool valid = false;              // false when the phenotype could not be evaluated
  std::vector<double> objectives;  // task-defined (the resonance task: per-mode relative errors)
  std::vector<double> measurements;  // task-defined (the resonance task: frequencies in Hz)
  std::string status;              // why it is invalid, or "ok"
};

class TaskEvaluator {
 public:
  virtual ~TaskEvaluator() = default;
  virtual Evaluation evaluate(const VoxelLayout& phenotype) = 0;
};

class Task {
 public:
  virtual ~Task() = default;
  virtual std::string name() const = 0;
  virtual std::unique_ptr<TaskEvaluator> make_evaluator() const = 0;
};

}  // namespace evovox::optimize
