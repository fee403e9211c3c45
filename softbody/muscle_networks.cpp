#include "evovox/softbody/muscle_networks.h"

#include <cmath>
#include <map>
#include <numbers>

#include "evovox/materials/input_error.h"

namespace evovox::softbody {

MuscleNetworks::MuscleNetworks(const ClosedLoopControl& control, GridSize grid, std::vector<MuscleCell> cells)
    : control_(control), cells_(std::move(cells)) {
  std::string error;
  if (!control_.IsValid(grid.count(), &error)) throw InputError("closed-loop controller: " + error);
  const auto linear = [&](const std::array<int, 3>& c) {
    return static_cast<std::size_t>(c[0]) +
           static_cast<std::size_t>(grid.nx) * (static_cast<std::size_t>(c[1]) + static_cast<std::size_t>(grid.ny) * static_cast<std::size_t>(c[2]));
  };
  std::map<std::size_t, std::uint32_t> index_of;
  weights_.resize(cells_.size());
  for (std::size_t i = 0; i < cells_.size(); ++i) {
    const auto& c = cells_[i].grid;
    if (c[0] < 0 || c[1] < 0 || c[2] < 0 || c[0] >= grid.nx || c[1] >= grid.ny || c[2] >= grid.nz) {
      throw InputError("closed-loop controller: a voxel lies outside the controller's grid");
    }
    weights_[i] = control_.synapses[linear(c)];
    index_of[linear(c)] = static_cast<std::uint32_t>(i);
  }
  neighbours_.resize(cells_.size());
  for (std::size_t i = 0; i < cells_.size(); ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      for (int side : {-1, 1}) {
        std::array<int, 3> n = cells_[i].grid;
        n[static_cast<std::size_t>(axis)] += side;
        if (n[0] < 0 || n[1] < 0 || n[2] < 0 || n[0] >= grid.nx || n[1] >= grid.ny || n[2] >= grid.nz) continue;
        if (auto it = index_of.find(linear(n)); it != index_of.end()) neighbours_[i].push_back(it->second);
      }
    }
  }
  output_.assign(cells_.size(), 0.0);
  previous_output_.assign(cells_.size(), 0.0);
  hidden_.assign(cells_.size(), {0.0, 0.0});
}

long MuscleNetworks::updates_until(double clock_time_s) const {
  if (clock_time_s < 0.0) return 0;
  // The small margin keeps an update due exactly at t from being lost to rounding of t / interval.
  return static_cast<long>(std::floor(clock_time_s / control_.update_interval_s + 1e-9)) + 1;
}

void MuscleNetworks::update(double clock_time_s, const std::vector<std::uint8_t>& touching) {
  previous_output_.swap(output_);
  const double clock = std::sin(2.0 * std::numbers::pi * control_.clock_frequency_hz * clock_time_s);
  for (std::size_t i = 0; i < cells_.size(); ++i) {
    if (!cells_[i].muscle) {
      output_[i] = 0.0;
      continue;
    }
    double neighbours = 0.0;
    for (std::uint32_t n : neighbours_[i]) neighbours += previous_output_[n];
    if (!neighbours_[i].empty()) neighbours /= static_cast<double>(neighbours_[i].size());
    const std::array<double, kClosedLoopInputs> in{clock, !touching.empty() && touching[i] ? 1.0 : 0.0,
                                                   previous_output_[i], neighbours, 1.0};
    const SynapseWeights& w = weights_[i];
    std::array<double, kClosedLoopHidden> h{};
    for (int k = 0; k < kClosedLoopHidden; ++k) {
      double sum = 0.0;
      for (int j = 0; j < kClosedLoopInputs; ++j) sum += w[static_cast<std::size_t>(2 * j + k)] * in[static_cast<std::size_t>(j)];
      for (int j = 0; j < kClosedLoopHidden; ++j) sum += w[static_cast<std::size_t>(10 + 2 * j + k)] * hidden_[i][static_cast<std::size_t>(j)];
      h[static_cast<std::size_t>(k)] = std::tanh(sum);
    }
    hidden_[i] = h;
    output_[i] = std::tanh(w[14] * h[0] + w[15] * h[1]);
  }
}

void MuscleNetworks::strains(std::vector<double>& out) const {
  out.resize(output_.size());
  for (std::size_t i = 0; i < output_.size(); ++i) out[i] = control_.strain_amplitude * output_[i];
}

}  // namespace evovox::softbody
