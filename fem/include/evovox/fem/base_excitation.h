#pragma once
// Steady-state response to a harmonic motion of the supports (a shaker table, an engine mount):
// the transmissibility of a point, by modal superposition over the modes a solve returned.
//
// With the supports moving as u_g e^(i omega t) along the unit translation r, the relative
// motion q of the free dofs obeys M q'' + C q' + K q = -M r u_g''. With C such that every mode
// keeps its own damping term c_i = 2 zeta_i omega_i (modal damping, modal_damping.h), mode i answers with
//   eta_i = Gamma_i omega^2 u_g / (omega_i^2 - omega^2 + i c_i omega),
// Gamma_i = phi_i^T M r (modal_participation.h), and the absolute motion of dof d is
//   T_d(omega) = u_d / u_g = r_d + sum_i phi_i(d) Gamma_i omega^2 / (omega_i^2 - omega^2 + i c_i omega),
// the same ratio for displacement, velocity and acceleration. T -> 1 as omega -> 0 (the part
// moves with its supports). Only the modes given are summed: the figure is accurate up to
// about the highest of them, and their effective-mass share says how much of the part they
// represent.

#include <complex>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "evovox/fem/modal_damping.h"
#include "evovox/fem/modal_model.h"
#include "evovox/fem/modal_participation.h"

namespace evovox::fem {

struct BaseExcitationOptions {
  // The direction the supports move in: a translation (x, y, or z in 3-D).
  RigidMotion direction = RigidMotion::kY;
  // 2 % of critical in every mode unless said otherwise.
  ModalDamping damping;

  // direction a translation the mesh can make, the damping valid for `mode_count` modes.
  bool IsValid(const Mesh& mesh, std::size_t mode_count, std::string* error) const;
};

// T_d at each frequency (Hz, >= 0), for mesh dof `dof` (node * dimension + component), from the
// modes of `modes` (M-normalised shapes over all mesh dofs) and their participation factors in
// options.direction (`participation`, computed from the same modes). Throws
// std::invalid_argument when the inputs do not belong together, the options are invalid or a
// mode is a rigid-body mode (a free part has no supports to be driven through).
std::vector<std::complex<double>> base_transmissibility(const Mesh& mesh, const ModalResult& modes,
                                                        const ModalParticipation& participation, std::size_t dof,
                                                        std::span<const double> frequencies_hz,
                                                        const BaseExcitationOptions& options = {});

}  // namespace evovox::fem
