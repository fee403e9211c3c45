#include "evovox/resonance/resonance_task.h"

#include <algorithm>
#include <cassert>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string_view>

#include <nlohmann/json.hpp>

#include "evovox/fem/mac.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"
#include "evovox/materials/text_table.h"
#include "text_fields.h"

namespace evovox::resonance {

std::vector<double> mode_weights(ErrorWeighting weighting, int modes) {
  std::vector<double> w(static_cast<std::size_t>(modes));
  for (int i = 1; i <= modes; ++i) {
    const double linear = static_cast<double>(modes - i + 1) / modes;
    double value = 1.0;
    switch (weighting) {
      case ErrorWeighting::kLinear: value = linear; break;
      case ErrorWeighting::kQuadratic: value = linear * linear; break;
      case ErrorWeighting::kUniform: value = 1.0; break;
      case ErrorWeighting::kFirstMode: value = i == 1 ? 1.0 : 0.0; break;
    }
    w[static_cast<std::size_t>(i - 1)] = value;
  }
  return w;
}

void validate_targets(const std::vector<double>& targets, int modes, const std::string& origin, const std::string& what) {
  // `what` names one value ("target", "measured frequency"); the messages count frequencies.
  constexpr std::string_view kFrequency = " frequency";
  const std::string values =
      (what.ends_with(kFrequency) ? what.substr(0, what.size() - kFrequency.size()) : what) + " frequencies";
  if (static_cast<int>(targets.size()) < modes) {
    throw InputError(origin + ": " + std::to_string(targets.size()) + " " + values + " given, " +
                     std::to_string(modes) + " modes requested");
  }
  for (std::size_t i = 0; i < targets.size(); ++i) {
    if (!std::isfinite(targets[i]) || targets[i] <= 0.0) {
      throw InputError(origin + ": " + what + " " + std::to_string(i + 1) + " = " + std::to_string(targets[i]) +
                       " Hz is outside the allowed range > 0");
    }
    if (i > 0 && targets[i] < targets[i - 1]) {
      throw InputError(origin + ": " + values + " must be ascending (natural frequencies are sorted), but " + what + " " +
                       std::to_string(i + 1) + " is below " + what + " " + std::to_string(i));
    }
  }
}

namespace {

class ResonanceEvaluator : public core::TaskEvaluator {
 public:
  ResonanceEvaluator(const ResonanceTask& task, const fem::ModalOptions& options)
      : task_(task), setup_(task.setup()), objective_(task.objective()),
        model_(setup_.envelope, setup_.library, setup_.mesh, setup_.conditions, options) {}

  core::Evaluation evaluate(const VoxelLayout& phenotype) override {
    core::Evaluation e;
    const fem::ModalResult result = model_.solve(phenotype);
    if (!result.ok() || result.frequencies_hz.size() < static_cast<std::size_t>(task_.solved_modes())) {
      e.status = "modal solve: " + std::string(fem::to_string(result.status)) + " (" + result.message + ")";
      return e;
    }
    std::vector<double> frequencies;  // in the order the objective reads them
    for (int k : task_.mode_order(result)) frequencies.push_back(result.frequencies_hz[static_cast<std::size_t>(k)]);
    for (int i = 0; i < setup_.modal.mode_count; ++i) {
      const double f = frequencies[static_cast<std::size_t>(i)];
      const double t = setup_.targets_hz[static_cast<std::size_t>(i)];
      e.measurements.push_back(f);
      e.objectives.push_back((f - t) / t);
    }
    e.fitness = 1.0 / std::max(objective_.loss(frequencies), 1e-30);
    e.valid = true;
    e.status = "ok";
    // Limits make a layout invalid here (fitness 0) and are constraints for the gradient methods.
    if (setup_.max_stiff_fraction && core::exceeds_bound(task_.stiff_fraction(phenotype), *setup_.max_stiff_fraction)) {
      e.valid = false;
      e.fitness = 0.0;
      e.status = "stiff fraction " + std::to_string(task_.stiff_fraction(phenotype)) + " above the limit " +
                 std::to_string(*setup_.max_stiff_fraction);
    } else if (setup_.max_mass_kg && core::exceeds_bound(task_.mass_kg(phenotype), *setup_.max_mass_kg)) {
      e.valid = false;
      e.fitness = 0.0;
      e.status = "mass " + std::to_string(task_.mass_kg(phenotype)) + " kg above the limit " +
                 std::to_string(*setup_.max_mass_kg) + " kg";
    }
    return e;
  }

