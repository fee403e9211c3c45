#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "evovox/fem/modal_model.h"
#include "evovox/geometry/picture.h"
#include "evovox/geometry/vtu.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "tune_runs.h"

namespace evovox::cli {

namespace fs = std::filesystem;

std::string format_percent(double relative) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3f%%", 100.0 * relative);
  return buffer;
}

void record_run_config(const fs::path& dir, const runs::TuneSettings& settings, const resonance::ResonanceSetup& setup) {
  write_file_atomically(dir / "config.json", runs::tune_settings_table().to_json(settings).dump(2) + "\n");
  if (!settings.envelope.empty()) setup.envelope.save_file(dir / "envelope.json");  // the voxelised part, for reference
}

void write_layout_files(const fs::path& dir, const resonance::ResonanceSetup& setup, const VoxelLayout& layout) {
  VoxelLayout saved = layout;
  saved.set_library(std::make_shared<const MaterialLibrary>(setup.library));
  saved.save_file(dir / "best_layout.json");
  geometry::write_layout_png(layout, setup.library, dir / "best.png");
  // Exported shapes get the default (tight) tolerances, not the fitness's looser ones.
  fem::ModalOptions shape_options = setup.modal;
  shape_options.lanczos_tolerance = fem::ModalOptions{}.lanczos_tolerance;
  shape_options.residual_tolerance = fem::ModalOptions{}.residual_tolerance;
  fem::ModalModel model(setup.envelope, setup.library, setup.mesh, setup.conditions, shape_options);
  const fem::ModalResult modes = model.solve(layout);
  if (!modes.ok()) {
    std::fprintf(stderr, "evovox: warning: the best layout's mode shapes were not written (%s)\n", modes.message.c_str());
    return;
  }
  create_output_directory(dir / "best_modes");
  std::vector<fs::path> stale;  // pictures of an earlier best (names carry frequencies)
  for (const auto& entry : fs::directory_iterator(dir / "best_modes")) {
    if (entry.path().extension() == ".png") stale.push_back(entry.path());
  }
  for (const fs::path& p : stale) fs::remove(p);
  geometry::write_mode_shape_pngs(model.mesh(), layout.materials(), setup.library, modes, dir / "best_modes");
  geometry::write_modes_vtu(model.mesh(), layout.materials(), setup.library, modes, model.clamped_node_flags(),
                            dir / "best.vtu");
}

nlohmann::json reachability_report(const resonance::ResonanceTask& task, const gradient::GradientSummary& summary,
                                   const std::vector<std::string>& bound_warnings, double reach_tolerance) {
  nlohmann::json out_of_reach = nlohmann::json::array();
  for (std::size_t i = 0; i < summary.continuous_objectives.size(); ++i) {
    if (std::abs(summary.continuous_objectives[i]) > reach_tolerance) out_of_reach.push_back(i + 1);
  }
  nlohmann::json limits = task.limits_report(task.phenotype(summary.final_design));
  nlohmann::json in_bands = nlohmann::json::array();  // modes by frequency, each once
  for (const auto& band : limits["bands"]) {
    for (const auto& m : band["modes_inside"]) {
      if (std::find(in_bands.begin(), in_bands.end(), m["mode"]) == in_bands.end()) in_bands.push_back(m["mode"]);
    }
  }
  std::sort(in_bands.begin(), in_bands.end());
  return {{"best_continuous_loss", summary.best_continuous_loss},
          {"printable_loss", summary.final_loss},
          {"lost_to_printability", summary.final_loss - summary.best_continuous_loss},
          {"continuous_objectives", core::named_values(task.description().objectives, summary.continuous_objectives)},
          {"reach_tolerance", reach_tolerance},
          {"modes_out_of_reach", out_of_reach},
          {"targets_outside_bounds", bound_warnings},
          {"targets_in_avoided_bands", resonance::band_warnings(task.setup().targets_hz, task.setup().bands)},
          {"modes_in_avoided_bands", in_bands},
          {"limits", limits}};
}

void print_warnings(const runs::TuneProblem& problem) {
  for (const auto* list : {&problem.warnings, &problem.band_warnings}) {
    for (const std::string& w : *list) std::fprintf(stderr, "evovox: warning: %s\n", w.c_str());
  }
}

