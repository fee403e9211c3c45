#include "evovox/fem/modal_damping.h"

#include <cmath>

namespace evovox::fem {

bool ModalDamping::IsValid(std::size_t mode_count, std::string* error) const {
  const auto ratio_ok = [](double z) { return z >= 0.0 && z < 1.0; };
  if (rayleigh) {
    // Far beyond any material's damping, and small enough that no term overflows.
    const auto coefficient_ok = [](double c) { return c >= 0.0 && c <= kMaxRayleighCoefficient; };
    if (!coefficient_ok(alpha_per_s) || !coefficient_ok(beta_s)) {
      *error = "the Rayleigh coefficients are alpha " + std::to_string(alpha_per_s) + " 1/s and beta " +
               std::to_string(beta_s) + " s, allowed 0 .. 1e30 each";
      return false;
    }
    return true;
  }
  if (!per_mode.empty()) {
    if (per_mode.size() != mode_count) {
      *error = std::to_string(per_mode.size()) + " damping ratios for " + std::to_string(mode_count) +
               " modes (allowed: one for every mode, or one for all)";
      return false;
    }
    for (std::size_t i = 0; i < per_mode.size(); ++i) {
      if (!ratio_ok(per_mode[i])) {
        *error = "the damping ratio of mode " + std::to_string(i + 1) + " is " + std::to_string(per_mode[i]) +
                 ", allowed [0, 1)";
        return false;
      }
    }
    return true;
  }
  if (!ratio_ok(ratio)) {
    *error = "the damping ratio is " + std::to_string(ratio) + ", allowed [0, 1)";
    return false;
  }
  return true;
}

double ModalDamping::coefficient(std::size_t mode, double lambda) const {
  if (rayleigh) return alpha_per_s + beta_s * lambda;
  const double zeta = per_mode.empty() ? ratio : per_mode.at(mode);
  return 2.0 * zeta * std::sqrt(lambda);
}

std::optional<double> ModalDamping::ratio_of(std::size_t mode, double lambda) const {
  if (!rayleigh) return per_mode.empty() ? ratio : per_mode.at(mode);
  const double omega = std::sqrt(lambda);
  if (omega == 0.0) return alpha_per_s == 0.0 ? std::optional<double>(0.0) : std::nullopt;
  return alpha_per_s / (2.0 * omega) + beta_s * omega / 2.0;
}

}  // namespace evovox::fem
