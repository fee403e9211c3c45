#pragma once
// The slender cantilever of the frequency-response suites (base excitation, point force):
// 240x3 voxels of 1 mm, one material (E = 1 GPa, nu = 0, 1000 kg/m^3), plane stress one voxel
// thick, clamped at x-min, 12 modes. L/h = 80, so shear and rotary inertia, which
// Euler-Bernoulli theory leaves out, lower its third and fourth natural frequencies by only 0.17
// and 0.31 %: near a resonance a response magnifies any difference of natural frequency.
// Header-only, so the fixtures library stays on the materials layer; only suites that link
// evovox::fem include it.

#include <cmath>
#include <numbers>
#include <vector>

#include "evovox/fem/mesh.h"
#include "evovox/fem/modal_model.h"
#include "support/layouts.h"

namespace evovox::test {

struct SlenderCantilever {
  static constexpr double kLength = 0.240, kHeight = 0.003, kThickness = 0.001;
  static constexpr double kYoungsModulus = 1e9, kDensity = 1000.0;

  VoxelLayout layout{{240, 3, 1}, 1e-3, MaterialIndex{1}};
  MaterialLibrary library = single_material(kYoungsModulus, 0.0, kDensity);
  fem::ModalModel model{layout, library, {}, {}, fem::ModalOptions{.mode_count = 12}};
  fem::ModalResult modes = model.solve(layout);

  // The tip's mid-height node, along y.
  std::size_t tip_dof() const { return fem::nearest_node(model.mesh(), {kLength, 0.5 * kHeight, 0.0}) * 2 + 1; }

  // Euler-Bernoulli's natural frequency (Hz) of bending mode n = 0..3: b_n L of 1 + cos cosh = 0.
  static double bending_frequency(int n) {
    constexpr double roots[] = {1.8751041, 4.6940911, 7.8547574, 10.9955407};
    const double b = roots[n] / kLength;
    return b * b * std::sqrt(kYoungsModulus * kHeight * kHeight / (12.0 * kDensity)) / (2.0 * std::numbers::pi);
  }
  // Frequencies below and between the first four resonances, where beam theory is compared:
  // 0.3 f1, half-way between each pair, 1.2 f1 and 0.85 f3.
  static std::vector<double> off_resonance_frequencies() {
    std::vector<double> f{0.3 * bending_frequency(0)};
    for (int n = 0; n < 3; ++n) f.push_back(0.5 * (bending_frequency(n) + bending_frequency(n + 1)));
    f.push_back(1.2 * bending_frequency(0));
    f.push_back(0.85 * bending_frequency(2));
    return f;
  }
};

}  // namespace evovox::test
