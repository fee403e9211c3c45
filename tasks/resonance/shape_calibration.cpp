#include "evovox/resonance/shape_calibration.h"

#include <memory>

#include "evovox/fem/mesh.h"
#include "evovox/materials/input_error.h"
#include "text_fields.h"

namespace evovox::resonance {
namespace {

// The part's first `count` modes with `library`; numerical failure is the result's status.
fem::ModalResult part_modes(const CalibrationSetup& setup, const MaterialLibrary& library, int count,
                            std::unique_ptr<fem::ModalModel>& model) {
  fem::ModalOptions modal;
  modal.mode_count = count;
  // A free part (on soft cords, as parts are often measured) has rigid-body modes.
  modal.skip_rigid_body_modes = setup.conditions.clamped_faces.empty() && !setup.conditions.clamp_node_if;
  try {
    model = std::make_unique<fem::ModalModel>(setup.layout, library, setup.mesh, setup.conditions, modal);
  } catch (const InputError& e) {
    // A count the part cannot give is the option's (the model says what it allows); any other
    // refusal (the layout, the supports) is the model's own.
    if (std::string(e.what()).rfind("modes = ", 0) != 0) throw;
    throw InputError("--model-modes " + std::to_string(count) + ": " + e.what());
  }
  return model->solve(setup.layout.materials());
}

bool same_pairs(const ModeCorrelation& a, const ModeCorrelation& b) {
  if (a.pairs.size() != b.pairs.size()) return false;
  for (std::size_t i = 0; i < a.pairs.size(); ++i) {
    if (a.pairs[i].measured != b.pairs[i].measured || a.pairs[i].model_mode != b.pairs[i].model_mode) return false;
  }
  return true;
}

}  // namespace

int ShapeCalibrationOptions::model_mode_count(std::size_t measured_modes) const {
  return model_modes.value_or(2 * static_cast<int>(measured_modes));
}

bool ShapeCalibrationOptions::IsValid(std::size_t measured_modes, const std::string& origin, std::string* error) const {
  if (!correlation.IsValid(error)) return false;
  const int count = model_mode_count(measured_modes);
  if (count < static_cast<int>(measured_modes) || count > 1000) {
    if (error) {
      *error = "--model-modes " + std::to_string(count) + ": allowed " + std::to_string(measured_modes) +
               " (the measured modes of " + origin + ") to 1000";
    }
    return false;
  }
  if (max_fits < 1 || max_fits > 20) {
    if (error) *error = "--max-fits " + std::to_string(max_fits) + ": allowed 1 to 20 (fits, each after a pairing)";
    return false;
  }
  return true;
}

ShapeCalibration calibrate_with_shapes(CalibrationSetup setup, const MeasuredShapes& shapes,
                                       const CalibrationOptions& options, const ShapeCalibrationOptions& pairing) {
  std::string error;
  if (!pairing.IsValid(shapes.modes.size(), shapes.origin, &error)) throw InputError(error);
  const ModeCorrelationOptions& correlation = pairing.correlation;
  const int model_modes = pairing.model_mode_count(shapes.modes.size());
  // With a reference, each pair's constants at the points (dofs found on the nominal mesh, the
  // same whatever the materials).
  std::optional<MeasuredModalConstants> constants_of_every_mode;
  if (pairing.reference) {
    const fem::Mesh mesh = fem::build_mesh(setup.layout, setup.mesh);
    MeasuredModalConstants c;
    c.point_dofs = measurement_dofs(shapes.points, mesh, shapes.origin);
    c.reference_dof = measurement_dofs({*pairing.reference}, mesh, "--reference-at").front();
    for (const MeasuredMode& m : shapes.modes) c.constants.push_back(m.shape);
    constants_of_every_mode = std::move(c);
  }
  const auto constants_of = [&](const std::vector<std::size_t>& measured) -> std::optional<MeasuredModalConstants> {
    if (!constants_of_every_mode) return std::nullopt;
    MeasuredModalConstants c = *constants_of_every_mode;
    c.constants.clear();
    for (const std::size_t i : measured) c.constants.push_back(constants_of_every_mode->constants[i]);
    return c;
  };
  {
    // The options checked with every measured mode as if paired: what is wrong with them
    // whatever the pairs (a field named twice, a scale no frequencies fix) is invalid input;
    // only fewer pairs than parameters, later, is the correlation's status.
    CalibrationSetup all = setup;
    all.measured_hz.clear();
    all.measured_modes.clear();
    std::vector<std::size_t> every;
    for (std::size_t i = 0; i < shapes.modes.size(); ++i) {
      all.measured_hz.push_back(shapes.modes[i].frequency_hz);
      all.measured_modes.push_back(static_cast<int>(i) + 1);
      every.push_back(i);
    }
    all.measured_constants = constants_of(every);
    if (!options.IsValid(all, &error)) throw InputError(error);
  }
  ShapeCalibration out;
  std::unique_ptr<fem::ModalModel> model;
  const auto correlate_with = [&](const MaterialLibrary& library, ModeCorrelation& into) {
    const fem::ModalResult modes = part_modes(setup, library, model_modes, model);
    if (!modes.ok()) {
      out.status = ShapeCalibrationStatus::kSolveFailed;
      out.message = "the modal solve for the correlation failed: " + modes.message;
      return false;
    }
    into = correlate_modes(shapes, model->mesh(), modes, correlation);
    return true;
  };
  if (!correlate_with(setup.library, out.nominal)) return out;
  out.calibrated = out.nominal;
  for (out.rounds = 1; out.rounds <= pairing.max_fits; ++out.rounds) {
    const ModeCorrelation pairs = out.calibrated;
    setup.measured_hz.clear();
    setup.measured_modes.clear();
    std::vector<std::size_t> measured;
    for (const ModePair& p : pairs.pairs) {
      setup.measured_hz.push_back(p.measured_hz);
      setup.measured_modes.push_back(p.model_mode);
      measured.push_back(p.measured);
    }
    setup.measured_constants = constants_of(measured);
    std::string why;
    if (!options.IsValid(setup, &why)) {
      // Too few pairs for the parameters: a status, with what the correlation found.
      out.status = ShapeCalibrationStatus::kTooFewPairs;
      out.message = std::to_string(pairs.pairs.size()) + " of " + std::to_string(shapes.modes.size()) +
                    " measured modes pair with a model mode at MAC >= " + detail::format_number(correlation.min_mac) + ": " + why;
      out.rounds -= 1;
      return out;
    }
    out.result = calibrate(setup, options);
    out.fitted = pairs.pairs;
    if (out.result.status == CalibrationStatus::kFailed) {
      out.status = ShapeCalibrationStatus::kFitFailed;
      out.message = "the fit failed: " + out.result.message;
      return out;
    }
    if (!correlate_with(out.result.calibrated, out.calibrated)) return out;
    if (same_pairs(pairs, out.calibrated)) {
      out.status = ShapeCalibrationStatus::kCalibrated;
      out.message = "the calibrated model pairs the measured modes as the fit did";
      return out;
    }
  }
  out.rounds = pairing.max_fits;
  out.status = ShapeCalibrationStatus::kPairsMoving;
  out.message = "after " + std::to_string(pairing.max_fits) + (pairing.max_fits == 1 ? " fit" : " fits") +
                " the calibrated model still pairs the measured modes differently from the last fit (--max-fits)";
  return out;
}

}  // namespace evovox::resonance
