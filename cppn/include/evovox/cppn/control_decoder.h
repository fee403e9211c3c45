#pragma once
// Chapters 5 and 6: a robot's controller from a control CPPN queried at every grid voxel.
// Open loop (two outputs): output 0 is the voxel's phase offset of the global clock, in [-1, 1]
// (times pi: rad); output 1, averaged over all grid voxels, sets the frequency: a mean <= -0.5
// gives the low frequency (5 Hz in the seed), >= 0.5 the high one (10 Hz), linearly between.
// Closed loop (32 outputs, 6.2.5): outputs 2 s and 2 s + 1 are synapse s's presence bit (> 0:
// present) and sign bit (> 0: +1, else -1) of the voxel's muscle network (ClosedLoopControl).

#include <Eigen/Core>

#include "evovox/materials/voxel_layout.h"

namespace evovox::cppn {

// Named "open-loop" and "closed-loop" on the command line (engines/es_evolution.h).
enum class ControllerKind { kOpenLoop, kClosedLoop };

struct ControlDecoderSpec {
  ControllerKind kind = ControllerKind::kOpenLoop;
  // Open loop: the frequency range (Hz).
  double low_frequency_hz = 5.0;
  double high_frequency_hz = 10.0;
  // Closed loop: everything but the synapses (the clock, the strain amplitude, the update
  // interval; see ClosedLoopControl's defaults: the seed's 10 Hz and +-14 %).
  ClosedLoopControl closed_loop;
  // Throws InputError unless 0 < low <= high (open loop) or the closed-loop settings are valid.
  void validate() const;
  // How many CPPN outputs the decoder reads: 2 or 32.
  int outputs_needed() const;
};

// `outputs`: one row per grid voxel, at least two columns.
ActuationControl decode_control(const ControlDecoderSpec& spec, const Eigen::ArrayXXd& outputs);
// `outputs`: one row per grid voxel, at least 32 columns.
ClosedLoopControl decode_closed_loop(const ControlDecoderSpec& spec, const Eigen::ArrayXXd& outputs);
// The controller of `spec`'s kind, set on `layout` (its grid: the rows of `outputs`).
void apply_control(const ControlDecoderSpec& spec, const Eigen::ArrayXXd& outputs, VoxelLayout& layout);

}  // namespace evovox::cppn
