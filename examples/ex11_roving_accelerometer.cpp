// Example 11: a roving accelerometer, and modes paired by their shapes. The part of example 10
// (the seed's 40x10 cantilever with stiff skins, printed with a soft material 12 % stiffer and a
// stiff one 7 % softer than paper-two says) is struck at the top corner of its free end along y,
// and the accelerometer is moved along the top edge: eight responses, fitted together, give each
// mode's frequency, damping and shape. Paired with the nominal model's modes by frequency, the
// peak of the printed mode 8 goes to mode 9 and the calibration is several per cent off; paired
// by shape (the modal assurance criterion), it goes to mode 8, and both moduli come back. The
// receptances are in m/N, so the modal constants weigh the part too: with the hammer's point as
// reference, E and density of both materials are fitted without the part's mass.
//
// Run: build/examples/ex11_roving_accelerometer
// The command line gives the same for a layout file (docs/tuning.md, "Pairing by shape"):
//   evovox modes --layout LAYOUT.json --force-at 0.04,0.01 --frf p1.csv --response-at X1,0.01 ... --frf pn.csv --response-at Xn,0.01
//   evovox modal-fit p1.csv ... pn.csv --response-at X1,0.01:y ... --shapes shapes.csv
//   evovox calibrate --layout LAYOUT.json --shapes shapes.csv --fit E
//   evovox calibrate --layout LAYOUT.json --shapes shapes.csv --fit E,density --reference-at 0.04,0.01:y
// Exit code 0 when every solve and fit converged and the checks below hold.

#include <cmath>
#include <cstdio>
#include <vector>

#include "evovox/fem/forced_response.h"
#include "evovox/fem/modal_model.h"
#include "evovox/materials/material_library.h"
#include "evovox/resonance/calibration.h"
#include "evovox/resonance/modal_fit.h"
#include "evovox/resonance/shape_calibration.h"

