#pragma once
// How the modes of a frequency response are damped: each mode's equation
//   eta_i'' + c_i eta_i' + omega_i^2 eta_i = (its share of the excitation)
// keeps its own damping term c_i = 2 zeta_i omega_i (1/s), so that the modes stay uncoupled.
// Three ways to say it, as FE codes and test reports do: one damping ratio for every mode,
// one ratio per mode (measured ones: half-power bandwidths of a hammer test), or Rayleigh
// (proportional) damping C = alpha M + beta K, for which c_i = alpha + beta omega_i^2 and
// zeta_i = alpha / (2 omega_i) + beta omega_i / 2.

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace evovox::fem {

// The largest Rayleigh coefficient accepted (alpha in 1/s, beta in s): far beyond any material's
// damping, and small enough that alpha + beta omega^2 cannot overflow.
inline constexpr double kMaxRayleighCoefficient = 1e30;

struct ModalDamping {
  // Every mode's damping ratio zeta (0.02: 2 % of critical, typical of polymer parts; 0 gives
  // the undamped response, infinite at each natural frequency), unless one of the two below is set.
  double ratio = 0.02;
  // One ratio per mode, lowest first (a free part's rigid-body modes count; their term is zero).
  std::vector<double> per_mode;
  // Rayleigh damping: alpha (1/s) times the mass matrix plus beta (s) times the stiffness matrix.
  bool rayleigh = false;
  double alpha_per_s = 0.0;
  double beta_s = 0.0;

  static ModalDamping uniform(double ratio) {
    ModalDamping d;
    d.ratio = ratio;
    return d;
  }
  static ModalDamping per_mode_ratios(std::vector<double> ratios) {
    ModalDamping d;
    d.per_mode = std::move(ratios);
    return d;
  }
  static ModalDamping proportional(double alpha_per_s, double beta_s) {
    ModalDamping d;
    d.rayleigh = true;
    d.alpha_per_s = alpha_per_s;
    d.beta_s = beta_s;
    return d;
  }

  // Ratios in [0, 1); per_mode, when given, one per mode of `mode_count`; alpha and beta in
  // [0, kMaxRayleighCoefficient] (an overdamped mode is allowed: its term is still alpha + beta omega^2).
  bool IsValid(std::size_t mode_count, std::string* error) const;
  // c_i = 2 zeta_i omega_i (1/s) of mode `mode` with eigenvalue `lambda` (rad^2/s^2, >= 0).
  double coefficient(std::size_t mode, double lambda) const;
  // zeta_i; none for a rigid-body mode (lambda 0) under Rayleigh damping with alpha > 0, whose
  // term alpha is finite but has no ratio.
  std::optional<double> ratio_of(std::size_t mode, double lambda) const;
};

}  // namespace evovox::fem