 private:
  const ResonanceTask& task_;
  const ResonanceSetup& setup_;
  const FrequencyObjective& objective_;
  fem::ModalModel model_;
};

}  // namespace

namespace {

// The first mode_count targets, after checking them all.
std::vector<double> checked_targets(const ResonanceSetup& setup) {
  const int modes = setup.modal.mode_count;
  if (modes < 1) throw InputError("modes = " + std::to_string(modes) + " must be >= 1");
  validate_targets(setup.targets_hz, modes, "targets");
  return std::vector<double>(setup.targets_hz.begin(), setup.targets_hz.begin() + modes);
}

}  // namespace

ResonanceTask::ResonanceTask(ResonanceSetup setup)
    : setup_(std::move(setup)),
      objective_(checked_targets(setup_), mode_weights(setup_.weighting, setup_.modal.mode_count), setup_.bands) {
  if (setup_.band_modes < 0 || setup_.band_modes > 200) {
    throw InputError("band_modes = " + std::to_string(setup_.band_modes) + " is outside the allowed range 0..200");
  }
  if (setup_.max_stiff_fraction && !(*setup_.max_stiff_fraction >= 0.0 && *setup_.max_stiff_fraction <= 1.0)) {
    throw InputError("max_stiff_fraction = " + std::to_string(*setup_.max_stiff_fraction) +
                     " is outside the allowed range [0, 1]");
  }
  if (setup_.max_mass_kg && !(*setup_.max_mass_kg > 0.0 && std::isfinite(*setup_.max_mass_kg))) {
    throw InputError("max_mass_kg = " + std::to_string(*setup_.max_mass_kg) + " must be a positive mass (kg)");
  }
  if (setup_.max_mass_kg && setup_.library.size() > 2) {
    throw InputError("max_mass_kg: a mass limit needs a two-material library ('" + setup_.library.name() + "' has " +
                     std::to_string(setup_.library.size()) + ")");
  }
  for (std::size_t m : setup_.library.indices_by_stiffness()) order_.push_back(static_cast<MaterialIndex>(m));
  if (order_.size() < 2) {
    throw InputError("materials: the library '" + setup_.library.name() + "' has one material; tuning needs two or more");
  }
  for (std::size_t g = 0; g < setup_.envelope.materials().size(); ++g) {
    if (setup_.envelope.materials()[g] != kEmptyVoxel) design_voxels_.push_back(g);
  }
  if (setup_.max_mass_kg) {
    // Every layout would be refused: say so now rather than after a run of invalid layouts.
    double lightest = setup_.library.at(1).density_kg_per_m3;
    for (const Material& m : setup_.library.materials()) lightest = std::min(lightest, m.density_kg_per_m3);
    const double least = lightest * std::pow(setup_.envelope.voxel_size_m(), 3) * static_cast<double>(design_voxels_.size());
    if (core::exceeds_bound(least, *setup_.max_mass_kg)) {
      char text[200];
      std::snprintf(text, sizeof text,
                    "max_mass_kg = %.6g kg is below the lightest layout's mass, %.6g kg (every voxel of the lightest "
                    "material): no layout can meet it",
                    *setup_.max_mass_kg, least);
      throw InputError(text);
    }
  }
  if (setup_.matching == ModeMatching::kShape) {
    reference_ = setup_.reference_shapes;
    if (reference_.size() == 0) {
      // The uniform part's modes name the families (bending, torsion, axial) targets follow.
      VoxelLayout stiff = setup_.envelope;
      for (auto& m : stiff.materials()) {
        if (m != kEmptyVoxel) m = order_.back();
      }
      fem::ModalOptions shapes = setup_.modal;
      shapes.residual_tolerance = fem::ModalOptions{}.residual_tolerance;
      shapes.lanczos_tolerance = fem::ModalOptions{}.lanczos_tolerance;
      fem::ModalModel model(setup_.envelope, setup_.library, setup_.mesh, setup_.conditions, shapes);
      const fem::ModalResult modes = model.solve(stiff);
      if (!modes.ok()) throw std::runtime_error("modes of the reference (all stiff) part: " + modes.message);
      reference_ = modes.mode_shapes.leftCols(setup_.modal.mode_count);
    }
    if (reference_.cols() < setup_.modal.mode_count) {
      throw InputError("match: " + std::to_string(reference_.cols()) + " reference mode shapes for " +
                       std::to_string(setup_.modal.mode_count) + " targets");
    }
  }
  description_.name = "resonance";
  description_.fitness_spans_decades = true;
  description_.phenotype = "a layout on the envelope's grid, occupying exactly its voxels, with materials of '" +
                           setup_.library.name() + "'";
  for (int i = 1; i <= setup_.modal.mode_count; ++i) {
    description_.objectives.push_back(
        {"error_mode_" + std::to_string(i), "error", "1", core::Goal::kTowardZero, "mode", i});
    description_.measurements.push_back(
        {"frequency_mode_" + std::to_string(i), "frequency", "Hz", core::Goal::kReport, "mode", i});
  }
  // Building one model validates envelope, clamps and options before any thread starts.
  fem::ModalOptions options = setup_.modal;
  options.mode_count = solved_modes();
  fem::ModalModel check(setup_.envelope, setup_.library, setup_.mesh, setup_.conditions, options);
}

std::vector<int> ResonanceTask::mode_order(const fem::ModalResult& result) const {
  const int solved = static_cast<int>(result.frequencies_hz.size());
  std::vector<int> order;
  if (setup_.matching == ModeMatching::kSorted) {
    for (int k = 0; k < solved; ++k) order.push_back(k);
    return order;
  }
  assert(result.mode_shapes.rows() == reference_.rows() && "mode shapes of this task's mesh");
  const int targets = setup_.modal.mode_count;
  const Eigen::MatrixXd mac = fem::modal_assurance_criterion(reference_.leftCols(targets), result.mode_shapes);
  // Greedy: the most alike (target, mode) pair first; ties to the lower indices.
  std::vector<int> assigned(static_cast<std::size_t>(targets), -1);
  std::vector<char> taken(static_cast<std::size_t>(solved), 0);
  for (int round = 0; round < targets; ++round) {
    int best_i = -1, best_k = -1;
    for (int i = 0; i < targets; ++i) {
      if (assigned[static_cast<std::size_t>(i)] >= 0) continue;
      for (int k = 0; k < solved; ++k) {
        if (taken[static_cast<std::size_t>(k)]) continue;
        if (best_i < 0 || mac(i, k) > mac(best_i, best_k)) best_i = i, best_k = k;
      }
    }
    assigned[static_cast<std::size_t>(best_i)] = best_k;
    taken[static_cast<std::size_t>(best_k)] = 1;
  }
  order = assigned;
  for (int k = 0; k < solved; ++k) {
    if (!taken[static_cast<std::size_t>(k)]) order.push_back(k);
  }
  return order;
}

std::unique_ptr<core::TaskEvaluator> ResonanceTask::make_evaluator() const {
  fem::ModalOptions options = setup_.modal;
  options.mode_count = solved_modes();
  return std::make_unique<ResonanceEvaluator>(*this, options);
}

nlohmann::json ResonanceTask::report(const core::Evaluation& evaluation) const {
  nlohmann::json modes = nlohmann::json::array();
  double mean_abs = 0.0, worst = 0.0;
  const std::size_t n = evaluation.objectives.size();
  for (std::size_t i = 0; i < n; ++i) {
    modes.push_back({{"mode", i + 1},
                     {"target_hz", setup_.targets_hz[i]},
                     {"achieved_hz", evaluation.measurements[i]},
                     {"relative_error", evaluation.objectives[i]}});
    mean_abs += std::abs(evaluation.objectives[i]) / static_cast<double>(n);
    worst = std::max(worst, std::abs(evaluation.objectives[i]));
  }
  return {{"modes", modes}, {"mean_abs_relative_error", mean_abs}, {"max_abs_relative_error", worst}};
}

nlohmann::json ResonanceTask::limits_report(const VoxelLayout& layout) const {
  fem::ModalOptions options = setup_.modal;
  options.mode_count = solved_modes();
  fem::ModalModel model(setup_.envelope, setup_.library, setup_.mesh, setup_.conditions, options);
  const fem::ModalResult result = model.solve(layout);
  if (!result.ok()) throw std::runtime_error("modal solve of the result for its limits check: " + result.message);
  const std::vector<double>& f = result.frequencies_hz;  // ascending
  const double stiff = stiff_fraction(layout), mass = mass_kg(layout);
  const auto limit = [](const std::optional<double>& value) { return value ? nlohmann::json(*value) : nlohmann::json(); };
  const bool stiff_met = !(setup_.max_stiff_fraction && core::exceeds_bound(stiff, *setup_.max_stiff_fraction));
  const bool mass_met = !(setup_.max_mass_kg && core::exceeds_bound(mass, *setup_.max_mass_kg));
  bool met = stiff_met && mass_met;
  nlohmann::json bands = nlohmann::json::array();
  for (const FrequencyBand& band : setup_.bands) {
    nlohmann::json inside = nlohmann::json::array();
    std::size_t nearest = 0;
    double clearance = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < f.size(); ++k) {
      if (band.contains(f[k])) {
        inside.push_back({{"mode", k + 1}, {"frequency_hz", f[k]}});
      } else if (const double d = std::min(std::abs(f[k] - band.low_hz), std::abs(f[k] - band.high_hz)); d < clearance) {
        clearance = d;
        nearest = k;
      }
    }
    nlohmann::json entry{{"low_hz", band.low_hz}, {"high_hz", band.high_hz}, {"modes_inside", inside}};
    if (inside.empty() && !f.empty()) {
      entry["nearest_mode"] = nearest + 1;
      entry["nearest_hz"] = f[nearest];
      entry["clearance_hz"] = clearance;
    }
    met = met && inside.empty();
    bands.push_back(entry);
  }
  return {{"stiff_fraction", stiff},
          {"max_stiff_fraction", limit(setup_.max_stiff_fraction)},
          {"stiff_fraction_met", stiff_met},
          {"mass_kg", mass},
          {"max_mass_kg", limit(setup_.max_mass_kg)},
          {"mass_met", mass_met},
          {"bands", bands},
          {"modes_checked", f.size()},
          {"highest_checked_hz", f.empty() ? nlohmann::json() : nlohmann::json(f.back())},
          {"met", met}};
}

