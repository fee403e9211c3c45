#include "evovox/cppn/activation.h"

#include <cmath>

#include "evovox/materials/input_error.h"

namespace evovox::cppn {

double apply(Activation activation, double x) {
  switch (activation) {
    case Activation::kSigmoid: return 1.0 / (1.0 + std::exp(-x));
    case Activation::kSine: return std::sin(x);
    case Activation::kCosine: return std::cos(x);
    case Activation::kGaussian: return std::exp(-x * x);
    case Activation::kLinear: return x;
    case Activation::kSquare: return x * x;
    case Activation::kSqrtAbs: return std::sqrt(std::abs(x));
    case Activation::kAbs: return std::abs(x);
    case Activation::kNegAbs: return -std::abs(x);
    case Activation::kNegSquare: return -x * x;
    case Activation::kNegSqrtAbs: return -std::sqrt(std::abs(x));
  }
  return x;
}

std::string_view to_string(Activation activation) {
  switch (activation) {
    case Activation::kSigmoid: return "sigmoid";
    case Activation::kSine: return "sine";
    case Activation::kCosine: return "cosine";
    case Activation::kGaussian: return "gaussian";
    case Activation::kLinear: return "linear";
    case Activation::kSquare: return "square";
    case Activation::kSqrtAbs: return "sqrt_abs";
    case Activation::kAbs: return "abs";
    case Activation::kNegAbs: return "neg_abs";
    case Activation::kNegSquare: return "neg_square";
    case Activation::kNegSqrtAbs: return "neg_sqrt_abs";
  }
  return "?";
}

std::vector<Activation> all_activations() {
  return {Activation::kSigmoid, Activation::kSine,    Activation::kCosine, Activation::kGaussian,
          Activation::kLinear,  Activation::kSquare,  Activation::kSqrtAbs, Activation::kAbs,
          Activation::kNegAbs,  Activation::kNegSquare, Activation::kNegSqrtAbs};
}

std::vector<Activation> chapter7_activations() {
  return {Activation::kSine,   Activation::kCosine, Activation::kGaussian, Activation::kSigmoid,
          Activation::kLinear, Activation::kSquare, Activation::kSqrtAbs};
}

Activation parse_activation(const std::string& name, const std::string& field) {
  for (Activation a : all_activations()) {
    if (to_string(a) == name) return a;
  }
  std::string known;
  for (Activation a : all_activations()) known += (known.empty() ? "" : ", ") + std::string(to_string(a));
  throw InputError(field + " = '" + name + "' is not an activation function (" + known + ")");
}

double squash_output(double x) { return std::tanh(x); }

}  // namespace evovox::cppn
