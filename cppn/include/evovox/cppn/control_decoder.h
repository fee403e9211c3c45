#pragma once
// Chapters 5 and 6: a robot's open-loop controller from a control CPPN queried at every voxel.
// Output 0 is the voxel's phase offset of the global clock, in [-1, 1] (times pi: rad); output 1,
// averaged over all grid voxels, sets the frequency: a mean <= -0.5 gives the low frequency (5 Hz
// in the seed), >= 0.5 the high one (10 Hz), linearly between.

#include <Eigen/Core>

#include "evovox/materials/voxel_layout.h"

namespace evovox::cppn {

struct ControlDecoderSpec {
  double low_frequency_hz = 5.0;
  double high_frequency_hz = 10.0;
  // Throws InputError unless 0 < low <= high.
  void validate() const;
};

// `outputs`: one row per grid voxel, at least two columns.
ActuationControl decode_control(const ControlDecoderSpec& spec, const Eigen::ArrayXXd& outputs);

}  // namespace evovox::cppn
