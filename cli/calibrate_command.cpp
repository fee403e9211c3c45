// evovox calibrate: fit material parameters so that the model of a printed part reproduces the
// natural frequencies measured on it (tasks/resonance/calibration.h), and write the calibrated
// library for every other command.

#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "point_option.h"
#include "number_checks.h"
#include "option_use.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/grading.h"
#include "evovox/materials/input_error.h"
#include "evovox/resonance/calibration.h"
#include "evovox/resonance/resonance_task.h"
#include "evovox/resonance/shape_calibration.h"
#include "evovox/runs/clamp_spec.h"

namespace evovox::cli {
namespace {

struct CalibrateSettings {
  std::string layout;
  std::string materials;
  std::string measured;
  std::string shapes;
  double min_mac = 0.9;
  std::optional<int> model_modes;  // unset: twice the measured modes
  int max_fits = 3;
  std::string reference_at;  // X,Y[,Z]:DIR; empty: the constants' scale is not used
  std::vector<std::string> fit{"E"};
  std::vector<std::string> fit_materials;
  std::optional<double> mass_kg;
  std::vector<std::string> clamp{"x-min"};
  bool plane_strain = false;
  std::string out = "calibrated-materials.json";
  bool json = false;
};

// The pairs of measured and model modes, and how well the points tell the model's modes apart.
void print_correlation(const char* title, const resonance::MeasuredShapes& shapes, const resonance::ModeCorrelation& c) {
  std::printf("pairs by shape %s (%zu points):\n", title, shapes.points.size());
  std::printf("%9s %14s  %5s %14s %8s\n", "measured", "frequency (Hz)", "mode", "model (Hz)", "MAC");
  for (const resonance::ModePair& p : c.pairs) {
    std::printf("%9zu %14.3f  %5d %14.3f %8.4f\n", p.measured + 1, p.measured_hz, p.model_mode, p.model_hz, p.mac);
  }
  for (const std::size_t i : c.unpaired) {
    double best = 0.0;
    Eigen::Index at = 0;
    if (c.mac.cols() > 0) best = c.mac.row(static_cast<Eigen::Index>(i)).maxCoeff(&at);
    std::printf("%9zu %14.3f  unpaired (largest MAC %.3f, with mode %d)\n", i + 1, shapes.modes[i].frequency_hz, best,
                static_cast<int>(at) + 1);
  }
  std::printf("the model's modes most alike at these points: %d and %d (MAC %.3f)\n", c.model.most_alike_modes[0],
              c.model.most_alike_modes[1], c.model.largest);
}

nlohmann::json correlation_json(const resonance::MeasuredShapes& shapes, const resonance::ModeCorrelation& c) {
  nlohmann::json pairs = nlohmann::json::array();
  for (const resonance::ModePair& p : c.pairs) {
    pairs.push_back({{"measured", p.measured + 1}, {"measured_hz", p.measured_hz}, {"mode", p.model_mode},
                     {"model_hz", p.model_hz}, {"mac", p.mac}});
  }
  nlohmann::json unpaired = nlohmann::json::array();
  for (const std::size_t i : c.unpaired) unpaired.push_back({{"measured", i + 1}, {"measured_hz", shapes.modes[i].frequency_hz}});
  nlohmann::json mac = nlohmann::json::array();
  for (Eigen::Index i = 0; i < c.mac.rows(); ++i) {
    std::vector<double> row(static_cast<std::size_t>(c.mac.cols()));
    for (Eigen::Index r = 0; r < c.mac.cols(); ++r) row[static_cast<std::size_t>(r)] = c.mac(i, r);
    mac.push_back(row);
  }
  return {{"pairs", pairs},
          {"unpaired", unpaired},
          {"mac", mac},
          {"points", shapes.points.size()},
          {"largest_model_auto_mac", c.model.largest},
          {"most_alike_model_modes", c.model.most_alike_modes}};
}

int run_calibrate(const CalibrateSettings& s, const CLI::App& command) {
  // 1. The part, its nominal library and how it was held.
  resonance::CalibrationSetup setup;
  setup.layout = VoxelLayout::load_file(s.layout);
  if (!setup.layout.library() && s.materials.empty()) {
    // No default: a fit against a library the part was not printed with would be no calibration.
    throw InputError(s.layout + ": records no material library; name the part's nominal materials with --materials "
                     "(a built-in name such as paper-two, or a JSON file)");
  }
  setup.library = library_for(setup.layout, s.materials, command.count("--materials") > 0);
  if (setup.layout.max_material_index() > setup.library.size()) {
    throw InputError(s.layout + ": material index " + std::to_string(setup.layout.max_material_index()) +
                     " is outside the library '" + setup.library.name() + "' (allowed 1.." +
                     std::to_string(setup.library.size()) + ")");
  }
  refuse_graded_layout(s.layout, setup.layout, setup.library.size(),
                       "calibrate fits the materials of a part printed with one material per voxel");
  setup.conditions = runs::parse_clamps(s.clamp, {0.0, 0.0, 0.0}, "--clamp");
  setup.mesh.plane_model = s.plane_strain ? fem::PlaneModel::kPlaneStrain : fem::PlaneModel::kPlaneStress;
  if (s.measured.empty() == s.shapes.empty()) {
    throw InputError("calibrate: give the measured modes either as frequencies (--measured FILE) or as shapes "
                     "(--shapes FILE, from modal-fit --shapes), not both and not neither");
  }
  refuse_if_given(command, {"--min-mac", "--model-modes", "--max-fits", "--reference-at"}, s.shapes.empty(),
                  "pairs measured mode shapes with the model's, and --measured gives frequencies with mode numbers "
                  "(give --shapes FILE from modal-fit --shapes)");
  std::optional<resonance::MeasuredShapes> shapes;
  if (!s.shapes.empty()) {
    shapes = resonance::load_measured_shapes(s.shapes);
    setup.measured_origin = "--shapes " + s.shapes;
  } else {
    // A table's mode column may leave out modes the test did not show.
    resonance::NumberedFrequencies measured = resonance::load_numbered_frequencies(s.measured, "measured frequency");
    setup.measured_hz = std::move(measured.hz);
    setup.measured_modes = std::move(measured.modes);
    setup.measured_origin = "--measured " + s.measured;
  }
  setup.measured_mass_kg = s.mass_kg;

  // 2. What to fit.
  resonance::CalibrationOptions options;
  options.fields.clear();
  for (const std::string& f : s.fit) options.fields.push_back(resonance::parse_material_field(f, "--fit"));
  for (const std::string& name : s.fit_materials) {
    const auto index = setup.library.find(name);
    if (!index) throw InputError("--fit-materials: '" + name + "' is not a material of '" + setup.library.name() + "'");
    options.materials.push_back(static_cast<MaterialIndex>(*index));
  }

  // 3. The pairs (by shape), the fit, then the calibrated library and the report.
  prepare_output_file(s.out, "--out");
  std::optional<resonance::ShapeCalibration> paired;
  if (shapes) {
    resonance::ShapeCalibrationOptions pairing;
    pairing.correlation.min_mac = s.min_mac;
    pairing.model_modes = s.model_modes;
    pairing.max_fits = s.max_fits;
    if (!s.reference_at.empty()) pairing.reference = parse_measurement_point(s.reference_at, "--reference-at");
    paired = resonance::calibrate_with_shapes(setup, *shapes, options, pairing);
    const resonance::ShapeCalibrationStatus st = paired->status;
    if (st == resonance::ShapeCalibrationStatus::kTooFewPairs || st == resonance::ShapeCalibrationStatus::kSolveFailed ||
        st == resonance::ShapeCalibrationStatus::kFitFailed) {
      // Too few pairs: the correlation says which modes found none, and how alike the points leave the model's.
      if (!s.json && st == resonance::ShapeCalibrationStatus::kTooFewPairs) {
        print_correlation("with the nominal materials", *shapes, paired->nominal);
      }
      std::fprintf(stderr, "evovox: calibration %s: %s: %s\n", std::string(core::name_of(st)).c_str(), s.shapes.c_str(),
                   paired->message.c_str());
      return kExitComputationFailed;
    }
    setup.measured_hz.clear();
    for (const resonance::ModePair& p : paired->fitted) setup.measured_hz.push_back(p.measured_hz);
  }
  const resonance::CalibrationResult r = paired ? paired->result : resonance::calibrate(setup, options);
  if (r.status == resonance::CalibrationStatus::kFailed) {
    std::fprintf(stderr, "evovox: calibration failed: %s\n", r.message.c_str());
    return kExitComputationFailed;
  }
  // An estimate at the edge of its range is not a fit, nor is one whose pairs the calibrated
  // model no longer makes: no library to be used by mistake.
  const bool pairs_settled = !paired || paired->status == resonance::ShapeCalibrationStatus::kCalibrated;
  const bool write_library = r.status != resonance::CalibrationStatus::kAtBound && pairs_settled;
  if (write_library) write_file_atomically(s.out, r.calibrated.to_json_text());
  nlohmann::json parameters = nlohmann::json::array();
  for (const auto& p : r.parameters) {
    parameters.push_back({{"material", p.material_name},
                          {"field", std::string(resonance::to_string(p.field))},
                          {"unit", p.unit},
                          {"nominal", p.nominal},
                          {"estimate", p.estimate},
                          {"standard_error", p.standard_error ? nlohmann::json(*p.standard_error) : nlohmann::json(nullptr)},
                          {"lower_bound", p.lower_bound},
                          {"upper_bound", p.upper_bound},
                          {"at_bound", std::string(core::name_of(p.bound))}});
  }
  nlohmann::json modes = nlohmann::json::array();
  for (std::size_t i = 0; i < r.model_hz.size(); ++i) {
    modes.push_back({{"mode", r.modes[i]},
                     {"measured_hz", setup.measured_hz[i]},
                     {"model_hz", r.model_hz[i]},
                     {"relative_residual", r.relative_residuals[i]},
                     {"constant_ratio", i < r.constant_ratios.size() ? nlohmann::json(r.constant_ratios[i]) : nlohmann::json(nullptr)}});
  }
  nlohmann::json doc{{"status", std::string(core::name_of(r.status))},
                           {"message", r.message},
                           {"parameters", parameters},
                           {"modes", modes},
                           {"rms_relative_residual", r.rms_relative_residual},
                           {"model_mass_kg", r.model_mass_kg},
                           {"measured_mass_kg", s.mass_kg ? nlohmann::json(*s.mass_kg) : nlohmann::json(nullptr)},
                           {"covariance", r.covariance_note},
                           {"iterations", r.iterations},
                           {"modal_solves", r.solves},
                           {"seconds", r.seconds},
                           {"calibrated_library", write_library ? nlohmann::json(s.out) : nlohmann::json(nullptr)}};
  if (paired) {
    doc["pairing"] = {{"status", std::string(core::name_of(paired->status))},
                      {"message", paired->message},
                      {"fits", paired->rounds},
                      {"max_fits", s.max_fits},
                      {"min_mac", s.min_mac},
                      {"nominal", correlation_json(*shapes, paired->nominal)},
                      {"calibrated", correlation_json(*shapes, paired->calibrated)}};
  }
  if (s.json) {
    std::cout << doc.dump(2) << "\n";
  } else {
    if (paired) {
      print_correlation("with the nominal materials", *shapes, paired->nominal);
      print_correlation("with the calibrated materials", *shapes, paired->calibrated);
      std::printf("pairing %s after %d fit%s: %s\n", std::string(core::name_of(paired->status)).c_str(), paired->rounds,
                  paired->rounds == 1 ? "" : "s", paired->message.c_str());
    }
    std::printf("calibration %s after %d iterations, %d modal solves, %.2f s (%s)\n",
                std::string(core::name_of(r.status)).c_str(), r.iterations, r.solves, r.seconds, r.message.c_str());
    std::printf("%-16s %-8s %16s %16s %16s\n", "material", "field", "nominal", "estimate", "std. error");
    for (const auto& p : r.parameters) {
      char se[32] = "-";
      if (p.standard_error) std::snprintf(se, sizeof se, "%.6g", *p.standard_error);
      std::printf("%-16s %-8s %16.6g %16.6g %16s  %s%s\n", p.material_name.c_str(),
                  std::string(resonance::to_string(p.field)).c_str(), p.nominal, p.estimate, se, p.unit.c_str(),
                  p.bound == resonance::BoundReached::kNone ? ""
                  : p.bound == resonance::BoundReached::kLower ? "  (at its lower bound)"
                                                                : "  (at its upper bound)");
    }
    const bool ratios = !r.constant_ratios.empty();
    std::printf("%4s  %14s  %14s  %10s%s\n", "mode", "measured (Hz)", "model (Hz)", "residual",
                ratios ? "  constants measured / model" : "");
    for (std::size_t i = 0; i < r.model_hz.size(); ++i) {
      std::printf("%4d  %14.3f  %14.3f  %9.4f%%", r.modes[i], setup.measured_hz[i], r.model_hz[i],
                  100.0 * r.relative_residuals[i]);
      if (ratios) std::printf("  %26.5f", r.constant_ratios[i]);
      std::printf("\n");
    }
    std::printf("standard errors: %s\n", r.covariance_note.c_str());
    if (write_library) {
      std::printf("calibrated library: %s (use it with --materials)\n", s.out.c_str());
    } else {
      std::printf("no calibrated library written: %s\n", pairs_settled ? "an estimate at its bound is not a fit"
                                                                        : "the calibrated model pairs the modes otherwise");
    }
  }
  if (!pairs_settled) {
    // As for the other pairing statuses: which file's modes, and why no library; after the
    // report, not inside it, where both streams go to one place.
    std::cout.flush();
    std::fflush(stdout);
    std::fprintf(stderr, "evovox: calibration %s: %s: %s; no library written\n",
                 std::string(core::name_of(paired->status)).c_str(), s.shapes.c_str(), paired->message.c_str());
  }
  return r.status == resonance::CalibrationStatus::kConverged && pairs_settled ? kExitSuccess : kExitComputationFailed;
}

}  // namespace

Action register_calibrate_command(CLI::App& app) {
  auto s = std::make_shared<CalibrateSettings>();
  CLI::App* cmd = app.add_subcommand("calibrate", "Fit material parameters to natural frequencies measured on a printed part");
  cmd->add_option("--layout", s->layout, "Layout JSON of the printed part")->required()->check(CLI::ExistingFile);
  cmd->add_option("--materials", s->materials, "Nominal library (default: the layout's own; required for a layout that records none)");
  cmd->add_option("--measured", s->measured, "Measured frequencies (Hz): of modes 1..n (a list, CSV/text or JSON), or a table with a header naming a Hz column and a mode column, which may leave out modes the test did not show")
      ->check(CLI::ExistingFile);
  cmd->add_option("--shapes", s->shapes,
                  "Measured mode shapes (modal-fit --shapes): each measured mode is paired with the model mode of the "
                  "largest MAC at the points measured, instead of --measured's mode numbers")
      ->check(CLI::ExistingFile);
  cmd->add_option("--min-mac", s->min_mac, "With --shapes: the MAC a pair needs (0.9: the same mode)")->capture_default_str();
  cmd->add_option("--model-modes", s->model_modes,
                  "With --shapes: how many of the model's modes to pair with (default: twice the measured modes)");
  cmd->add_option("--max-fits", s->max_fits,
                  "With --shapes: fits at most, each from the pairs of the model the last one calibrated; while the "
                  "pairs still move after them, no library is written (status pairs_moving)")
      ->capture_default_str();
  cmd->add_option("--reference-at", s->reference_at,
                  "With --shapes from receptances in m/N (a calibrated hammer and accelerometer): X,Y[,Z]:DIR where "
                  "the force acted (roving accelerometer) or the response was read (roving hammer); the modal "
                  "constants then weigh the part, and E and density may be fitted together without --mass");
  cmd->add_option("--fit", s->fit, "Fields to fit, comma separated: E, density, poisson")->delimiter(',')->capture_default_str();
  cmd->add_option("--fit-materials", s->fit_materials, "Materials to fit, by name (default: every material the part uses)")
      ->delimiter(',');
  cmd->add_option("--mass", s->mass_kg, "Measured mass of the part (kg); needed to fit E and density of every material")
      ->check(kPositive);
  cmd->add_option("--clamp", s->clamp, "How the part was held: grid faces, boxes, or none (free, on soft supports)")
      ->capture_default_str();
  cmd->add_flag("--plane-strain", s->plane_strain, "2-D plane strain instead of plane stress");
  cmd->add_option("--out", s->out, "Calibrated material library (JSON) to write")->capture_default_str();
  cmd->add_flag("--json", s->json, "Machine-readable report");
  return [s, cmd]() { return run_calibrate(*s, *cmd); };
}

}  // namespace evovox::cli
