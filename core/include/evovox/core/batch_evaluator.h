#pragma once
// The seam between engines and whatever computes evaluations: phenotypes in, evaluations out, in
// the same order. Results depend on the phenotypes only, never on how or where they were
// computed (threads here, another process, a person in a browser), so an engine's course is the
// same with any implementation.

#include <cstddef>
#include <functional>
#include <vector>

#include "evovox/core/task.h"

namespace evovox::core {

class BatchEvaluator {
 public:
  virtual ~BatchEvaluator() = default;
  virtual std::vector<Evaluation> evaluate(const std::vector<VoxelLayout>& phenotypes) = 0;
  // Runs body(0) .. body(count - 1), each once, in no particular order: independent work an
  // engine has besides evaluation (decoding genomes). This default runs it on the caller's thread.
  virtual void parallel_for(std::size_t count, const std::function<void(std::size_t index)>& body);
  // How many evaluations can run at once (reported in run summaries).
  virtual int workers() const { return 1; }
  // Distinct phenotypes evaluated so far, and phenotypes answered without evaluating them.
  virtual long evaluations() const = 0;
  virtual long cache_hits() const { return 0; }
};

}  // namespace evovox::core
