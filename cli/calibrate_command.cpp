// evovox calibrate: fit material parameters so that the model of a printed part reproduces the
// natural frequencies measured on it (tasks/resonance/calibration.h), and write the calibrated
// library for every other command.

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "number_checks.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/grading.h"
#include "evovox/materials/input_error.h"
#include "evovox/resonance/calibration.h"
#include "evovox/resonance/resonance_task.h"
#include "evovox/runs/clamp_spec.h"

namespace evovox::cli {
namespace {

struct CalibrateSettings {
  std::string layout;
  std::string materials;
  std::string measured;
  std::vector<std::string> fit{"E"};
  std::vector<std::string> fit_materials;
  std::optional<double> mass_kg;
  std::vector<std::string> clamp{"x-min"};
  bool plane_strain = false;
  std::string out = "calibrated-materials.json";
  bool json = false;
};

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
  // A table's mode column may leave out modes the test did not show.
  resonance::NumberedFrequencies measured = resonance::load_numbered_frequencies(s.measured, "measured frequency");
  setup.measured_hz = std::move(measured.hz);
  setup.measured_modes = std::move(measured.modes);
  setup.measured_mass_kg = s.mass_kg;
  setup.measured_origin = "--measured " + s.measured;

  // 2. What to fit.
  resonance::CalibrationOptions options;
  options.fields.clear();
  for (const std::string& f : s.fit) options.fields.push_back(resonance::parse_material_field(f, "--fit"));
  for (const std::string& name : s.fit_materials) {
    const auto index = setup.library.find(name);
    if (!index) throw InputError("--fit-materials: '" + name + "' is not a material of '" + setup.library.name() + "'");
    options.materials.push_back(static_cast<MaterialIndex>(*index));
  }

  // 3. The fit, then the calibrated library and the report.
  prepare_output_file(s.out, "--out");
  const resonance::CalibrationResult r = resonance::calibrate(setup, options);
  if (r.status == resonance::CalibrationStatus::kFailed) {
    std::fprintf(stderr, "evovox: calibration failed: %s\n", r.message.c_str());
    return kExitComputationFailed;
  }
  // An estimate at the edge of its range is not a fit: no library to be used by mistake.
  const bool write_library = r.status != resonance::CalibrationStatus::kAtBound;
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
                     {"relative_residual", r.relative_residuals[i]}});
  }
  const nlohmann::json doc{{"status", std::string(core::name_of(r.status))},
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
  if (s.json) {
    std::cout << doc.dump(2) << "\n";
  } else {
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
    std::printf("%4s  %14s  %14s  %10s\n", "mode", "measured (Hz)", "model (Hz)", "residual");
    for (std::size_t i = 0; i < r.model_hz.size(); ++i) {
      std::printf("%4d  %14.3f  %14.3f  %9.4f%%\n", r.modes[i], setup.measured_hz[i], r.model_hz[i],
                  100.0 * r.relative_residuals[i]);
    }
    std::printf("standard errors: %s\n", r.covariance_note.c_str());
    if (write_library) {
      std::printf("calibrated library: %s (use it with --materials)\n", s.out.c_str());
    } else {
      std::printf("no calibrated library written: an estimate at its bound is not a fit\n");
    }
  }
  return r.status == resonance::CalibrationStatus::kConverged ? kExitSuccess : kExitComputationFailed;
}

}  // namespace

Action register_calibrate_command(CLI::App& app) {
  auto s = std::make_shared<CalibrateSettings>();
  CLI::App* cmd = app.add_subcommand("calibrate", "Fit material parameters to natural frequencies measured on a printed part");
  cmd->add_option("--layout", s->layout, "Layout JSON of the printed part")->required()->check(CLI::ExistingFile);
  cmd->add_option("--materials", s->materials, "Nominal library (default: the layout's own; required for a layout that records none)");
  cmd->add_option("--measured", s->measured, "Measured frequencies (Hz): of modes 1..n (a list, CSV/text or JSON), or a table with a header naming a Hz column and a mode column, which may leave out modes the test did not show")
      ->required()
      ->check(CLI::ExistingFile);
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
