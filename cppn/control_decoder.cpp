#include "evovox/cppn/control_decoder.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

#include "evovox/materials/input_error.h"

namespace evovox::cppn {

void ControlDecoderSpec::validate() const {
  if (!(low_frequency_hz > 0.0 && low_frequency_hz <= high_frequency_hz && std::isfinite(high_frequency_hz))) {
    throw InputError("control decoder: frequencies must satisfy 0 < low <= high");
  }
}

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
