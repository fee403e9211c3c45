#pragma once
// Smoothed Heaviside projection (Wang, Lazarov and Sigmund 2011): pushes filtered variables
// towards 0 and 1 around the threshold eta with a sharpness beta that continuation raises, so
// that the continuous optimum turns into a 0/1 design the polish can start from.
//   P(x) = (tanh(beta eta) + tanh(beta (x - eta))) / (tanh(beta eta) + tanh(beta (1 - eta)))
// P(0) = 0, P(1) = 1; beta = 0 is the identity.

namespace evovox::gradient {

struct Projection {
  double beta = 0.0;
  double eta = 0.5;
  double value(double x) const;
  double derivative(double x) const;
};

}  // namespace evovox::gradient