FrequencyBounds frequency_bounds(const ResonanceSetup& setup) {
  const auto order = setup.library.indices_by_stiffness();
  fem::ModalModel model(setup.envelope, setup.library, setup.mesh, setup.conditions, setup.modal);
  FrequencyBounds bounds;
  for (int which = 0; which < 2; ++which) {
    VoxelLayout filled = setup.envelope;
    const MaterialIndex m = static_cast<MaterialIndex>(which == 0 ? order.front() : order.back());
    for (auto& v : filled.materials()) {
      if (v != kEmptyVoxel) v = m;
    }
    const fem::ModalResult result = model.solve(filled);
    if (!result.ok()) throw std::runtime_error("modal solve of the uniformly filled envelope failed: " + result.message);
    (which == 0 ? bounds.soft_hz : bounds.stiff_hz) = result.frequencies_hz;
  }
  return bounds;
}

std::vector<double> generate_profile(const FrequencyBounds& bounds, std::uint64_t profile_seed) {
  std::mt19937_64 rng(profile_seed);
  std::vector<double> profile;
  for (std::size_t i = 0; i < bounds.soft_hz.size(); ++i) {
    const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53 - 0.5;
    const double soft = bounds.soft_hz[i], stiff = bounds.stiff_hz[i];
    profile.push_back((stiff + soft) / 2.0 + (stiff - soft) / 2.0 * u);
  }
  std::sort(profile.begin(), profile.end());
  return profile;
}

