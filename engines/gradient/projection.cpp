#include "evovox/gradient/projection.h"

#include <cmath>

namespace evovox::gradient {

double Projection::value(double x) const {
  if (beta <= 0.0) return x;
  const double a = std::tanh(beta * eta), b = std::tanh(beta * (1.0 - eta));
  return (a + std::tanh(beta * (x - eta))) / (a + b);
}

double Projection::derivative(double x) const {
  if (beta <= 0.0) return 1.0;
  const double a = std::tanh(beta * eta), b = std::tanh(beta * (1.0 - eta));
  const double t = std::tanh(beta * (x - eta));
  return beta * (1.0 - t * t) / (a + b);
}

}  // namespace evovox::gradient
