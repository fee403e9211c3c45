#pragma once
// Chapter 6.2.5's closed-loop controllers: one small recurrent network per muscle voxel of a
// simulated body. Each network reads five inputs (the global clock sin(2 pi f t), the voxel's
// touch sensor, its own previous output, the mean previous output of the voxels linked to it,
// a bias of 1), has two hidden nodes that also read both hidden nodes' previous values, and one
// output in [-1, 1]: the muscle's strain as a fraction of ClosedLoopControl::strain_amplitude.
// All nodes are tanh; the synapses and their order are ClosedLoopControl's. Passive voxels have
// no network and output 0 (they still count, as 0, in their neighbours' mean).
//
// The networks update on their own clock (every update_interval_s of simulated time), not every
// integration step, so a controller behaves the same whatever step the physics takes.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "evovox/materials/closed_loop_control.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::softbody {

struct MuscleCell {
  std::array<int, 3> grid{};  // the voxel's cell in the layout
  bool muscle = false;        // actuated material: it has a network
};

class MuscleNetworks {
 public:
  // `cells` in the simulator's voxel order; `grid` the layout's size (synapses are per grid
  // voxel). Neighbours are the face-adjacent cells among `cells`. Throws InputError for an
  // invalid control or a cell outside the grid.
  MuscleNetworks(const ClosedLoopControl& control, GridSize grid, std::vector<MuscleCell> cells);

  // One update of every network with the clock at `clock_time_s` (s since actuation started)
  // and each voxel's touch sensor (1 = on the floor; empty: none touches).
  void update(double clock_time_s, const std::vector<std::uint8_t>& touching);
  // The updates a controller makes from clock time 0 to `clock_time_s`: floor(t / interval) + 1.
  long updates_until(double clock_time_s) const;

  std::size_t size() const { return cells_.size(); }
  // Current outputs in [-1, 1] (0 for passive voxels and before the first update).
  const std::vector<double>& outputs() const { return output_; }
  // Current muscle strains: amplitude x output (SoftBody::set_actuation_strains).
  void strains(std::vector<double>& out) const;
  const ClosedLoopControl& control() const { return control_; }

 private:
  ClosedLoopControl control_;
  std::vector<MuscleCell> cells_;
  std::vector<SynapseWeights> weights_;                // per voxel (simulator order)
  std::vector<std::vector<std::uint32_t>> neighbours_;  // linked voxels of each voxel
  std::vector<double> output_, previous_output_;
  std::vector<std::array<double, kClosedLoopHidden>> hidden_;
};

}  // namespace evovox::softbody
