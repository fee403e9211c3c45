#include "evovox/interactive/preference_evaluator.h"

#include <cassert>
#include <cmath>
#include <stdexcept>

#include "evovox/materials/input_error.h"

namespace evovox::interactive {

void PreferenceEvaluator::set_preferences(std::vector<double> fitness) {
  for (double f : fitness) {
    if (!(f >= 0.0) || !std::isfinite(f)) throw InputError("fitness values must be finite and >= 0");
  }
  pending_ = std::move(fitness);
}

std::vector<core::Evaluation> PreferenceEvaluator::evaluate(const std::vector<VoxelLayout>& phenotypes) {
  if (pending_.size() != phenotypes.size()) {
    throw std::logic_error("PreferenceEvaluator: " + std::to_string(pending_.size()) + " preferences for " +
                           std::to_string(phenotypes.size()) + " designs");
  }
  std::vector<core::Evaluation> out(phenotypes.size());
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k].valid = true;
    out[k].fitness = pending_[k];
    out[k].objectives = {pending_[k]};
    out[k].status = "ok";
  }
  evaluations_ += static_cast<long>(out.size());
  pending_.clear();
  return out;
}

}  // namespace evovox::interactive
