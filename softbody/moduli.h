#pragma once
// Moduli the simulator derives from a material's E and nu.

namespace evovox::softbody {

// Springs in series: the stiffness of a link between two materials.
inline double series(double e1, double e2) { return 2.0 * e1 * e2 / (e1 + e2); }

// The constrained (Poisson-stiffened) modulus, which bounds the stiffest wave in a voxel.
inline double poisson_stiffened(double e, double nu) { return e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu)); }

// Voxelyze's E_hat = E / ((1 + nu) (1 - 2 nu)): the modulus of a laterally constrained block
// divided by (1 - nu).
inline double e_hat(double e, double nu) { return e / ((1.0 + nu) * (1.0 - 2.0 * nu)); }

}  // namespace evovox::softbody
