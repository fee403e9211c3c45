#pragma once
// Material calibration from measured natural frequencies: fit Young's moduli, densities and
// Poisson ratios of the materials of a printed part's layout so that the model reproduces the
// frequencies measured on it (an accelerometer and an FFT), by Ceres' trust-region least
// squares with the analytic Jacobian, with standard errors from Ceres' covariance.
//
// Residuals: (f_i - m_i) / m_i for the measured modes (modes 1..n, or the model's mode numbers
// the measurements name: a hammer or shaker test seldom shows every mode), and, when the part's
// mass is given, (M - M_measured) / M_measured. Parameters: log E and log rho (positive, and the
// frequencies depend on them multiplicatively) and nu itself.
//
// The Jacobian is exact and costs one modal solve: K is linear in E, M in rho, and K in the two
// Lame parameters (lambda, mu) of each material, so d lambda_i / d p is the strain or kinetic
// energy of mode i in that material's voxels, obtained from the blend sensitivities towards a
// material with the parameter changed (fem::ModalModel::eigenvalue_sensitivities at fraction 0).
//
// Frequencies alone cannot separate an overall scale of stiffness and mass: multiplying every
// E and every rho by c leaves them unchanged. A fit that frees E and rho of every material of
// the layout is refused with that reason unless the measured mass, or absolute modal constants
// (MeasuredModalConstants), are given.

#include <complex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "evovox/core/enum_names.h"
#include "evovox/fem/boundary_conditions.h"
#include "evovox/fem/mesh.h"
#include "evovox/fem/modal_model.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::resonance {

enum class MaterialField { kYoungsModulus, kDensity, kPoissonRatio };
std::string_view to_string(MaterialField field);  // "E", "density", "poisson"
// "E", "density", "poisson" (also "rho", "nu"); throws InputError naming `option`.
MaterialField parse_material_field(const std::string& text, const std::string& option);

// Modal constants measured with a calibrated force and response (a hammer with a load cell and
// an accelerometer; modal-fit of receptances in m/N): for each measured mode, at each point,
// phi_r(point) phi_r(reference) of the M-normalised mode r (1/kg), the reference being where
// the force acted (a roving accelerometer) or where the response was read (a roving hammer).
// They weigh the part: multiplying every E and every density by c leaves the frequencies as
// they are but divides these constants by c.
struct MeasuredModalConstants {
  std::vector<std::size_t> point_dofs;  // mesh dofs of the points (measurement_dofs)
  std::size_t reference_dof = 0;
  // One row per measured frequency (in their order), one value per point.
  std::vector<std::vector<std::complex<double>>> constants;
};

struct CalibrationSetup {
  VoxelLayout layout;  // the printed part, with the nominal library's indices
  MaterialLibrary library;  // nominal values: the starting point
  fem::MeshOptions mesh;
  fem::BoundaryConditions conditions;  // how the part was held when measured
  std::vector<double> measured_hz;     // > 0; ascending unless measured_modes numbers them
  // The model's mode number (1 = lowest; elastic modes of a free part) of each measured
  // frequency, ascending; empty: modes 1..n. Gaps are modes the test did not show.
  std::vector<int> measured_modes;
  std::optional<double> measured_mass_kg;
  // With them, one more residual: the median over the measured modes of log of each mode's
  // least-squares ratio of measured to model constants, sum_p Re(A_p) B_p / sum_p B_p^2 (B_p =
  // phi(point p) phi(reference)); its derivatives by central differences of modal solves. Like
  // a measured mass, it fixes the overall scale of E and density that frequencies cannot, and
  // only that when E and density of every material are fitted (frequencies do not see the
  // scale, so the fit makes it zero); its standard error is the scatter of the modes' log ratios
  // (their median's standard error, from their median absolute deviation), not the
  // frequencies'. The median, so that one mode whose constants are off (a neighbour too weak to
  // be fitted biases them) does not move the scale. Needs density among the fitted fields
  // and no measured mass (both weigh the part: give one).
  std::optional<MeasuredModalConstants> measured_constants;
  // How messages about the measured frequencies name them (the command: "--measured FILE").
  std::string measured_origin = "--measured";
};

struct CalibrationOptions {
  // Which fields to fit, for each of `materials` (empty: every material the layout uses).
  std::vector<MaterialField> fields{MaterialField::kYoungsModulus};
  std::vector<MaterialIndex> materials;
  int max_iterations = 50;
  double function_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;

