#pragma once
// One isotropic linear-elastic material, in SI units.

#include <array>
#include <cstdint>
#include <string>

namespace evovox {

struct Rgb {
  std::uint8_t r = 128;
  std::uint8_t g = 128;
  std::uint8_t b = 128;
  bool operator==(const Rgb&) const = default;
};

// A colour as "#rrggbb" and back; parse_rgb throws InputError naming `where` (file and field).
Rgb parse_rgb(const std::string& text, const std::string& where);
std::string format_rgb(const Rgb& color);

struct Material {
  std::string name;
  double youngs_modulus_pa = 0.0;   // E, must be > 0
  double poisson_ratio = 0.0;       // nu, must lie in (-1, 0.5)
  double density_kg_per_m3 = 0.0;   // rho, must be > 0
  Rgb color;                        // display colour for pictures and exports
  std::string source;               // where the values come from (datasheet, paper section)

  // Properties used by the soft-robot simulator. Their defaults describe a passive material
  // (no thermal actuation) with the friction coefficients evosoro uses for its voxels.
  double thermal_expansion_per_k = 0.0;  // linear coefficient of thermal expansion (CTE)
  double actuation_phase_rad = 0.0;      // phase offset of the actuation signal
  double static_friction = 1.0;          // mu_s against the floor
  double kinetic_friction = 0.5;         // mu_k against the floor
  // Chapter 4's electrophysiology: a conductive cell passes action potentials on to the cells it
  // touches; an insulating one (the default) never fires.
  bool conductive = false;

  // Shear modulus G = E / (2 (1 + nu)), in Pa.
  double shear_modulus_pa() const { return youngs_modulus_pa / (2.0 * (1.0 + poisson_ratio)); }
};

}  // namespace evovox