void warn_if_limits_broken(const fs::path& dir, const nlohmann::json& limits) {
  if (limits["met"].get<bool>()) return;
  std::string broken;
  const auto add = [&broken](const std::string& what) { broken += (broken.empty() ? "" : "; ") + what; };
  if (!limits["stiff_fraction_met"].get<bool>()) add("stiff fraction above --max-stiff-fraction");
  if (!limits["mass_met"].get<bool>()) add("mass above --max-mass");
  for (const auto& band : limits["bands"]) {
    if (band["modes_inside"].empty()) continue;
    char text[96];
    std::snprintf(text, sizeof text, "%zu mode%s inside the band %.6g-%.6g Hz", band["modes_inside"].size(),
                  band["modes_inside"].size() == 1 ? "" : "s", band["low_hz"].get<double>(), band["high_hz"].get<double>());
    add(text);
  }
  std::fprintf(stderr, "evovox: warning: %s: the result does not meet its limits: %s (summary.json 'limits')\n",
               dir.c_str(), broken.c_str());
}

void print_limits(const nlohmann::json& limits) {
  const bool stiff_limit = !limits["max_stiff_fraction"].is_null(), mass_limit = !limits["max_mass_kg"].is_null();
  if (!stiff_limit && !mass_limit && limits["bands"].empty()) return;  // nothing was asked
  const auto verdict = [](bool ok) { return ok ? "met" : "NOT met"; };
  std::printf("limits: stiff fraction %.4f", limits["stiff_fraction"].get<double>());
  if (stiff_limit) {
    const double max = limits["max_stiff_fraction"];
    std::printf(" (at most %.4f: %s)", max, verdict(limits["stiff_fraction_met"]));
  }
  std::printf(", mass %.6g kg", limits["mass_kg"].get<double>());
  if (mass_limit) {
    const double max = limits["max_mass_kg"];
    std::printf(" (at most %.6g kg: %s)", max, verdict(limits["mass_met"]));
  }
  std::printf("\n");
  const int checked = limits["modes_checked"];
  for (const auto& band : limits["bands"]) {
    std::printf("band %.6g-%.6g Hz: ", band["low_hz"].get<double>(), band["high_hz"].get<double>());
    if (!band["modes_inside"].empty()) {
      std::string list;
      for (const auto& m : band["modes_inside"]) {
        char text[64];
        std::snprintf(text, sizeof text, "%s%d (%.1f Hz)", list.empty() ? "" : ", ", m["mode"].get<int>(),
                      m["frequency_hz"].get<double>());
        list += text;
      }
      std::printf("NOT met: mode%s %s inside\n", band["modes_inside"].size() > 1 ? "s" : "", list.c_str());
    } else if (band.contains("nearest_mode")) {
      const double nearest = band["nearest_hz"];
      std::printf("clear over the lowest %d modes (nearest: mode %d at %.1f Hz, %.1f Hz %s it)", checked,
                  band["nearest_mode"].get<int>(), nearest, band["clearance_hz"].get<double>(),
                  nearest < band["low_hz"].get<double>() ? "below" : "above");
      // A band above every checked mode says nothing of the modes above them.
      if (band["low_hz"].get<double>() > limits["highest_checked_hz"].get<double>()) {
        std::printf("; modes above %d were not checked (--band-modes)", checked);
      }
      std::printf("\n");
    }
  }
}

void print_mode_table(const std::vector<double>& targets_hz, const core::Evaluation& evaluation,
                      const std::vector<double>& graded_errors) {
  // The graded column sits beside the printable one so that what printing costs is read per mode.
  const bool graded = graded_errors.size() == evaluation.objectives.size();
  std::printf("%4s  %14s  %14s  %10s%s\n", "mode", "target (Hz)", "achieved (Hz)", "error", graded ? "  graded err" : "");
  for (std::size_t i = 0; i < evaluation.objectives.size(); ++i) {
    std::printf("%4zu  %14.3f  %14.3f  %10s", i + 1, targets_hz[i], evaluation.measurements[i],
                format_percent(evaluation.objectives[i]).c_str());
    if (graded) std::printf("  %10s", format_percent(graded_errors[i]).c_str());
    std::printf("\n");
  }
}

}  // namespace evovox::cli