int main() {
  using namespace evovox;

  // 1. The nominal library, the part as printed, and the layout.
  const MaterialLibrary nominal = MaterialLibrary::builtin("paper-two");
  std::vector<Material> as_printed = nominal.materials();
  as_printed[0].youngs_modulus_pa *= 1.12;  // soft
  as_printed[1].youngs_modulus_pa *= 0.93;  // stiff
  const MaterialLibrary printed("as printed", "", as_printed);
  VoxelLayout skins({40, 10, 1}, 1e-3, MaterialIndex{1});
  for (int x = 0; x < 40; ++x)
    for (int y : {0, 1, 8, 9}) skins.set(x, y, 0, MaterialIndex{2});
  fem::ModalOptions options;
  options.mode_count = 12;
  fem::ModalModel part(skins, printed, {}, {}, options);
  const fem::ModalResult truth = part.solve(skins);
  fem::ModalModel model(skins, nominal, {}, {}, options);
  const fem::ModalResult modes = model.solve(skins);
  if (!truth.ok() || !modes.ok()) return 1;

  // 2. The test: the hammer at the corner, the accelerometer at eight points of the top edge,
  //    each response on a 2 Hz grid to 46 kHz with 2 % modal damping.
  const std::size_t hammer = fem::nearest_node(part.mesh(), {0.040, 0.010, 0.0}) * 2 + 1;  // its y dof
  std::vector<double> grid;
  for (double f = 2.0; f <= 46000.0; f += 2.0) grid.push_back(f);
  std::vector<resonance::MeasuredFrf> responses;
  resonance::MeasuredShapes shapes;
  shapes.origin = "the roving test";
  for (int k = 1; k <= 8; ++k) {
    const resonance::MeasurementPoint point{{0.005 * k, 0.010, 0.0}, 1};
    shapes.points.push_back(point);
    const std::size_t at = fem::nearest_node(part.mesh(), point.position_m) * 2 + 1;
    resonance::MeasuredFrf frf;
    frf.frequency_hz = grid;
    frf.value = fem::receptance(part.mesh(), truth, at, hammer, grid, {.damping = fem::ModalDamping::uniform(0.02)});
    responses.push_back(std::move(frf));
  }

  // 3. The eight responses fitted together: one frequency and damping per mode, a modal
  //    constant at each point, which across the points is the mode's shape. A narrow window
  //    keeps the printed mode 9, 5.7 % above mode 8 and making no peak, out of mode 8's fit.
  resonance::ModalFitOptions fit_options;
  fit_options.window_half_widths = 1.5;
  const resonance::ModalFitSummary fit = resonance::fit_modes(responses, fit_options);
  if (fit.status != resonance::ModalFitStatus::kConverged) return 1;
  for (const resonance::IdentifiedMode& m : fit.modes) {
    resonance::MeasuredMode measured;
    measured.frequency_hz = m.frequency_hz;
    for (const resonance::ModalResidue& a : m.responses) measured.shape.push_back(a.modal_constant);
    shapes.modes.push_back(measured);
  }
  std::printf("%zu modes fitted to %zu responses (%zu points, %.2f s)\n", fit.modes.size(), responses.size(), fit.points,
              fit.seconds);

  // 4. Paired by frequency: each fitted mode taken for the nominal model's nearest.
  resonance::CalibrationSetup by_frequency;
  by_frequency.layout = skins;
  by_frequency.library = nominal;
  for (const resonance::MeasuredMode& m : shapes.modes) {
    std::size_t nearest = 0;
    for (std::size_t i = 1; i < modes.frequencies_hz.size(); ++i)
      if (std::abs(modes.frequencies_hz[i] - m.frequency_hz) < std::abs(modes.frequencies_hz[nearest] - m.frequency_hz)) nearest = i;
    by_frequency.measured_modes.push_back(static_cast<int>(nearest) + 1);
    by_frequency.measured_hz.push_back(m.frequency_hz);
  }
  const resonance::CalibrationResult frequency_fit = resonance::calibrate(by_frequency, {});

  // 5. Paired by shape, then calibrated (and paired again with the calibrated model).
  resonance::CalibrationSetup setup;
  setup.layout = skins;
  setup.library = nominal;
  resonance::ShapeCalibrationOptions pairing;
  pairing.model_modes = 12;  // the model's first twelve modes to pair with
  const resonance::ShapeCalibration shape_fit = resonance::calibrate_with_shapes(setup, shapes, {}, pairing);
  if (shape_fit.status != resonance::ShapeCalibrationStatus::kCalibrated ||
      shape_fit.result.status != resonance::CalibrationStatus::kConverged) {
    return 1;
  }
  std::printf("fitted (Hz)  printed (Hz)  by frequency  by shape (MAC)\n");
  bool ok = true;
  for (std::size_t i = 0; i < shapes.modes.size(); ++i) {
    const resonance::ModePair* pair = nullptr;
    for (const resonance::ModePair& p : shape_fit.nominal.pairs)
      if (p.measured == i) pair = &p;
    if (!pair) {
      std::printf("%11.1f  unpaired by shape\n", shapes.modes[i].frequency_hz);
      ok = false;
      continue;
    }
    const double printed_hz = truth.frequencies_hz[static_cast<std::size_t>(pair->model_mode - 1)];
    std::printf("%11.1f %13.1f %13d %9d (%.4f)\n", shapes.modes[i].frequency_hz, printed_hz, by_frequency.measured_modes[i],
                pair->model_mode, pair->mac);
    // 6. Check: each pair is the printed part's own mode (the fitted frequency within 0.1 % of it).
    ok = ok && std::abs(shapes.modes[i].frequency_hz / printed_hz - 1.0) < 1e-3;
  }
  const auto report = [&](const char* how, const resonance::CalibrationResult& r) {
    for (const auto& p : r.parameters) {
      const double exact = as_printed[p.material - 1].youngs_modulus_pa;
      std::printf("%-13s %-5s E: calibrated %.4g Pa, as printed %.4g Pa (%+.3f %%)\n", how, p.material_name.c_str(), p.estimate,
                  exact, 100.0 * (p.estimate / exact - 1.0));
    }
  };
  report("by frequency:", frequency_fit);
  report("by shape:", shape_fit.result);
  // 7. Check: by shape, both moduli within 0.1 % of the printed part's; by frequency, not.
  bool frequency_off = false;
  for (std::size_t k = 0; k < shape_fit.result.parameters.size(); ++k) {
    const auto& p = shape_fit.result.parameters[k];
    const double exact = as_printed[p.material - 1].youngs_modulus_pa;
    ok = ok && std::abs(p.estimate / exact - 1.0) < 1e-3;
    if (k < frequency_fit.parameters.size()) {
      frequency_off = frequency_off || std::abs(frequency_fit.parameters[k].estimate / exact - 1.0) > 0.01;
    }
  }

  // 8. Weighed by the constants: the hammer's point and direction as the reference, E and
  //    density of both materials fitted together, no mass given.
  resonance::CalibrationOptions both;
  both.fields = {resonance::MaterialField::kYoungsModulus, resonance::MaterialField::kDensity};
  pairing.reference = resonance::MeasurementPoint{{0.040, 0.010, 0.0}, 1};
  const resonance::ShapeCalibration weighed = resonance::calibrate_with_shapes(setup, shapes, both, pairing);
  if (weighed.status != resonance::ShapeCalibrationStatus::kCalibrated ||
      weighed.result.status != resonance::CalibrationStatus::kConverged) {
    return 1;
  }
  for (const auto& p : weighed.result.parameters) {
    const bool density = p.field == resonance::MaterialField::kDensity;
    const Material& exact = as_printed[p.material - 1];
    const double value = density ? exact.density_kg_per_m3 : exact.youngs_modulus_pa;
    std::printf("weighed:      %-5s %-7s calibrated %.5g, as printed %.5g %s (%+.3f %%)\n", p.material_name.c_str(),
                density ? "density" : "E", p.estimate, value, p.unit.c_str(), 100.0 * (p.estimate / value - 1.0));
    // 9. Check: every estimate within 1 % of the printed part's.
    ok = ok && std::abs(p.estimate / value - 1.0) < 0.01;
  }
  return ok && frequency_off ? 0 : 1;
}
