#pragma once
// CalculiX (ccx) interoperability: write the identical mesh as a *FREQUENCY input deck and read
// the eigenvalue table back, so results can be checked against an independent solver.

#include <array>
#include <complex>
#include <span>
#include <utility>
#include <string>
#include <vector>

#include "evovox/fem/mesh.h"
#include "evovox/fem/modal_damping.h"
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

// The frequency sweep of a harmonic deck: a *FREQUENCY step (STORAGE=YES) of `modes` modes, then
// *STEADY STATE DYNAMICS over [low_hz, high_hz], ccx placing `points_per_interval` frequencies
// between each pair of natural frequencies, the modes damped as `damping` says (*MODAL DAMPING: a
// ratio per mode range, or RAYLEIGH's alpha and beta).
struct CalculixHarmonicSweep {
  int modes = 10;
  double low_hz = 0.0;
  double high_hz = 0.0;
  int points_per_interval = 5;
  ModalDamping damping = ModalDamping::uniform(0.0);
};

// That sweep with the clamped nodes moving harmonically with unit displacement along `direction`
// (0..2; *BASE MOTION), and `node`'s displacement printed at each frequency. ccx's plane elements (expanded to bricks) do not take base motion (they
// answer with zero): use 3-D meshes. ccx damps the absolute velocity, including the supports'
// rigid motion, where base_excitation.h damps the motion relative to the supports (material
// damping): the two agree undamped and differ by O(zeta) with damping.
struct CalculixBaseMotion {
  CalculixHarmonicSweep sweep;
  int direction = 1;
  std::size_t node = 0;
};
std::string write_calculix_base_motion_deck(const Mesh& mesh, const std::vector<char>& clamped_nodes,
                                            const MaterialLibrary& library,
                                            std::span<const MaterialIndex> voxel_materials,
                                            const CalculixBaseMotion& motion);

// The same steps driven by a harmonic force of 1 N on `force_node` along `direction` (*CLOAD)
// instead of the supports, `response_node`'s displacement printed: the receptance of
// forced_response.h, in m/N. The supports stay still, so ccx's damping of absolute velocities is
// the modal damping of forced_response.h, and the two agree damped as well. A free part's
// rigid-body modes need frequencies above 0 Hz and more modes than the six of them.
struct CalculixPointForce {
  CalculixHarmonicSweep sweep;
  int direction = 1;
  std::size_t force_node = 0;
  std::size_t response_node = 0;
};
std::string write_calculix_point_force_deck(const Mesh& mesh, const std::vector<char>& clamped_nodes,
                                            const MaterialLibrary& library,
                                            std::span<const MaterialIndex> voxel_materials,
                                            const CalculixPointForce& force);

// From such a run's .dat file: each frequency (Hz, as printed, seven digits) with the printed
// node's complex displacement along `direction` (ccx prints the real parts, then the imaginary
// ones). Throws InputError when the text holds no steady-state table.
std::vector<std::pair<double, std::complex<double>>> parse_calculix_steady_state(const std::string& dat_text,
                                                                                 int direction);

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
