#pragma once
// A point and direction on the command line, X,Y[,Z]:DIR (metres; x, y or z): where a response
// was measured (modal-fit --response-at) or would be (modes --mac-at).

#include <string>
#include <vector>

#include "evovox/resonance/mode_correlation.h"

namespace evovox::cli {

// Throws InputError naming `option` and the text when it is not such a point.
resonance::MeasurementPoint parse_measurement_point(const std::string& text, const std::string& option);

// Each text a point, in order; a point and direction given twice is refused too (one response
// per point and direction: a repeat is a typing slip, and would count twice).
std::vector<resonance::MeasurementPoint> parse_measurement_points(const std::vector<std::string>& texts,
                                                                  const std::string& option);

}  // namespace evovox::cli
