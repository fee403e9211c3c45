#include "evovox/cppn/control_decoder.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

#include "evovox/materials/input_error.h"

namespace evovox::cppn {

void ControlDecoderSpec::validate() const {
  if (kind == ControllerKind::kClosedLoop) {
    std::string error;
    ClosedLoopControl settings = closed_loop;
    settings.synapses.clear();
    if (!settings.IsValid(0, &error)) throw InputError("control decoder: closed loop " + error);
    return;
  }
  if (!(low_frequency_hz > 0.0 && low_frequency_hz <= high_frequency_hz && std::isfinite(high_frequency_hz))) {
    throw InputError("control decoder: frequencies must satisfy 0 < low <= high");
  }
}

int ControlDecoderSpec::outputs_needed() const { return kind == ControllerKind::kClosedLoop ? 2 * kClosedLoopSynapses : 2; }

ActuationControl decode_control(const ControlDecoderSpec& spec, const Eigen::ArrayXXd& outputs) {
  assert(outputs.cols() >= 2);
  ActuationControl control;
  control.phase_offsets_rad.resize(static_cast<std::size_t>(outputs.rows()));
  for (Eigen::Index v = 0; v < outputs.rows(); ++v) {
    control.phase_offsets_rad[static_cast<std::size_t>(v)] = std::clamp(outputs(v, 0), -1.0, 1.0) * std::numbers::pi;
  }
  const double mean = outputs.rows() > 0 ? outputs.col(1).mean() : 0.0;
  // -0.5 -> 0, 0.5 -> 1, clamped outside.
  const double t = std::clamp(mean + 0.5, 0.0, 1.0);
  control.frequency_hz = spec.low_frequency_hz + t * (spec.high_frequency_hz - spec.low_frequency_hz);
  return control;
}

}  // namespace evovox::cppn

namespace evovox::cppn {

ClosedLoopControl decode_closed_loop(const ControlDecoderSpec& spec, const Eigen::ArrayXXd& outputs) {
  assert(outputs.cols() >= 2 * kClosedLoopSynapses);
  ClosedLoopControl control = spec.closed_loop;
  control.synapses.assign(static_cast<std::size_t>(outputs.rows()), SynapseWeights{});
  for (Eigen::Index v = 0; v < outputs.rows(); ++v) {
    SynapseWeights& w = control.synapses[static_cast<std::size_t>(v)];
    for (int s = 0; s < kClosedLoopSynapses; ++s) {
      const bool present = outputs(v, 2 * s) > 0.0;
      w[static_cast<std::size_t>(s)] = !present ? 0 : outputs(v, 2 * s + 1) > 0.0 ? 1 : -1;
    }
  }
  return control;
}

void apply_control(const ControlDecoderSpec& spec, const Eigen::ArrayXXd& outputs, VoxelLayout& layout) {
  if (spec.kind == ControllerKind::kClosedLoop) {
    layout.set_closed_loop(decode_closed_loop(spec, outputs));
  } else {
    layout.set_control(decode_control(spec, outputs));
  }
}

}  // namespace evovox::cppn
