// Example 10: a hammer test, and the materials it tells. The printed part's frequencies read
// off its frequency response, then the moduli fitted to them.
//
// The seed's 40x10 cantilever with stiff skins is "printed" with a soft material 12 % stiffer and
// a stiff one 7 % softer than paper-two says. A hammer strikes the top corner of its free end
// along y and an accelerometer there reads the response: the receptance H (m/N, 2 % modal
// damping, 12 modes) on an analyser's even 1 Hz grid. The peaks of -Im H (quadrature picking)
// are the natural frequencies the test shows. Pairing them with the model's modes is the delicate
// step: the materials are off by several per cent, and modes of different kinds move by different
// amounts (the nominal model's nearest mode to the printed mode 8's peak is mode 9). So only the
// unambiguous pairs are fitted first; the peaks are then paired with that calibrated model's
// modes, and both Young's moduli fitted to every mode the test showed.
//
// Run: build/examples/ex10_hammer_test
// The command line gives the same for a layout file (docs/tuning.md, "Under the hammer"):
//   evovox modes --layout LAYOUT.json --frf hammer.csv --force-at 0.04,0.01 --response-at 0.04,0.01
//   evovox calibrate --layout LAYOUT.json --measured peaks.csv --fit E    (peaks.csv: mode,frequency_hz)
// Exit code 0 when every solve converged and the checks below hold.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "evovox/fem/forced_response.h"
#include "evovox/fem/modal_model.h"
#include "evovox/materials/material_library.h"
#include "evovox/resonance/calibration.h"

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

  // 2. The printed part's response at the struck corner, on a 1 Hz grid up to 50 kHz.
  fem::ModalOptions options;
  options.mode_count = 12;
  fem::ModalModel part(skins, printed, {}, {}, options);
  const fem::ModalResult truth = part.solve(skins);
  if (!truth.ok()) return 1;
  const std::size_t corner = fem::nearest_node(part.mesh(), {0.040, 0.010, 0.0}) * 2 + 1;  // its y dof
  std::vector<double> grid;
  for (int f = 1; f <= 50000; ++f) grid.push_back(f);
  const auto h = fem::receptance(part.mesh(), truth, corner, corner, grid, {.damping = fem::ModalDamping::uniform(0.02)});

  // 3. Quadrature picking: local maxima of -Im H above 1e-6 of the largest (it falls as 1/f^2).
  double largest = 0.0;
  for (const auto& v : h) largest = std::max(largest, -v.imag());
  std::vector<double> peaks;
  for (std::size_t k = 1; k + 1 < h.size(); ++k) {
    const double v = -h[k].imag();
    if (v > -h[k - 1].imag() && v >= -h[k + 1].imag() && v > 1e-6 * largest) peaks.push_back(grid[k]);
  }

  // 4. Pairing, as a test engineer does it: a peak belongs to the model's nearest mode when that
  //    mode is unambiguous (the next nearest at least three times as far); calibrate on those,
  //    then pair every peak with the calibrated model's modes, which now lie close, and fit again.
  const auto pair = [&](const MaterialLibrary& library) {
    fem::ModalModel model(skins, library, {}, {}, options);
    const fem::ModalResult modes = model.solve(skins);
    resonance::CalibrationSetup setup;
    setup.layout = skins;
    setup.library = nominal;
    if (!modes.ok()) return setup;
    for (const double peak : peaks) {
      std::vector<double> distance;
      for (const double f : modes.frequencies_hz) distance.push_back(std::abs(f - peak));
      const auto nearest = static_cast<int>(std::min_element(distance.begin(), distance.end()) - distance.begin());
      double next = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < distance.size(); ++i)
        if (static_cast<int>(i) != nearest) next = std::min(next, distance[i]);
      if (next < 3.0 * distance[static_cast<std::size_t>(nearest)]) continue;
      if (!setup.measured_modes.empty() && nearest + 1 <= setup.measured_modes.back()) continue;
      setup.measured_modes.push_back(nearest + 1);
      setup.measured_hz.push_back(peak);
    }
    return setup;
  };
  const resonance::CalibrationSetup first = pair(nominal);
  if (first.measured_hz.size() < 2) return 1;
  const resonance::CalibrationResult rough = resonance::calibrate(first, resonance::CalibrationOptions{});
  if (rough.status != resonance::CalibrationStatus::kConverged) return 1;
  const resonance::CalibrationSetup setup = pair(rough.calibrated);
  std::printf("first pairing: %zu of %zu peaks unambiguous; after the first fit: %zu\n", first.measured_hz.size(),
              peaks.size(), setup.measured_hz.size());
  std::printf("mode  peak (Hz)  printed (Hz)  peak error\n");
  bool ok = setup.measured_hz.size() > first.measured_hz.size();
  for (std::size_t i = 0; i < setup.measured_hz.size(); ++i) {
    const auto m = static_cast<std::size_t>(setup.measured_modes[i] - 1);
    const double error = setup.measured_hz[i] / truth.frequencies_hz[m] - 1.0;
    std::printf("%4d %10.0f %13.1f %10.3f%%\n", setup.measured_modes[i], setup.measured_hz[i], truth.frequencies_hz[m],
                100.0 * error);
    ok = ok && std::abs(error) < 5e-3;  // the 1 Hz grid, damping and the neighbouring modes
  }

  // 5. Calibration of both moduli from the modes the test showed.
  const resonance::CalibrationResult fit = resonance::calibrate(setup, resonance::CalibrationOptions{});
  ok = ok && fit.status == resonance::CalibrationStatus::kConverged;
  for (const auto& p : fit.parameters) {
    const double exact = as_printed[p.material - 1].youngs_modulus_pa;
    std::printf("%-5s E: nominal %.4g Pa, calibrated %.4g Pa, as printed %.4g Pa (%+.2f %%)\n", p.material_name.c_str(),
                p.nominal, p.estimate, exact, 100.0 * (p.estimate / exact - 1.0));
    // 6. Check: both moduli within 1 % of the printed part's.
    ok = ok && std::abs(p.estimate / exact - 1.0) < 0.01;
  }
  return ok ? 0 : 1;
}
