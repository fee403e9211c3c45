#include "point_option.h"

#include <cmath>
#include <vector>

#include "evovox/materials/input_error.h"
#include "evovox/materials/text_table.h"

namespace evovox::cli {

resonance::MeasurementPoint parse_measurement_point(const std::string& text, const std::string& option) {
  const auto refuse = [&]() -> resonance::MeasurementPoint {
    throw InputError(option + " '" + text + "': allowed X,Y[,Z]:DIR, the point in metres and the direction x, y or z " +
                     "of the response (e.g. 0.04,0.01:y)");
  };
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos) return refuse();
  resonance::MeasurementPoint p;
  const std::string direction = text.substr(colon + 1);
  if (direction != "x" && direction != "y" && direction != "z") return refuse();
  p.direction = direction[0] - 'x';
  std::vector<std::string> fields{""};
  for (const char c : text.substr(0, colon)) {
    if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  if (fields.size() < 2 || fields.size() > 3) return refuse();
  for (std::size_t c = 0; c < fields.size(); ++c) {
    if (!parse_number_field(fields[c], &p.position_m[c]) || !std::isfinite(p.position_m[c])) return refuse();
  }
  return p;
}

std::vector<resonance::MeasurementPoint> parse_measurement_points(const std::vector<std::string>& texts,
                                                                  const std::string& option) {
  std::vector<resonance::MeasurementPoint> points;
  for (const std::string& text : texts) {
    points.push_back(parse_measurement_point(text, option));
    for (std::size_t k = 0; k + 1 < points.size(); ++k) {
      if (points[k].position_m == points.back().position_m && points[k].direction == points.back().direction) {
        throw InputError(option + " '" + text + "' is given twice (allowed: one response per point and direction)");
      }
    }
  }
  return points;
}

}  // namespace evovox::cli
