#pragma once
// A closed-loop controller a robot's layout may carry (chapter 6.2.5): per grid voxel, the 16
// synapses of that voxel's muscle network, each absent (0), excitatory (+1) or inhibitory (-1).
// The network itself is softbody::MuscleNetworks; this is only its genotype-independent
// description, stored in a layout file as the optional field "closed_loop" (docs/file-formats.md).
//
// Synapse order (the same for every voxel): inputs are 0 the clock sin(2 pi f t), 1 touch (1 on
// the floor, else 0), 2 the voxel's own previous output, 3 the mean previous output of its linked
// neighbours, 4 a bias of 1; hidden nodes 0 and 1; one output.
//   synapse 2 i + j       input i  -> hidden j       (i in 0..4, j in 0..1)
//   synapse 10 + 2 j + k  hidden j -> hidden k, from the previous update (recurrent)
//   synapse 14 + j        hidden j -> output

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace evovox {

inline constexpr int kClosedLoopInputs = 5;
inline constexpr int kClosedLoopHidden = 2;
inline constexpr int kClosedLoopSynapses = kClosedLoopInputs * kClosedLoopHidden + kClosedLoopHidden * kClosedLoopHidden +
                                           kClosedLoopHidden;  // 16
static_assert(kClosedLoopSynapses == 16);

using SynapseWeights = std::array<std::int8_t, kClosedLoopSynapses>;

struct ClosedLoopControl {
  // The clock input's frequency (Hz); the seed's 10 Hz. Actuation cycles count its periods.
  double clock_frequency_hz = 10.0;
  // The muscle's linear strain at output +-1 (the seed's +-14 % of its length).
  double strain_amplitude = 0.14;
  // The networks update every this many seconds of simulated time (and hold their output in
  // between), so the controller does not depend on the integrator's step. 1 ms is 100 updates
  // per clock cycle.
  double update_interval_s = 0.001;
  std::vector<SynapseWeights> synapses;  // per grid voxel, VoxelLayout order

  // The allowed ranges: clock in (0, 1000] Hz, amplitude in (0, 0.5], interval in [1e-6, 0.1] s
  // and at most half a clock period, one entry per grid voxel, every weight -1, 0 or +1.
  bool IsValid(std::size_t grid_voxels, std::string* error) const;
  bool operator==(const ClosedLoopControl&) const = default;
};

// A voxel's synapses as 16 characters '+', '-', '0' (the layout file's form), and back; the
// parser returns false for any other text.
std::string synapses_to_text(const SynapseWeights& weights);
bool synapses_from_text(const std::string& text, SynapseWeights* weights);

}  // namespace evovox
