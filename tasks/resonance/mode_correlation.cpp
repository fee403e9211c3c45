#include "evovox/resonance/mode_correlation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <tuple>

#include "evovox/fem/mac.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/text_table.h"
#include "text_fields.h"

namespace evovox::resonance {
namespace {

using detail::format_number;
using detail::lower_case;

std::string point_text(const MeasurementPoint& p) {
  std::ostringstream text;
  text << "(" << p.position_m[0] << ", " << p.position_m[1] << ", " << p.position_m[2] << ") m along "
       << "xyz"[p.direction];
  return text.str();
}

}  // namespace

bool ModeCorrelationOptions::IsValid(std::string* error) const {
  if (!(min_mac > 0.0 && min_mac <= 1.0)) {
    if (error) *error = "--min-mac " + format_number(min_mac) + ": allowed a MAC in (0, 1] (0.9: the same mode)";
    return false;
  }
  return true;
}

MeasuredShapes parse_measured_shapes(const std::string& text, const std::string& origin) {
  const std::vector<TextRow> rows = split_text_rows(text, FieldSeparators::kCommasElseWhiteSpace);
  if (rows.empty()) throw InputError(origin + ": empty (allowed: a header and one row per mode and point)");
  const TextRow& header = rows.front();
  std::map<std::string, int> column;
  for (int c = 0; c < static_cast<int>(header.fields.size()); ++c) {
    const std::string name = lower_case(header.fields[c]);
    if (column.count(name)) throw InputError(origin + ": line " + std::to_string(header.line) + ": column '" + name + "' twice");
    column[name] = c;
  }
  const auto find = [&](const std::string& name, bool required) -> std::optional<int> {
    const auto it = column.find(name);
    if (it != column.end()) return it->second;
    if (required) {
      throw InputError(origin + ": line " + std::to_string(header.line) + ": no column '" + name +
                       "' (allowed: the columns modal-fit --shapes writes: peak, frequency_hz, x_m, y_m, [z_m], direction, "
                       "modal_constant_real_per_kg, [modal_constant_imag_per_kg])");
    }
    return std::nullopt;
  };
  const int peak_column = *find("peak", true), hz_column = *find("frequency_hz", true);
  const int x_column = *find("x_m", true), y_column = *find("y_m", true), direction_column = *find("direction", true);
  const int real_column = *find("modal_constant_real_per_kg", true);
  const std::optional<int> z_column = find("z_m", false), imag_column = find("modal_constant_imag_per_kg", false);

  // Rows by mode, then point; a point is its position and direction.
  using PointKey = std::tuple<double, double, double, int>;
  struct Mode {
    double hz = 0.0;
    int line = 0;
    std::map<PointKey, std::complex<double>> values;
  };
  std::map<long, Mode> modes;
  std::vector<PointKey> point_order;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const TextRow& row = rows[i];
    const std::string where = origin + ": line " + std::to_string(row.line) + ": ";
    if (row.fields.size() != header.fields.size()) {
      throw InputError(where + std::to_string(row.fields.size()) + " fields, the header names " +
                       std::to_string(header.fields.size()));
    }
    const auto number = [&](int c, double low, double high, const std::string& allowed) {
      double v = 0.0;
      if (!parse_number_field(row.fields[c], &v) || !std::isfinite(v) || v < low || v > high) {
        throw InputError(where + "column '" + header.fields[c] + "' = '" + row.fields[c] + "': allowed " + allowed);
      }
      return v;
    };
    const double peak = number(peak_column, 1.0, 1e6, "a whole number 1..1000000");  // before the cast below
    if (peak != std::floor(peak)) {
      throw InputError(where + "column '" + header.fields[peak_column] + "' = '" + row.fields[peak_column] +
                       "': allowed a whole number 1..1000000");
    }
    const double hz = number(hz_column, 0.0, 1e12, "a frequency above 0 and up to 1e12 Hz");
    if (!(hz > 0.0)) {
      throw InputError(where + "column '" + header.fields[hz_column] + "' = '" + row.fields[hz_column] +
                       "': allowed a frequency above 0 and up to 1e12 Hz");
    }
    const double x = number(x_column, -1e6, 1e6, "a coordinate within +-1e6 m");
    const double y = number(y_column, -1e6, 1e6, "a coordinate within +-1e6 m");
    const double z = z_column ? number(*z_column, -1e6, 1e6, "a coordinate within +-1e6 m") : 0.0;
    const std::string d = lower_case(row.fields[direction_column]);
    if (d != "x" && d != "y" && d != "z") {
      throw InputError(where + "column '" + header.fields[direction_column] + "' = '" + row.fields[direction_column] +
                       "': allowed x, y or z");
    }
    constexpr double kLargest = std::numeric_limits<double>::max();
    const double re = number(real_column, -kLargest, kLargest, "a finite number (1/kg)");
    const double im = imag_column ? number(*imag_column, -kLargest, kLargest, "a finite number (1/kg)") : 0.0;
    Mode& mode = modes[static_cast<long>(peak)];
    if (mode.line == 0) {
      mode.hz = hz;
      mode.line = row.line;
    } else if (mode.hz != hz) {
      throw InputError(where + "peak " + format_number(peak) + " at " + format_number(hz) + " Hz, and at " +
                       format_number(mode.hz) + " Hz on line " + std::to_string(mode.line) +
                       " (allowed: one frequency per mode)");
    }
    const PointKey key{x, y, z, d[0] - 'x'};
    if (!mode.values.emplace(key, std::complex<double>(re, im)).second) {
      throw InputError(where + "peak " + format_number(peak) + " twice at one point and direction");
    }
    if (std::find(point_order.begin(), point_order.end(), key) == point_order.end()) point_order.push_back(key);
  }
  if (modes.empty()) throw InputError(origin + ": no rows under the header (allowed: one row per mode and point)");
  if (point_order.size() < 2) {
    throw InputError(origin + ": " + std::to_string(point_order.size()) +
                     " point (allowed: at least 2; one value has no shape: measure the response at several points)");
  }

