#include "evovox/fem/base_excitation.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace evovox::fem {

bool BaseExcitationOptions::IsValid(const Mesh& mesh, std::size_t mode_count, std::string* error) const {
  const bool translation = direction == RigidMotion::kX || direction == RigidMotion::kY ||
                           (direction == RigidMotion::kZ && mesh.dimension == 3);
  if (!translation) {
    *error = "the base motion's direction is " + std::string(to_string(direction)) + ", allowed x, y" +
             (mesh.dimension == 3 ? ", z" : " (a 2-D part moves in its plane)");
    return false;
  }
  return damping.IsValid(mode_count, error);
}

std::vector<std::complex<double>> base_transmissibility(const Mesh& mesh, const ModalResult& modes,
                                                        const ModalParticipation& participation, std::size_t dof,
                                                        std::span<const double> frequencies_hz,
                                                        const BaseExcitationOptions& options) {
  std::string error;
  if (!options.IsValid(mesh, modes.eigenvalues.size(), &error)) {
    throw std::invalid_argument("base_transmissibility: " + error);
  }
  const auto count = static_cast<Eigen::Index>(modes.eigenvalues.size());
  if (modes.mode_shapes.rows() != static_cast<Eigen::Index>(mesh.dof_count()) || modes.mode_shapes.cols() != count ||
      participation.participation_factors.rows() != count) {
    throw std::invalid_argument("base_transmissibility: the modes and their participation do not belong together");
  }
  if (dof >= mesh.dof_count()) throw std::invalid_argument("base_transmissibility: dof outside the mesh");
  const auto motion = std::find(participation.motions.begin(), participation.motions.end(), options.direction);
  if (motion == participation.motions.end()) {
    throw std::invalid_argument("base_transmissibility: no participation factors for the direction");
  }
  const auto column = static_cast<Eigen::Index>(motion - participation.motions.begin());
  for (const bool rigid : modes.rigid_body) {
    if (rigid) throw std::invalid_argument("base_transmissibility: a rigid-body mode (a free part has no supports)");
  }
  // The dof's own share of the rigid motion: 1 along the direction, 0 across it (kX, kY, kZ
  // are components 0, 1, 2).
  const auto component = static_cast<int>(dof % static_cast<std::size_t>(mesh.dimension));
  const double r = component == static_cast<int>(options.direction) ? 1.0 : 0.0;
  std::vector<std::complex<double>> result;
  result.reserve(frequencies_hz.size());
  for (const double f : frequencies_hz) {
    if (!(f >= 0.0) || !std::isfinite(f)) throw std::invalid_argument("base_transmissibility: a frequency is not >= 0");
    const double omega = 2.0 * std::numbers::pi * f;
    std::complex<double> t = r;
    for (Eigen::Index i = 0; i < count; ++i) {
      const double lambda = modes.eigenvalues[static_cast<std::size_t>(i)];
      const std::complex<double> denominator(
          lambda - omega * omega, options.damping.coefficient(static_cast<std::size_t>(i), std::max(lambda, 0.0)) * omega);
      t += modes.mode_shapes(static_cast<Eigen::Index>(dof), i) * participation.participation_factors(i, column) *
           omega * omega / denominator;
    }
    result.push_back(t);
  }
  return result;
}

}  // namespace evovox::fem
