#include "evovox/fem/forced_response.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace evovox::fem {

bool ForcedResponseOptions::IsValid(std::size_t mode_count, std::string* error) const {
  return damping.IsValid(mode_count, error);
}

std::vector<std::complex<double>> receptance(const Mesh& mesh, const ModalResult& modes, std::size_t response_dof,
                                             std::size_t force_dof, std::span<const double> frequencies_hz,
                                             const ForcedResponseOptions& options) {
  std::string error;
  if (!options.IsValid(modes.eigenvalues.size(), &error)) throw std::invalid_argument("receptance: " + error);
  const auto count = static_cast<Eigen::Index>(modes.eigenvalues.size());
  if (modes.mode_shapes.rows() != static_cast<Eigen::Index>(mesh.dof_count()) || modes.mode_shapes.cols() != count ||
      modes.rigid_body.size() != modes.eigenvalues.size()) {
    throw std::invalid_argument("receptance: the modes do not belong to the mesh");
  }
  if (response_dof >= mesh.dof_count() || force_dof >= mesh.dof_count()) {
    throw std::invalid_argument("receptance: dof outside the mesh");
  }
  if (modes.rigid_body_modes_skipped > 0) {
    throw std::invalid_argument("receptance: the solve skipped rigid-body modes, whose mass line the response needs");
  }
  const bool free = std::find(modes.rigid_body.begin(), modes.rigid_body.end(), true) != modes.rigid_body.end();
  const auto j = static_cast<Eigen::Index>(response_dof);
  const auto k = static_cast<Eigen::Index>(force_dof);
  std::vector<std::complex<double>> result;
  result.reserve(frequencies_hz.size());
  for (const double f : frequencies_hz) {
    if (!(f >= 0.0) || !std::isfinite(f)) throw std::invalid_argument("receptance: a frequency is not >= 0");
    if (free && f == 0.0) throw std::invalid_argument("receptance: 0 Hz on a part with rigid-body modes (infinite)");
    const double omega = 2.0 * std::numbers::pi * f;
    std::complex<double> h = 0.0;
    for (Eigen::Index i = 0; i < count; ++i) {
      // A rigid-body mode's eigenvalue is zero up to rounding: taken as zero, it is the mass line.
      const double lambda = modes.rigid_body[static_cast<std::size_t>(i)]
                                ? 0.0
                                : std::max(modes.eigenvalues[static_cast<std::size_t>(i)], 0.0);
      const std::complex<double> denominator(
          lambda - omega * omega, options.damping.coefficient(static_cast<std::size_t>(i), lambda) * omega);
      h += modes.mode_shapes(j, i) * modes.mode_shapes(k, i) / denominator;
    }
    result.push_back(h);
  }
  return result;
}

}  // namespace evovox::fem
