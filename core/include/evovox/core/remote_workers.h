#pragma once
// Evaluations computed in other processes (MPI ranks: docs/cluster.md). An EvaluationPool given
// remote workers hands each idle one a phenotype from the same queue its own threads take from,
// so a slow robot on one rank does not hold the others; results are the ones the pool would
// compute itself (evaluation depends on the phenotype only), and so are its counts.

#include <cstddef>

#include "evovox/core/task.h"

namespace evovox::core {

class RemoteWorkers {
 public:
  virtual ~RemoteWorkers() = default;
  // Workers in all, and those free to take a phenotype now.
  virtual int count() const = 0;
  virtual int idle() const = 0;
  // Starts evaluating `phenotype` on an idle worker; `index` comes back with its result.
  virtual void start(std::size_t index, const VoxelLayout& phenotype) = 0;
  // A finished evaluation, if one has arrived; false otherwise (it does not wait).
  virtual bool poll(std::size_t* index, Evaluation* evaluation) = 0;
};

}  // namespace evovox::core
