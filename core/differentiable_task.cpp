#include "evovox/core/differentiable_task.h"

#include <cassert>

namespace evovox::core {

double LinearConstraint::value(std::span<const double> x) const {
  assert(x.size() == coefficients.size() && "one coefficient per design variable");
  double sum = 0.0;
  for (std::size_t v = 0; v < x.size(); ++v) sum += coefficients[v] * x[v];
  return sum;
}

}  // namespace evovox::core
