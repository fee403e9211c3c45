#pragma once
// Steady-state response to a harmonic point force (an impact hammer, a shaker's stinger): the
// receptance of one dof to a force on another, by modal superposition over the modes a solve
// returned. It is what a hammer test measures on the printed part, to set beside the model.
//
// With a force F e^(i omega t) on dof k and modal damping (every mode keeps its own damping term
// c_i = 2 zeta_i omega_i, modal_damping.h), mode i answers with eta_i = phi_i(k) F / (omega_i^2 -
// omega^2 + i c_i omega) for M-normalised shapes phi_i, and the displacement of dof j over the force is
//   H_jk(omega) = sum_i phi_i(j) phi_i(k) / (omega_i^2 - omega^2 + i c_i omega)   (m/N),
// the receptance; mobility is i omega H, accelerance -omega^2 H (what an accelerometer reads
// per newton of the hammer). H_jk = H_kj (reciprocity). A free part's rigid-body modes (omega_i
// = 0) give the mass line -phi(j) phi(k) / omega^2: infinite at 0 Hz, so a free part's response
// is asked for above it. Only the modes given are summed: the figure is accurate up to about
// the highest of them, and below it lacks the static flexibility of the modes left out (twelve
// modes give a slender cantilever's static tip compliance within 1e-4 of beam theory).

#include <complex>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "evovox/fem/modal_damping.h"
#include "evovox/fem/modal_model.h"

namespace evovox::fem {

struct ForcedResponseOptions {
  // 2 % of critical in every mode unless said otherwise.
  ModalDamping damping;

  // The damping valid for `mode_count` modes.
  bool IsValid(std::size_t mode_count, std::string* error) const;
};

// H_jk at each frequency (Hz), for mesh dofs `response_dof` (j) and `force_dof` (k) (node *
// dimension + component), from the modes of `modes` (M-normalised shapes over all mesh dofs, a
// free part's rigid-body modes among them). Throws std::invalid_argument when a dof is outside
// the mesh, the options are invalid, a frequency is negative or not finite, the solve skipped
// rigid-body modes (their mass line would be missing), or a frequency is 0 Hz on a part with
// rigid-body modes.
std::vector<std::complex<double>> receptance(const Mesh& mesh, const ModalResult& modes, std::size_t response_dof,
                                             std::size_t force_dof, std::span<const double> frequencies_hz,
                                             const ForcedResponseOptions& options = {});

}  // namespace evovox::fem
