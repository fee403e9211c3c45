#include "evovox/materials/closed_loop_control.h"

#include <cmath>

namespace evovox {

bool ClosedLoopControl::IsValid(std::size_t grid_voxels, std::string* error) const {
  const auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(clock_frequency_hz > 0.0 && clock_frequency_hz <= 1000.0)) return fail("clock_frequency_hz must lie in (0, 1000] Hz");
  if (!(strain_amplitude > 0.0 && strain_amplitude <= 0.5)) return fail("strain_amplitude must lie in (0, 0.5]");
  if (!(update_interval_s >= 1e-6 && update_interval_s <= 0.1)) return fail("update_interval_s must lie in [1e-6, 0.1] s");
  if (update_interval_s > 0.5 / clock_frequency_hz) {
    return fail("update_interval_s must be at most half a clock period (" + std::to_string(0.5 / clock_frequency_hz) + " s)");
  }
  if (synapses.size() != grid_voxels) {
    return fail("has synapses for " + std::to_string(synapses.size()) + " voxels, the grid has " + std::to_string(grid_voxels));
  }
  for (const SynapseWeights& w : synapses) {
    for (std::int8_t s : w) {
      if (s < -1 || s > 1) return fail("synapse weights must be -1, 0 or +1");
    }
  }
  return true;
}

std::string synapses_to_text(const SynapseWeights& weights) {
  std::string text(weights.size(), '0');
  for (std::size_t k = 0; k < weights.size(); ++k) text[k] = weights[k] > 0 ? '+' : weights[k] < 0 ? '-' : '0';
  return text;
}

bool synapses_from_text(const std::string& text, SynapseWeights* weights) {
  if (text.size() != weights->size()) return false;
  for (std::size_t k = 0; k < text.size(); ++k) {
    switch (text[k]) {
      case '+': (*weights)[k] = 1; break;
      case '-': (*weights)[k] = -1; break;
      case '0': (*weights)[k] = 0; break;
      default: return false;
    }
  }
  return true;
}

}  // namespace evovox
