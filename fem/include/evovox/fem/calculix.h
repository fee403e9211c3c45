#pragma once
// CalculiX (ccx) interoperability: write the identical mesh as a *FREQUENCY input deck and read
// the eigenvalue table back, so results can be checked against an independent solver.

#include <span>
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

// The frequencies (Hz, "CYCLES/TIME" column) of the first eigenvalue table in a ccx .dat file.
// Throws InputError when the text holds no such table.
std::vector<double> parse_calculix_frequencies(const std::string& dat_text);

}  // namespace evovox::fem
