#pragma once
// Chapter 8: a person as the evaluator. The engine asks the batch evaluator for the designs'
// evaluations as it asks a simulator or a modal solver; this one answers with the fitness the
// person gave the designs on screen (looking time, or clicks), in the order they were shown.

#include <vector>

#include "evovox/core/batch_evaluator.h"

namespace evovox::interactive {

class PreferenceEvaluator : public core::BatchEvaluator {
 public:
  // The person's fitness for the next batch, one per design shown. Throws InputError for a
  // negative or non-finite value.
  void set_preferences(std::vector<double> fitness);
  // Asserts that preferences were given for exactly this many designs (a broken invariant of
  // the session otherwise); each is then used once.
  std::vector<core::Evaluation> evaluate(const std::vector<VoxelLayout>& phenotypes) override;
  long evaluations() const override { return evaluations_; }

 private:
  std::vector<double> pending_;
  long evaluations_ = 0;
};

}  // namespace evovox::interactive
