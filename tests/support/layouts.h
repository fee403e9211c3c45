#pragma once
// Layouts and libraries the test suites share: random layouts for property sweeps, and small
// material libraries with round numbers.

#include <string>
#include <vector>

#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::test {

struct RandomLayoutOptions {
  int materials = 2;            // indices 1..materials, uniformly
  double empty_fraction = 0.0;  // chance that a voxel is left empty
  double voxel_size_m = 1e-3;
};

// A reproducible random layout: the same seed gives the same layout on every platform
// (std::mt19937 is fully specified; no distribution object is involved).
VoxelLayout random_layout(GridSize size, unsigned seed, const RandomLayoutOptions& options = {});

// Two linear-elastic materials of equal density (1000 kg/m^3): soft E = 1 GPa, stiff E = 10 GPa.
MaterialLibrary two_materials(double poisson_ratio);

// Two materials of different densities (light: E = 1 GPa, 800 kg/m^3; heavy: E = 10 GPa,
// 2500 kg/m^3; nu = 0.3), for checks that must weigh each voxel by its own density.
MaterialLibrary two_densities();

// One material with the given properties.
MaterialLibrary single_material(double youngs_modulus_pa, double poisson_ratio, double density_kg_per_m3);

}  // namespace evovox::test
