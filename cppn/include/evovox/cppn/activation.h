#pragma once
// CPPN activation functions. Each formula is written beside its name.

#include <string>
#include <string_view>
#include <vector>

namespace evovox::cppn {

enum class Activation {
  kSigmoid,     // 1 / (1 + exp(-x))
  kSine,        // sin(x)
  kCosine,      // cos(x)
  kGaussian,    // exp(-x^2)
  kLinear,      // x
  kSquare,      // x^2
  kSqrtAbs,     // sqrt(|x|)   ("positive square root" of chapter 7)
  kAbs,         // |x|
  kNegAbs,      // -|x|        (chapter 6)
  kNegSquare,   // -x^2        (chapter 6)
  kNegSqrtAbs,  // -sqrt(|x|)  (chapter 6)
};

double apply(Activation activation, double x);
std::string_view to_string(Activation activation);
// Throws InputError naming `field` for an unknown name.
Activation parse_activation(const std::string& name, const std::string& field);

// The functions of chapter 7 (sine, cosine, Gaussian, sigmoid, linear, square, positive square
// root), from which hidden nodes draw by default.
std::vector<Activation> chapter7_activations();
// Every function above.
std::vector<Activation> all_activations();

// Output nodes pass their activation through tanh, so every output lies in [-1, 1].
double squash_output(double x);

}  // namespace evovox::cppn
