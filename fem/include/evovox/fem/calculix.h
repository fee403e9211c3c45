#pragma once
// CalculiX (ccx) interoperability: write the identical mesh as a *FREQUENCY input deck and read
// the eigenvalue table back, so results can be checked against an independent solver.

#include <array>
#include <span>
#include <utility>
#include <string>
#include <vector>

#include "evovox/fem/mesh.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::fem {

// ccx element name for a mesh: CPS8/CPE8 (Q8 plane stress/strain), CPS4/CPE4, C3D20, C3D8.
std::string calculix_element_name(const Mesh& mesh);

// An input deck computing the lowest `modes` eigenfrequencies, in SI units, one element set per
// material, clamped nodes fixed in every direction.
std::string write_calculix_frequency_deck(const Mesh& mesh, const std::vector<char>& clamped_nodes,
                                          const MaterialLibrary& library,
                                          std::span<const MaterialIndex> voxel_materials, int modes);

// A linear static step: gravity along -z (m/s^2) and a uniform temperature rise (K) acting on
// every material's thermal expansion coefficient, clamped nodes fixed in every direction; every
// node's displacement is printed to the .dat file (parse_calculix_displacements).
struct CalculixStaticLoad {
  double gravity_m_per_s2 = 0.0;
  double temperature_rise_k = 0.0;
  // Further single-direction supports (node index, direction 0..2), e.g. a statically
  // determinate set that removes only the rigid motions of a free body.
  std::vector<std::pair<std::size_t, int>> fixed_directions;
};
std::string write_calculix_static_deck(const Mesh& mesh, const std::vector<char>& clamped_nodes,
                                       const MaterialLibrary& library, std::span<const MaterialIndex> voxel_materials,
                                       const CalculixStaticLoad& load);

// Node displacements (m, one entry per node of the mesh, in node order) from the first
// "displacements" table of a ccx .dat file. Throws InputError when the table is missing or
// does not cover `node_count` nodes.
std::vector<std::array<double, 3>> parse_calculix_displacements(const std::string& dat_text, std::size_t node_count);

// The frequencies (Hz, "CYCLES/TIME" column) of the first eigenvalue table in a ccx .dat file.
// Throws InputError when the text holds no such table.
std::vector<double> parse_calculix_frequencies(const std::string& dat_text);

// The effective modal masses ccx prints after the eigenvalue table: one row per mode of six
// columns (x, y, z translation in kg; rotations about the x, y, z axes through the origin in
// kg m^2), and the totals (the "TOTAL EFFECTIVE MASS" table, r^T M r over the free dofs).
// Throws InputError when the text holds no such table.
struct CalculixEffectiveMasses {
  std::vector<std::array<double, 6>> modes;
  std::array<double, 6> totals{};
};
CalculixEffectiveMasses parse_calculix_effective_masses(const std::string& dat_text);

}  // namespace evovox::fem