  // Counts, ranges, the scale ambiguity; the message names the option.
  bool IsValid(const CalibrationSetup& setup, std::string* error) const;
};

// Where an estimate ended within the range the fit allows it (named by core::EnumNames below).
enum class BoundReached { kNone, kLower, kUpper };

// The range each kind of parameter may take during a fit: E and density within a factor
// kCalibrationRangeFactor of their nominal values (frequencies go as sqrt(E / density), so a fit
// moves them by at most that factor), Poisson's ratio in [-0.9, 0.49].
inline constexpr double kCalibrationRangeFactor = 100.0;
inline constexpr double kCalibrationPoissonMin = -0.9;
inline constexpr double kCalibrationPoissonMax = 0.49;

struct FittedParameter {
  MaterialIndex material = 0;
  std::string material_name;
  MaterialField field = MaterialField::kYoungsModulus;
  std::string unit;  // Pa, kg/m^3, 1
  double nominal = 0.0;
  double estimate = 0.0;
  double lower_bound = 0.0, upper_bound = 0.0;  // the range the fit allowed, in `unit`
  BoundReached bound = BoundReached::kNone;
  // One standard error from the covariance of the estimate, scaled by the residual variance
  // when there are more residuals than parameters; absent when it could not be computed (as
  // many residuals as parameters, a rank-deficient Jacobian, or an estimate at its bound, where
  // the covariance of the unconstrained problem says nothing).
  std::optional<double> standard_error;
};

// kAtBound: the solver stopped, but with an estimate at the edge of its range: not a fit of the
// measurements (they lie beyond what the allowed materials give, or the wrong modes, unit or
// clamps were given), so no calibrated library should be trusted.
enum class CalibrationStatus { kConverged, kNotConverged, kAtBound, kFailed };

struct CalibrationResult {
  CalibrationStatus status = CalibrationStatus::kFailed;
  std::string message;  // Ceres' words, or why it failed
  std::vector<FittedParameter> parameters;
  std::vector<int> modes;                  // the model's mode number of each residual
  std::vector<double> model_hz;            // at the estimate, of those modes
  std::vector<double> relative_residuals;  // (f_i - m_i) / m_i
  double model_mass_kg = 0.0;
  double rms_relative_residual = 0.0;      // of the frequency residuals
  // With measured constants: each mode's ratio of measured to model constants at the estimate.
  std::vector<double> constant_ratios;
  MaterialLibrary calibrated;  // the nominal library with the estimates
  int iterations = 0;
  int solves = 0;
  double seconds = 0.0;
  std::string covariance_note;  // how the standard errors were obtained, or why not
};

// The residuals and their analytic Jacobian (row-major, residuals x parameters) at the given
// parameter values, in the fit's internal form (log E, log rho, nu; material by material, the
// fields in the options' order): what Ceres is given, for checks.
struct CalibrationResiduals {
  bool ok = false;
  std::vector<double> residuals;
  std::vector<double> jacobian;
};
CalibrationResiduals calibration_residuals(const CalibrationSetup& setup, const CalibrationOptions& options,
                                           std::span<const double> parameters);

// Throws InputError when the setup or the options are invalid (fewer residuals than
// parameters, unsorted or non-positive frequencies, more measured modes than the model can
// give, a measured frequency or mass more than 10 kCalibrationRangeFactor times away from the
// nominal model's, which no fit can reach, ...).
CalibrationResult calibrate(const CalibrationSetup& setup, const CalibrationOptions& options);

}  // namespace evovox::resonance

template <>
struct evovox::core::EnumNames<evovox::resonance::BoundReached> {
  using B = evovox::resonance::BoundReached;
  static constexpr std::array<std::pair<B, std::string_view>, 3> pairs{{{B::kNone, "none"}, {B::kLower, "lower"}, {B::kUpper, "upper"}}};
};

template <>
struct evovox::core::EnumNames<evovox::resonance::CalibrationStatus> {
  using S = evovox::resonance::CalibrationStatus;
  static constexpr std::array<std::pair<S, std::string_view>, 4> pairs{
      {{S::kConverged, "converged"}, {S::kNotConverged, "not_converged"}, {S::kAtBound, "at_bound"}, {S::kFailed, "failed"}}};
};