  MeasuredShapes shapes;
  shapes.origin = origin;
  for (const PointKey& key : point_order) {
    shapes.points.push_back({{std::get<0>(key), std::get<1>(key), std::get<2>(key)}, std::get<3>(key)});
  }
  for (const auto& [peak, mode] : modes) {
    MeasuredMode m;
    m.frequency_hz = mode.hz;
    for (std::size_t k = 0; k < point_order.size(); ++k) {
      const auto it = mode.values.find(point_order[k]);
      if (it == mode.values.end()) {
        throw InputError(origin + ": peak " + std::to_string(peak) + " has no value at " + point_text(shapes.points[k]) +
                         " (allowed: every mode at the same points)");
      }
      m.shape.push_back(it->second);
    }
    shapes.modes.push_back(std::move(m));
  }
  std::stable_sort(shapes.modes.begin(), shapes.modes.end(),
                   [](const MeasuredMode& a, const MeasuredMode& b) { return a.frequency_hz < b.frequency_hz; });
  return shapes;
}

MeasuredShapes load_measured_shapes(const std::filesystem::path& path) {
  return parse_measured_shapes(read_text_file(path), path.string());
}

std::vector<std::size_t> measurement_dofs(const std::vector<MeasurementPoint>& points, const fem::Mesh& mesh,
                                          const std::string& origin) {
  std::vector<std::size_t> dofs;
  for (const MeasurementPoint& p : points) {
    if (p.direction >= mesh.dimension) {
      throw InputError(origin + ": the point " + point_text(p) + " is measured along z, and a 2-D part moves in x and y");
    }
    const std::size_t node = fem::nearest_node(mesh, p.position_m);
    const auto& at = mesh.node_positions_m[node];
    const double distance = std::hypot(at[0] - p.position_m[0], at[1] - p.position_m[1], at[2] - p.position_m[2]);
    if (!(distance <= mesh.voxel_size_m)) {
      throw InputError(origin + ": the point " + point_text(p) + " lies " + format_number(distance) +
                       " m from the part's nearest node (allowed: within one voxel edge, " +
                       format_number(mesh.voxel_size_m) + " m)");
    }
    dofs.push_back(node * static_cast<std::size_t>(mesh.dimension) + static_cast<std::size_t>(p.direction));
  }
  return dofs;
}

Eigen::MatrixXd mode_shapes_at(const std::vector<std::size_t>& dofs, const fem::ModalResult& modes) {
  const auto count = static_cast<Eigen::Index>(modes.frequencies_hz.size());
  Eigen::MatrixXd at(static_cast<Eigen::Index>(dofs.size()), count);
  for (std::size_t k = 0; k < dofs.size(); ++k) {
    for (Eigen::Index r = 0; r < count; ++r) at(static_cast<Eigen::Index>(k), r) = modes.mode_shapes(static_cast<Eigen::Index>(dofs[k]), r);
  }
  return at;
}

