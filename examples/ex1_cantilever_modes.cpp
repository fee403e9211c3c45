// Example 1: natural frequencies of the seed's two-material cantilever.
//
// Shows how to build a ModalModel once for a fixed envelope (a 40x10 beam of 1 mm voxels,
// clamped at x-min, the setting of Cheney 2017 chapter 7) and re-evaluate it for new material
// layouts, as an optimizer does, with the previous result as a warm start.
//
// Run: build/examples/ex1_cantilever_modes
// Exit code 0 when every solve converged and the checks below hold.

#include <cstdio>

#include "evovox/fem/mac.h"
#include "evovox/fem/modal_model.h"
#include "evovox/materials/material_library.h"

int main() {
  using namespace evovox;

  // 1. The materials: soft (1 GPa) and stiff (10 GPa), nu = 0.3, as in section 7.3.2.
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const MaterialIndex soft = static_cast<MaterialIndex>(*library.find("soft"));
  const MaterialIndex stiff = static_cast<MaterialIndex>(*library.find("stiff"));

  // 2. The envelope: every voxel of the 40x10 grid is part of the beam.
  const VoxelLayout envelope({40, 10, 1}, 1e-3, soft);

  // 3. The model: Q8 plane-stress mesh (400 elements, 1301 nodes), x-min clamped, 10 modes.
  fem::ModalModel model(envelope, library);

  // 4. A layout: a stiff core along the neutral axis, soft skins.
  VoxelLayout core = envelope;
  for (int x = 0; x < 40; ++x)
    for (int y = 3; y < 7; ++y) core.set(x, y, 0, stiff);
  const fem::ModalResult core_modes = model.solve(core);
  if (!core_modes.ok()) return 1;

  // 5. The same beam with stiff skins instead: bending stiffness grows, so does f1.
  VoxelLayout skins = envelope;
  for (int x = 0; x < 40; ++x)
    for (int y : {0, 1, 8, 9}) skins.set(x, y, 0, stiff);
  const fem::ModalResult skin_modes = model.solve(skins, &core_modes);
  if (!skin_modes.ok()) return 1;

  std::printf("mode   core (Hz)   skins (Hz)   MAC\n");
  const Eigen::MatrixXd mac = fem::modal_assurance_criterion(core_modes.mode_shapes, skin_modes.mode_shapes);
  for (int i = 0; i < 10; ++i) {
    std::printf("%4d %11.1f %12.1f %6.3f\n", i + 1, core_modes.frequencies_hz[i], skin_modes.frequencies_hz[i], mac(i, i));
  }
  // 6. Check: stiff skins carry bending better than a stiff core of the same area.
  return skin_modes.frequencies_hz[0] > core_modes.frequencies_hz[0] ? 0 : 1;
}