namespace {

using detail::lower_case;

// CSV or whitespace-separated text. Without a header every number is a frequency, in reading
// order. A first line of names makes it a table (a spreadsheet's or an FFT tool's export): the
// frequency column is the only one, or the one whose name says Hz or freq; a `mode` column, if
// there is one, gives each row's mode number (1..n, each once; with `allow_gaps` any of 1..1000,
// each once), so rows may come in any order. Returns (mode, frequency) sorted by mode.
// `headerless_table`: set when there is no header but every line has the same two or more
// fields, a table whose columns the reader cannot tell apart (a hint for an error message).
std::vector<std::pair<long, double>> load_target_text(const std::string& text, const std::string& origin,
                                                      bool allow_gaps, bool* headerless_table) {
  std::vector<std::pair<int, std::vector<std::string>>> rows;  // line number, fields (lines with any)
  for (TextRow& row : split_text_rows(text)) rows.emplace_back(row.line, std::move(row.fields));
  const auto at_line = [&](int line) { return origin + ": line " + std::to_string(line) + ": "; };
  double value = 0.0;
  const bool header = !rows.empty() && std::none_of(rows.front().second.begin(), rows.front().second.end(),
                                                    [&](const std::string& f) { return parse_number_field(f, &value); });
  std::vector<std::pair<long, double>> targets;
  *headerless_table = !header && rows.size() >= 2 && rows.front().second.size() >= 2 &&
                      std::all_of(rows.begin(), rows.end(),
                                  [&](const auto& row) { return row.second.size() == rows.front().second.size(); });
  if (!header) {
    for (const auto& [line, cells] : rows) {
      for (const std::string& field : cells) {
        if (!parse_number_field(field, &value)) throw InputError(at_line(line) + "'" + field + "' is not a number");
        targets.emplace_back(static_cast<long>(targets.size()) + 1, value);
      }
    }
    return targets;
  }
  const std::vector<std::string>& names = rows.front().second;
  int frequency = -1, mode = -1, peak = -1;
  for (int c = 0; c < static_cast<int>(names.size()); ++c) {
    const std::string name = lower_case(names[c]);
    if (name == "mode") mode = c;
    if (name == "peak") peak = c;
  }
  const std::vector<int> named_frequency = detail::frequency_columns(names);
  if (peak >= 0 && mode < 0) {
    // Numbering the peaks a test showed is not numbering the model's modes: a test that missed
    // a mode would shift every later one, and the fit would be of the wrong modes.
    throw InputError(at_line(rows.front().first) + "column '" + names[peak] +
                     "' numbers the peaks a test showed, not the model's modes: add a column 'mode' with each "
                     "peak's mode number (1 = the model's lowest; a mode the test did not show is left out), "
                     "or rename 'peak' to 'mode' if the peaks are modes 1, 2, 3, ... with none missing");
  }
  if (names.size() == 1) {
    frequency = 0;
  } else if (named_frequency.size() == 1) {
    frequency = named_frequency.front();
  } else {
    std::string listed;
    for (const std::string& n : names) listed += (listed.empty() ? "" : ", ") + n;
    throw InputError(at_line(rows.front().first) + "a table with columns " + listed + ": " +
                     (named_frequency.empty() ? "none" : "more than one") +
                     " of them names the frequency (a name containing 'Hz' or 'freq'; allowed: exactly one)");
  }
  std::vector<std::pair<long, double>> by_mode;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& [line, cells] = rows[r];
    if (cells.size() != names.size()) {
      throw InputError(at_line(line) + std::to_string(cells.size()) + " fields, the header names " +
                       std::to_string(names.size()));
    }
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const bool needed = static_cast<int>(c) == frequency || static_cast<int>(c) == mode;
      if (needed && !parse_number_field(cells[c], &value)) {
        throw InputError(at_line(line) + "column '" + names[c] + "': '" + cells[c] + "' is not a number");
      }
    }
    parse_number_field(cells[frequency], &value);
    double m = static_cast<double>(r);
    if (mode >= 0) {
      parse_number_field(cells[mode], &m);
      const double highest = allow_gaps ? 1000.0 : static_cast<double>(rows.size() - 1);
      if (m != std::floor(m) || m < 1 || m > highest) {
        throw InputError(at_line(line) + "column '" + names[mode] + "': " + cells[mode] +
                         " is not a mode number of this table (allowed: whole numbers 1.." + std::to_string(static_cast<long>(highest)) +
                         ", each once)");
      }
    }
    by_mode.emplace_back(static_cast<long>(m), value);
  }
  std::sort(by_mode.begin(), by_mode.end());
  for (std::size_t i = 1; i < by_mode.size(); ++i) {
    if (by_mode[i].first == by_mode[i - 1].first) {
      throw InputError(origin + ": column '" + names[mode] + "': mode " + std::to_string(by_mode[i].first) +
                       " is given twice (allowed: each mode once)");
    }
  }
  return by_mode;
}

