// Example 4: from an existing part to a printable multi-material part.
//
// Shows the engineer's path of chapter 7 ("a pre-existing object shape" tuned, then printed):
// voxelise the closed mesh of a small turbine-blade-like part (data/parts/blade.stl, made by
// scripts/make_blade.py), tune the materials inside that fixed shape towards target frequencies
// with CPPN-NEAT, and export the result as one STL per material and a 3MF, checked with CGAL.
//
// Run: build/examples/ex4_blade_envelope [output directory, default: ./ex4-output]
// Exit code 0 when every exported body is a closed, manifold solid holding exactly its voxels.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "evovox/geometry/layout_export.h"
#include "evovox/geometry/mesh_io.h"
#include "evovox/geometry/surface_check.h"
#include "evovox/geometry/three_mf.h"
#include "evovox/geometry/voxelize.h"
#include "evovox/core/evaluation_pool.h"
#include "evovox/engines/cppn_evolution.h"
#include "evovox/resonance/resonance_task.h"

int main(int argc, char** argv) {
  using namespace evovox;
  const std::filesystem::path out = argc > 1 ? argv[1] : "ex4-output";
  std::filesystem::create_directories(out);

  // 1. Voxelise the part: 20 voxels along its 60 mm span (3 mm voxels), coordinates in mm.
  geometry::VoxelizeOptions voxelize;
  voxelize.resolution = 20;
  const geometry::VoxelizeResult part =
      geometry::voxelize_file(std::string(EVOVOX_SOURCE_DIR) + "/data/parts/blade.stl", 1e-3, voxelize);
  std::printf("envelope: %dx%dx%d voxels of %.1f mm, %zu inside\n", part.layout.size().nx, part.layout.size().ny,
              part.layout.size().nz, part.layout.voxel_size_m() * 1e3, part.inside_voxels);

  // 2. The tuning problem: clamped at the root (x-min), the first 3 modes, paper-two materials.
  resonance::ResonanceSetup setup;
  setup.envelope = part.layout;
  setup.library = MaterialLibrary::builtin("paper-two");
  setup.modal.mode_count = 3;
  setup.targets_hz.assign(3, 1.0);  // placeholder until the bounds are known
  const resonance::FrequencyBounds bounds = resonance::frequency_bounds(setup);
  setup.targets_hz = resonance::generate_profile(bounds, 3);
  const resonance::ResonanceTask task(setup);

  // 3. A few generations of CPPN-NEAT, keeping every voxel of the part filled.
  const cppn::DecoderSpec decoder{cppn::DecoderKind::kStiffOrSoft, {1, 2}, setup.envelope};
  engines::NeatOptions neat;
  neat.population_size = 8;
  core::EvaluationPool pool(task, 2);
  engines::CppnEvolution evolution(neat, cppn::chapter7_inputs(), decoder, part.layout.size(),
                                   part.layout.voxel_size_m(), pool, 1);
  for (int g = 0; g < 4; ++g) evolution.step();
  const auto& best = *evolution.best();
  for (int i = 0; i < 3; ++i) {
    std::printf("mode %d: target %.1f Hz, achieved %.1f Hz (%+.2f%%)\n", i + 1, setup.targets_hz[static_cast<std::size_t>(i)],
                best.evaluation.measurements[static_cast<std::size_t>(i)],
                100.0 * best.evaluation.objectives[static_cast<std::size_t>(i)]);
  }

  // 4. Export: one closed body per material, in millimetres, as STL files and one 3MF.
  const auto bodies = geometry::material_bodies(best.phenotype, setup.library);
  bool valid = true;
  for (const geometry::MaterialBody& body : bodies) {
    geometry::write_stl(body.surface, out / ("blade_" + body.name + ".stl"));
    const geometry::SurfaceCheck check = geometry::check_surface(body.surface);
    const auto m = static_cast<MaterialIndex>(*setup.library.find(body.name));
    const auto voxels = std::count(best.phenotype.materials().begin(), best.phenotype.materials().end(), m);
    const double expected_mm3 = static_cast<double>(voxels) * std::pow(best.phenotype.voxel_size_m() * 1e3, 3);
    std::printf("%s: %zu triangles, %s, volume %.1f mm^3 (expected %.1f)\n", body.name.c_str(),
                body.surface.triangle_count(), check.ok() ? "valid solid" : "INVALID", check.volume, expected_mm3);
    valid = valid && check.ok() && std::abs(check.volume - expected_mm3) < 1e-6 * expected_mm3;
  }
  geometry::write_3mf(bodies, out / "blade.3mf");
  std::printf("wrote %s\n", (out / "blade.3mf").c_str());
  return valid ? 0 : 1;
}
