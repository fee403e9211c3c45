// Example 9: a part on a shaker. Which of its modes does a base excitation drive, and how hard?
//
// The seed's 40x10 cantilever with stiff skins, clamped at x-min to a table that shakes along y:
// each mode's effective mass (the share of the part it moves with the table) and the
// transmissibility of the free end's mid-point (its motion over the table's, 2 % modal
// damping), by modal superposition of 12 modes. Modes that carry no y-mass (extension modes)
// do not resonate however close the shaker comes; the first bending mode makes the highest peak.
//
// Run: build/examples/ex9_shaker_test
// The command line gives the same for a layout file:
//   evovox modes --layout LAYOUT.json --modes 12 --effective-mass --frf frf.csv --damping 0.02
// Exit code 0 when every solve converged and the checks below hold.

#include <cmath>
#include <cstdio>
#include <vector>

#include "evovox/fem/base_excitation.h"
#include "evovox/fem/modal_model.h"
#include "evovox/fem/modal_participation.h"
#include "evovox/materials/material_library.h"

int main() {
  using namespace evovox;

  // 1. Materials and layout: paper-two's soft beam with two stiff voxel rows at each face.
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const auto soft = static_cast<MaterialIndex>(*library.find("soft"));
  const auto stiff = static_cast<MaterialIndex>(*library.find("stiff"));
  VoxelLayout skins({40, 10, 1}, 1e-3, soft);
  for (int x = 0; x < 40; ++x)
    for (int y : {0, 1, 8, 9}) skins.set(x, y, 0, stiff);

  // 2. The modes: 12 of them, so that the sum is accurate over the first ten.
  fem::ModalOptions options;
  options.mode_count = 12;
  fem::ModalModel model(skins, library, {}, {}, options);
  const fem::ModalResult modes = model.solve(skins);
  if (!modes.ok()) return 1;

  // 3. Effective masses: the share of the free part's y-mass each mode moves with the table.
  const fem::ModalParticipation participation = fem::modal_participation(model, skins.materials(), modes);
  const Eigen::MatrixXd shares = participation.fractions();
  const Eigen::Index y = 1;  // motions are x, y, rz in 2-D

  // 4. The transmissibility of the free end's mid-point at each natural frequency, with 2 % and
  //    with 1 % damping: at a resonance it is limited by damping alone, so halving the damping
  //    doubles it; where the mode is not driven, damping hardly matters.
  const std::size_t tip = fem::nearest_node(model.mesh(), {0.040, 0.005, 0.0}) * 2 + 1;  // its y dof
  std::vector<double> at;
  for (int i = 0; i < 10; ++i) at.push_back(modes.frequencies_hz[static_cast<std::size_t>(i)]);
  fem::BaseExcitationOptions shaker;
  shaker.direction = fem::RigidMotion::kY;
  shaker.damping = fem::ModalDamping::uniform(0.02);
  const auto t2 = fem::base_transmissibility(model.mesh(), modes, participation, tip, at, shaker);
  shaker.damping = fem::ModalDamping::uniform(0.01);
  const auto t1 = fem::base_transmissibility(model.mesh(), modes, participation, tip, at, shaker);

  std::printf("mode  frequency (Hz)  y-mass (%%)  |T| (2 %% damping)  |T| (1 %%)\n");
  for (std::size_t i = 0; i < 10; ++i) {
    std::printf("%4zu %15.1f %11.3f %18.2f %10.2f\n", i + 1, at[i], 100.0 * shares(static_cast<Eigen::Index>(i), y),
                std::abs(t2[i]), std::abs(t1[i]));
  }

  // 5. Checks: the first mode carries the most y-mass and makes the highest peak; every mode that
  //    moves at least 1 % of the y-mass resonates (halving the damping raises |T| by over 1.5
  //    times), and one that moves below 0.01 % does not (|T| changes by less than 10 %).
  bool ok = true;
  for (std::size_t i = 0; i < 10; ++i) {
    const double share = shares(static_cast<Eigen::Index>(i), y);
    const double gain = std::abs(t1[i]) / std::abs(t2[i]);
    if (i > 0) ok = ok && shares(0, y) > share && std::abs(t2[0]) > std::abs(t2[i]);
    if (share > 0.01) ok = ok && gain > 1.5;
    if (share < 1e-4) ok = ok && std::abs(gain - 1.0) < 0.1;
  }
  return ok ? 0 : 1;
}