// The frequencies of a file with their mode numbers (see load_target_text; a JSON list gives
// modes 1..n), checked positive and ascending.
std::vector<std::pair<long, double>> load_frequency_file(const std::filesystem::path& path, const std::string& what,
                                                         bool allow_gaps) {
  const std::string text = read_text_file(path);
  const std::string origin = path.string();
  std::vector<std::pair<long, double>> numbered;
  bool headerless_table = false;
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && (text[first] == '[' || text[first] == '{')) {
    const nlohmann::json doc = parse_json_text(text, origin);
    const nlohmann::json& list = doc.is_object() ? doc.value("targets_hz", nlohmann::json()) : doc;
    if (!list.is_array()) throw InputError(origin + ": expected a list of frequencies or {\"targets_hz\": [...]}");
    for (const auto& v : list) {
      if (!v.is_number()) throw InputError(origin + ": every " + what + " must be a number (Hz)");
      numbered.emplace_back(static_cast<long>(numbered.size()) + 1, v.get<double>());
    }
  } else {
    numbered = load_target_text(text, origin, allow_gaps, &headerless_table);
  }
  if (numbered.empty()) throw InputError(origin + ": no " + what + " values found");
  std::vector<double> targets;
  for (const auto& [mode, hz] : numbered) targets.push_back(hz);
  try {
    validate_targets(targets, 1, origin, what);
  } catch (const InputError& e) {
    if (!headerless_table) throw;
    throw InputError(std::string(e.what()) + " (read in order, line by line; if the file is a table, name its "
                     "columns in a first line, e.g. mode,frequency_hz)");
  }
  return numbered;
}

}  // namespace

