#include "support/layouts.h"

#include <random>

namespace evovox::test {

VoxelLayout random_layout(GridSize size, unsigned seed, const RandomLayoutOptions& options) {
  std::mt19937 rng(seed);
  VoxelLayout layout(size, options.voxel_size_m);
  const auto unit = [&rng]() { return static_cast<double>(rng()) / 4294967296.0; };
  for (auto& m : layout.materials()) {
    const bool empty = options.empty_fraction > 0.0 && unit() < options.empty_fraction;
    m = empty ? kEmptyVoxel : static_cast<MaterialIndex>(1 + rng() % static_cast<unsigned>(options.materials));
  }
  return layout;
}

MaterialLibrary two_materials(double poisson_ratio) {
  Material soft{"soft", 1e9, poisson_ratio, 1000.0, {}, "test"};
  Material stiff{"stiff", 1e10, poisson_ratio, 1000.0, {}, "test"};
  return MaterialLibrary("two", "", {soft, stiff});
}

MaterialLibrary two_densities() {
  const Material light{"light", 1e9, 0.3, 800.0, {}, "test"};
  const Material heavy{"heavy", 1e10, 0.3, 2500.0, {}, "test"};
  return MaterialLibrary("densities", "", {light, heavy});
}

MaterialLibrary single_material(double youngs_modulus_pa, double poisson_ratio, double density_kg_per_m3) {
  Material m;
  m.name = "m";
  m.youngs_modulus_pa = youngs_modulus_pa;
  m.poisson_ratio = poisson_ratio;
  m.density_kg_per_m3 = density_kg_per_m3;
  return MaterialLibrary("single", "", {m});
}

}  // namespace evovox::test
