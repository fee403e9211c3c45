#include "evovox/core/batch_evaluator.h"

namespace evovox::core {

void BatchEvaluator::parallel_for(std::size_t count, const std::function<void(std::size_t)>& body) {
  for (std::size_t i = 0; i < count; ++i) body(i);
}

}  // namespace evovox::core