std::vector<double> load_targets(const std::filesystem::path& path, const std::string& what) {
  std::vector<double> targets;
  for (const auto& [mode, hz] : load_frequency_file(path, what, false)) targets.push_back(hz);
  return targets;
}

NumberedFrequencies load_numbered_frequencies(const std::filesystem::path& path, const std::string& what) {
  NumberedFrequencies result;
  for (const auto& [mode, hz] : load_frequency_file(path, what, true)) {
    result.modes.push_back(static_cast<int>(mode));
    result.hz.push_back(hz);
  }
  return result;
}

std::vector<std::string> reachability_warnings(const std::vector<double>& targets, const FrequencyBounds& bounds) {
  std::vector<std::string> warnings;
  for (std::size_t i = 0; i < targets.size() && i < bounds.soft_hz.size(); ++i) {
    if (targets[i] < bounds.soft_hz[i] || targets[i] > bounds.stiff_hz[i]) {
      char buffer[200];
      std::snprintf(buffer, sizeof buffer, "target %zu = %.6g Hz lies outside [%.6g, %.6g] Hz (all soft .. all stiff)",
                    i + 1, targets[i], bounds.soft_hz[i], bounds.stiff_hz[i]);
      warnings.emplace_back(buffer);
    }
  }
  return warnings;
}

std::vector<std::string> band_warnings(const std::vector<double>& targets, const std::vector<FrequencyBand>& bands) {
  std::vector<std::string> warnings;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    for (const FrequencyBand& band : bands) {
      if (band.contains(targets[i])) {
        char buffer[240];
        std::snprintf(buffer, sizeof buffer,
                      "target %zu = %.6g Hz lies inside the avoided band %.6g-%.6g Hz: a mode cannot both meet it and "
                      "stay out of the band",
                      i + 1, targets[i], band.low_hz, band.high_hz);
        warnings.emplace_back(buffer);
      }
    }
  }
  return warnings;
}

}  // namespace evovox::resonance