namespace {

// The largest off-diagonal entry of a's MAC matrix, and its modes.
AutoMac with_most_alike(Eigen::MatrixXd mac) {
  AutoMac a;
  a.mac = std::move(mac);
  for (Eigen::Index i = 0; i < a.mac.rows(); ++i)
    for (Eigen::Index j = i + 1; j < a.mac.cols(); ++j) {
      if (a.most_alike_modes[0] == 0 || a.mac(i, j) > a.largest) {
        a.largest = a.mac(i, j);
        a.most_alike_modes = {static_cast<int>(i) + 1, static_cast<int>(j) + 1};
      }
    }
  return a;
}

// Each column relative to its largest part: the MAC does not see the scale, and squares of
// values near the largest double would overflow.
Eigen::MatrixXcd relative_to_largest(const Eigen::MatrixXcd& shapes) {
  Eigen::MatrixXcd out = shapes;
  for (Eigen::Index c = 0; c < out.cols(); ++c) {
    double largest = 0.0;
    for (Eigen::Index k = 0; k < out.rows(); ++k) largest = std::max({largest, std::abs(out(k, c).real()), std::abs(out(k, c).imag())});
    // Part by part (std::complex / double): Eigen's /= would divide as complex numbers, whose
    // |largest|^2 overflows for values above 1e154.
    for (Eigen::Index k = 0; k < out.rows() && largest > 0.0; ++k) out(k, c) = out(k, c) / largest;
  }
  return out;
}

}  // namespace

AutoMac auto_mac(const Eigen::MatrixXd& shapes_at_points) {
  return with_most_alike(fem::modal_assurance_criterion(shapes_at_points, shapes_at_points));
}

AutoMac auto_mac(const Eigen::MatrixXcd& shapes_at_points) {
  const Eigen::MatrixXcd relative = relative_to_largest(shapes_at_points);
  return with_most_alike(fem::complex_modal_assurance_criterion(relative, relative));
}

ModeCorrelation correlate_modes(const MeasuredShapes& shapes, const fem::Mesh& mesh, const fem::ModalResult& modes,
                                const ModeCorrelationOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError(error);
  ModeCorrelation c;
  const Eigen::MatrixXd model = mode_shapes_at(measurement_dofs(shapes.points, mesh, shapes.origin), modes);
  const auto model_count = model.cols();
  Eigen::MatrixXcd measured(model.rows(), static_cast<Eigen::Index>(shapes.modes.size()));
  for (Eigen::Index i = 0; i < measured.cols(); ++i) {
    const std::vector<std::complex<double>>& shape = shapes.modes[static_cast<std::size_t>(i)].shape;
    for (Eigen::Index k = 0; k < measured.rows(); ++k) measured(k, i) = shape[static_cast<std::size_t>(k)];
  }
  c.mac = fem::complex_modal_assurance_criterion(relative_to_largest(measured), model.cast<std::complex<double>>());
  c.model = auto_mac(model);

  // Pairs from the largest MAC down: each measured and each model mode once.
  std::vector<std::tuple<double, Eigen::Index, Eigen::Index>> candidates;
  for (Eigen::Index i = 0; i < c.mac.rows(); ++i)
    for (Eigen::Index r = 0; r < c.mac.cols(); ++r)
      if (c.mac(i, r) >= options.min_mac) candidates.emplace_back(c.mac(i, r), i, r);
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const auto& a, const auto& b) { return std::get<0>(a) > std::get<0>(b); });
  std::vector<char> measured_taken(static_cast<std::size_t>(c.mac.rows()), 0), model_taken(static_cast<std::size_t>(model_count), 0);
  for (const auto& [mac, i, r] : candidates) {
    if (measured_taken[static_cast<std::size_t>(i)] || model_taken[static_cast<std::size_t>(r)]) continue;
    measured_taken[static_cast<std::size_t>(i)] = model_taken[static_cast<std::size_t>(r)] = 1;
    c.pairs.push_back({static_cast<std::size_t>(i), static_cast<int>(r) + 1, mac, shapes.modes[static_cast<std::size_t>(i)].frequency_hz,
                       modes.frequencies_hz[static_cast<std::size_t>(r)]});
  }
  std::sort(c.pairs.begin(), c.pairs.end(), [](const ModePair& a, const ModePair& b) { return a.model_mode < b.model_mode; });
  for (std::size_t i = 0; i < measured_taken.size(); ++i)
    if (!measured_taken[i]) c.unpaired.push_back(i);
  return c;
}

}  // namespace evovox::resonance
