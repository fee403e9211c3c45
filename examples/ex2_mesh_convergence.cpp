// Example 2: mesh convergence of the first frequencies of a random two-material beam.
//
// Shows the refinement option (k x k elements per voxel) and the difference between linear
// (Q4) and quadratic (Q8) elements: Q8 converges fast from above, Q4 is far too stiff in bending.
//
// Run: build/examples/ex2_mesh_convergence
// Exit code 0 when every solve converged and both sequences decrease.

#include <cstdio>
#include <random>

#include "evovox/fem/modal_model.h"
#include "evovox/materials/material_library.h"

int main() {
  using namespace evovox;

  // 1. A random 20x5 layout of the paper's two materials.
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  VoxelLayout layout({20, 5, 1}, 1e-3, MaterialIndex{1});
  std::mt19937 rng(42);
  for (auto& m : layout.materials()) m = static_cast<MaterialIndex>(1 + rng() % 2);

  // 2. Solve on nested meshes for both element orders.
  bool ok = true;
  std::printf("elements/voxel   f1 Q4 (Hz)   f1 Q8 (Hz)\n");
  double previous_q4 = 1e300, previous_q8 = 1e300;
  for (int k : {1, 2, 4}) {
    double f1[2] = {0, 0};
    for (int order = 0; order < 2; ++order) {
      fem::MeshOptions mesh_options;
      mesh_options.order = order == 0 ? fem::ElementOrder::kLinear : fem::ElementOrder::kQuadratic;
      mesh_options.refinement = k;
      fem::ModalOptions options;
      options.mode_count = 3;
      fem::ModalModel model(layout, library, mesh_options, {}, options);
      const fem::ModalResult result = model.solve(layout);
      ok = ok && result.ok();
      f1[order] = result.frequencies_hz.empty() ? 0.0 : result.frequencies_hz[0];
    }
    std::printf("%14d %12.2f %12.2f\n", k * k, f1[0], f1[1]);
    // 3. Check: both decrease monotonically under nested refinement (Rayleigh-Ritz bound).
    ok = ok && f1[0] < previous_q4 && f1[1] < previous_q8;
    previous_q4 = f1[0];
    previous_q8 = f1[1];
  }
  return ok ? 0 : 1;
}
