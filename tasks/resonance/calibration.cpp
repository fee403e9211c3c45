#include "evovox/resonance/calibration.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <set>

#include <ceres/ceres.h>

#include "ceres_logging.h"
#include "evovox/materials/input_error.h"
#include "text_fields.h"

namespace evovox::resonance {

std::string_view to_string(MaterialField field) {
  switch (field) {
    case MaterialField::kYoungsModulus: return "E";
    case MaterialField::kDensity: return "density";
    case MaterialField::kPoissonRatio: return "poisson";
  }
  return "?";
}

MaterialField parse_material_field(const std::string& text, const std::string& option) {
  if (text == "E" || text == "e" || text == "youngs_modulus") return MaterialField::kYoungsModulus;
  if (text == "density" || text == "rho") return MaterialField::kDensity;
  if (text == "poisson" || text == "nu") return MaterialField::kPoissonRatio;
  throw InputError(option + ": '" + text + "' is not a material field (allowed: E, density, poisson)");
}

namespace {

using detail::format_number;

// The median (of the middle two, their mean).
double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// The median of the logs of positive values. The constants' scale is the median of the modes'
// log ratios, not their mean: one mode whose constants a neighbour biases (a mode too weak to be
// fitted, in its window) moves the mean of five modes' log ratios by a fifth of its error (1.4 %
// in examples/ex11_roving_accelerometer.cpp, its mode 8 5.4 % low), the median not at all.
double median_of_logs(std::vector<double> values) {
  for (double& v : values) v = std::log(v);
  return median(std::move(values));
}

// The materials a layout uses, ascending.
std::vector<MaterialIndex> used_materials(const VoxelLayout& layout) {
  std::set<MaterialIndex> used;
  for (MaterialIndex m : layout.materials()) {
    if (m != kEmptyVoxel) used.insert(m);
  }
  return {used.begin(), used.end()};
}

std::vector<MaterialIndex> fitted_materials(const CalibrationSetup& setup, const CalibrationOptions& options) {
  return options.materials.empty() ? used_materials(setup.layout) : options.materials;
}

// The effective Lame parameters of the element formulation: the elasticity matrix is
// lambda J + mu G for fixed J and G (3-D and plane strain: the usual lambda; plane stress:
// E nu / (1 - nu^2)), so K is linear in them.
struct Lame {
  double lambda = 0.0, mu = 0.0;
  double dlambda_dnu = 0.0, dmu_dnu = 0.0;
};
Lame lame(double E, double nu, bool plane_stress) {
  Lame l;
  l.mu = E / (2.0 * (1.0 + nu));
  l.dmu_dnu = -E / (2.0 * (1.0 + nu) * (1.0 + nu));
  if (plane_stress) {
    l.lambda = E * nu / (1.0 - nu * nu);
    l.dlambda_dnu = E * (1.0 + nu * nu) / ((1.0 - nu * nu) * (1.0 - nu * nu));
  } else {
    const double g = (1.0 + nu) * (1.0 - 2.0 * nu);
    l.lambda = E * nu / g;
    l.dlambda_dnu = E * (1.0 + 2.0 * nu * nu) / (g * g);
  }
  return l;
}

// Two Poisson ratios away from nu, whose Lame changes are independent.
std::pair<double, double> probe_ratios(double nu) {
  std::vector<double> candidates{0.0, 0.2, 0.4};
  std::sort(candidates.begin(), candidates.end(),
            [nu](double a, double b) { return std::abs(a - nu) > std::abs(b - nu); });
  return {candidates[0], candidates[1]};
}

struct Parameter {
  MaterialIndex material;
  MaterialField field;
};

// The model's mode number of each measured frequency: as given, else 1..n.
std::vector<int> measured_mode_numbers(const CalibrationSetup& setup) {
  if (!setup.measured_modes.empty()) return setup.measured_modes;
  std::vector<int> modes(setup.measured_hz.size());
  for (std::size_t i = 0; i < modes.size(); ++i) modes[i] = static_cast<int>(i) + 1;
  return modes;
}

// The model at one parameter vector: frequencies, mass and their exact derivatives.
class CalibrationModel {
 public:
  CalibrationModel(const CalibrationSetup& setup, std::vector<Parameter> parameters)
      : setup_(setup), parameters_(std::move(parameters)), modes_(measured_mode_numbers(setup)) {
    for (const Parameter& p : parameters_) {
      if (std::find(materials_.begin(), materials_.end(), p.material) == materials_.end()) materials_.push_back(p.material);
    }
    modal_.mode_count = modes_.empty() ? 0 : modes_.back();
    // A free part (suspended on soft cords, as parts often are measured) has rigid-body modes.
    modal_.skip_rigid_body_modes = setup.conditions.clamped_faces.empty() && !setup.conditions.clamp_node_if;
    // The constants' derivatives are central differences of mode shapes: shapes converged far
    // below the step keep them exact to about 1e-6.
    if (setup.measured_constants) modal_.residual_tolerance = 1e-11;
  }

  // The nominal library with the parameters p applied (E and rho as logarithms).
  MaterialLibrary library_at(const double* p) const {
    std::vector<Material> materials = setup_.library.materials();
    for (std::size_t k = 0; k < parameters_.size(); ++k) {
      Material& m = materials[parameters_[k].material - 1];
      switch (parameters_[k].field) {
        case MaterialField::kYoungsModulus: m.youngs_modulus_pa = std::exp(p[k]); break;
        case MaterialField::kDensity: m.density_kg_per_m3 = std::exp(p[k]); break;
        case MaterialField::kPoissonRatio: m.poisson_ratio = p[k]; break;
      }
    }
    return MaterialLibrary(setup_.library.name(), setup_.library.description(), std::move(materials), "calibration");
  }

  struct Values {
    bool ok = false;
    std::string status;
    std::vector<double> frequencies_hz;
    double mass_kg = 0.0;
    Eigen::MatrixXd dlambda;  // modes x parameters
    Eigen::VectorXd dmass;    // parameters
    std::vector<double> constant_ratios;  // per measured mode, with measured constants
    bool constants_undefined = false;  // a measured mode at a node of the points and reference, or of the opposite sign
  };

  Values evaluate(const double* p, bool derivatives) {
    ++solves;
    Values v;
    const MaterialLibrary current = library_at(p);
    // Probe materials appended after the library's own: per fitted material, E doubled, rho
    // doubled, and two other Poisson ratios.
    std::vector<Material> all = current.materials();
    const std::size_t base = all.size();
    for (MaterialIndex m : materials_) {
      const Material& own = current.at(m);
      Material stiffer = own, heavier = own, nu_a = own, nu_b = own;
      stiffer.name += " (E x2)";
      stiffer.youngs_modulus_pa *= 2.0;
      heavier.name += " (rho x2)";
      heavier.density_kg_per_m3 *= 2.0;
      const auto [a, b] = probe_ratios(own.poisson_ratio);
      nu_a.name += " (nu a)";
      nu_a.poisson_ratio = a;
      nu_b.name += " (nu b)";
      nu_b.poisson_ratio = b;
      for (Material* probe : {&stiffer, &heavier, &nu_a, &nu_b}) all.push_back(*probe);
    }
    const MaterialLibrary extended(current.name(), current.description(), all, "calibration probes");
    fem::ModalModel model(setup_.layout, extended, setup_.mesh, setup_.conditions, modal_);
    fem::MaterialBlend blend = fem::MaterialBlend::uniform(setup_.layout.size(), 1, 1, 0.0, 1.0);
    for (std::size_t g = 0; g < blend.from.size(); ++g) {
      const MaterialIndex m = setup_.layout.materials()[g];
      blend.from[g] = blend.to[g] = m == kEmptyVoxel ? MaterialIndex{1} : m;
    }
    const fem::ModalResult modes = model.solve(blend);
    // Every mode up to the highest measured one is solved; the measured ones are picked out.
    const auto n = static_cast<std::size_t>(modal_.mode_count);
    if (!modes.ok() || modes.frequencies_hz.size() < n) {
      v.status = "modal solve: " + std::string(fem::to_string(modes.status)) + " (" + modes.message + ")";
      return v;
    }
    for (const int mode : modes_) v.frequencies_hz.push_back(modes.frequencies_hz[static_cast<std::size_t>(mode - 1)]);
    if (const auto& measured = setup_.measured_constants) {
      for (std::size_t i = 0; i < modes_.size(); ++i) {
        const auto column = static_cast<Eigen::Index>(modes_[i] - 1);
        const double at_reference = modes.mode_shapes(static_cast<Eigen::Index>(measured->reference_dof), column);
        double cross = 0.0, square = 0.0;
        for (std::size_t k = 0; k < measured->point_dofs.size(); ++k) {
          const double b = modes.mode_shapes(static_cast<Eigen::Index>(measured->point_dofs[k]), column) * at_reference;
          cross += measured->constants[i][k].real() * b;
          square += b * b;
        }
        // No ratio at a node, nor for constants of the opposite sign to phi(point)
        // phi(reference) (another reference, or direction, than the test's).
        const std::string mode = std::to_string(modes_[i]);
        if (!(square > 0.0) || !(cross > 0.0)) {
          v.status = !(square > 0.0)
                         ? "model mode " + mode + " does not move the reference or the points (a node), so its modal "
                                                  "constants say nothing of the part's mass; choose a reference "
                                                  "(--reference-at) off its nodes"
                         : "the measured modal constants of model mode " + mode +
                               " have the opposite sign to the model's phi(point) phi(reference): the test's "
                               "reference, or its direction, is another than --reference-at";
          v.constants_undefined = true;
          return v;
        }
        v.constant_ratios.push_back(cross / square);
      }
    }
    const double volume = std::pow(setup_.layout.voxel_size_m(), 3);
    std::map<MaterialIndex, double> count;
    for (MaterialIndex m : setup_.layout.materials()) {
      if (m != kEmptyVoxel) {
        v.mass_kg += current.at(m).density_kg_per_m3 * volume;
        count[m] += 1.0;
      }
    }
    v.ok = true;
    if (!derivatives) return v;
    // d lambda_i towards probe `kind` (0: E x2, 1: rho x2, 2, 3: nu a, b), summed over the
    // voxels of material m: one pass of the blend sensitivities per kind.
    std::vector<std::map<MaterialIndex, Eigen::VectorXd>> towards(4);
    for (int kind = 0; kind < 4; ++kind) {
      fem::MaterialBlend probe = blend;
      for (std::size_t g = 0; g < probe.to.size(); ++g) {
        const MaterialIndex m = setup_.layout.materials()[g];
        const auto it = std::find(materials_.begin(), materials_.end(), m);
        if (m != kEmptyVoxel && it != materials_.end()) {
          probe.to[g] = static_cast<MaterialIndex>(base + 1 + 4 * static_cast<std::size_t>(it - materials_.begin()) +
                                                   static_cast<std::size_t>(kind));
        }
      }
      const Eigen::MatrixXd s = model.eigenvalue_sensitivities(probe, modes);
      for (MaterialIndex m : materials_) {
        Eigen::VectorXd sum = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
        for (std::size_t g = 0; g < probe.to.size(); ++g) {
          if (setup_.layout.materials()[g] == m) sum += s.row(static_cast<Eigen::Index>(g)).head(static_cast<Eigen::Index>(n)).transpose();
        }
        towards[static_cast<std::size_t>(kind)][m] = sum;
      }
    }
    const bool plane_stress = setup_.layout.is_2d() && setup_.mesh.plane_model == fem::PlaneModel::kPlaneStress;
    v.dlambda = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(parameters_.size()));
    v.dmass = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(parameters_.size()));
    for (std::size_t k = 0; k < parameters_.size(); ++k) {
      const MaterialIndex m = parameters_[k].material;
      const Material& own = current.at(m);
      const auto col = static_cast<Eigen::Index>(k);
      switch (parameters_[k].field) {
        case MaterialField::kYoungsModulus:  // K(2E) - K(E) = K(E) = dK / d log E
          v.dlambda.col(col) = towards[0][m];
          break;
        case MaterialField::kDensity:  // likewise for M and log rho
          v.dlambda.col(col) = towards[1][m];
          v.dmass[col] = own.density_kg_per_m3 * volume * count[m];
          break;
        case MaterialField::kPoissonRatio: {
          // towards[a] = (lambda_a - lambda) J + (mu_a - mu) G: solve for the energies J, G.
          const auto [nu_a, nu_b] = probe_ratios(own.poisson_ratio);
          const Lame at = lame(own.youngs_modulus_pa, own.poisson_ratio, plane_stress);
          const Lame la = lame(own.youngs_modulus_pa, nu_a, plane_stress);
          const Lame lb = lame(own.youngs_modulus_pa, nu_b, plane_stress);
          Eigen::Matrix2d a;
          a << la.lambda - at.lambda, la.mu - at.mu, lb.lambda - at.lambda, lb.mu - at.mu;
          const Eigen::Matrix2d inverse = a.inverse();
          for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(n); ++i) {
            const Eigen::Vector2d rhs(towards[2][m][i], towards[3][m][i]);
            const Eigen::Vector2d jg = inverse * rhs;
            v.dlambda(i, col) = at.dlambda_dnu * jg[0] + at.dmu_dnu * jg[1];
          }
          break;
        }
      }
    }
    Eigen::MatrixXd measured(static_cast<Eigen::Index>(modes_.size()), v.dlambda.cols());
    for (std::size_t i = 0; i < modes_.size(); ++i) measured.row(static_cast<Eigen::Index>(i)) = v.dlambda.row(modes_[i] - 1);
    v.dlambda = std::move(measured);
    return v;
  }

  const std::vector<Parameter>& parameters() const { return parameters_; }
  const std::vector<int>& modes() const { return modes_; }
  int solves = 0;

 private:
  const CalibrationSetup& setup_;
  std::vector<Parameter> parameters_;
  std::vector<int> modes_;
  std::vector<MaterialIndex> materials_;
  fem::ModalOptions modal_;
};

class FrequencyCost : public ceres::CostFunction {
 public:
  FrequencyCost(CalibrationModel& model, const CalibrationSetup& setup) : model_(model), setup_(setup) {
    set_num_residuals(static_cast<int>(setup.measured_hz.size()) + (setup.measured_mass_kg ? 1 : 0) +
                      (setup.measured_constants ? 1 : 0));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(model.parameters().size()));
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const bool derivatives = jacobians != nullptr && jacobians[0] != nullptr;
    CalibrationModel::Values v;
    try {
      v = model_.evaluate(parameters[0], derivatives);
    } catch (const InputError&) {
      return false;  // a trial point outside the materials' valid ranges: Ceres shrinks its step
    }
    if (!v.ok) return false;
    const std::size_t n = setup_.measured_hz.size();
    const std::size_t count = model_.parameters().size();
    for (std::size_t i = 0; i < n; ++i) residuals[i] = v.frequencies_hz[i] / setup_.measured_hz[i] - 1.0;
    if (setup_.measured_mass_kg) residuals[n] = v.mass_kg / *setup_.measured_mass_kg - 1.0;
    if (derivatives) {
      for (std::size_t i = 0; i < n; ++i) {
        // d r / d lambda = (d f / d lambda) / m, d f / d lambda = 1 / (8 pi^2 f).
        const double scale = 1.0 / (8.0 * std::numbers::pi * std::numbers::pi * v.frequencies_hz[i] * setup_.measured_hz[i]);
        for (std::size_t k = 0; k < count; ++k) {
          jacobians[0][i * count + k] = scale * v.dlambda(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k));
        }
      }
      if (setup_.measured_mass_kg) {
        for (std::size_t k = 0; k < count; ++k) jacobians[0][n * count + k] = v.dmass[static_cast<Eigen::Index>(k)] / *setup_.measured_mass_kg;
      }
    }
    if (setup_.measured_constants) {
      // After the frequencies (the mass is not given with them): the median log ratio of the
      // constants, and its derivatives by central differences (two solves a parameter).
      const std::size_t row = n;
      residuals[row] = constant_weight * median_of_logs(v.constant_ratios);
      if (derivatives) {
        std::vector<double> at(parameters[0], parameters[0] + count);
        for (std::size_t k = 0; k < count; ++k) {
          const double original = at[k];
          std::array<std::vector<double>, 2> ratios;
          for (int side = 0; side < 2; ++side) {
            at[k] = original + (side == 0 ? kConstantStep : -kConstantStep);
            CalibrationModel::Values shifted;
            try {
              shifted = model_.evaluate(at.data(), false);
            } catch (const InputError&) {
              return false;
            }
            if (!shifted.ok) return false;
            ratios[static_cast<std::size_t>(side)] = shifted.constant_ratios;
          }
          at[k] = original;
          jacobians[0][row * count + k] =
              constant_weight * (median_of_logs(ratios[0]) - median_of_logs(ratios[1])) / (2.0 * kConstantStep);
        }
      }
    }
    return true;
  }

  // The constants' residual's weight: 1 in the fit (where it only sets the scale), set for the
  // covariance so that the scale's variance is the modes' scatter (calibrate).
  double constant_weight = 1.0;

  // Of log E, log rho and nu: large against the shapes' convergence (1e-11), small against
  // their curvature.
  static constexpr double kConstantStep = 1e-5;

 private:
  CalibrationModel& model_;
  const CalibrationSetup& setup_;
};

std::string unit_of(MaterialField f) {
  switch (f) {
    case MaterialField::kYoungsModulus: return "Pa";
    case MaterialField::kDensity: return "kg/m^3";
    case MaterialField::kPoissonRatio: return "1";
  }
  return "";
}

}  // namespace

bool CalibrationOptions::IsValid(const CalibrationSetup& setup, std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (fields.empty()) return fail("--fit: name at least one field (E, density, poisson)");
  std::set<MaterialField> distinct(fields.begin(), fields.end());
  if (distinct.size() != fields.size()) return fail("--fit: a field is named twice");
  if (setup.measured_hz.empty()) return fail(setup.measured_origin + ": no frequencies");
  if (setup.measured_hz.size() > 1000) {
    return fail(setup.measured_origin + ": " + std::to_string(setup.measured_hz.size()) + " frequencies, at most 1000 allowed");
  }
  for (std::size_t i = 0; i < setup.measured_hz.size(); ++i) {
    const double f = setup.measured_hz[i];
    if (!std::isfinite(f) || f <= 0.0) {
      return fail(setup.measured_origin + ": frequency " + std::to_string(i + 1) + " = " + std::to_string(f) +
                  " Hz is outside the allowed range > 0");
    }
    // Numbered modes may lie in another order: pairing by shape can give a measured mode a
    // model mode below that of a lower measured one (materials that moved modes past each
    // other); the tables users write are checked for order as they are read.
    if (i > 0 && f < setup.measured_hz[i - 1] && setup.measured_modes.empty()) {
      return fail(setup.measured_origin + ": frequencies must be ascending (modes 1, 2, ...), but frequency " + std::to_string(i + 1) +
                  " is below frequency " + std::to_string(i));
    }
  }
  if (!setup.measured_modes.empty()) {
    if (setup.measured_modes.size() != setup.measured_hz.size()) {
      return fail(setup.measured_origin + ": " + std::to_string(setup.measured_modes.size()) + " mode numbers for " +
                  std::to_string(setup.measured_hz.size()) + " frequencies (allowed: one per frequency)");
    }
    for (std::size_t i = 0; i < setup.measured_modes.size(); ++i) {
      const int mode = setup.measured_modes[i];
      if (mode < 1 || mode > 1000 || (i > 0 && mode <= setup.measured_modes[i - 1])) {
        return fail(setup.measured_origin + ": mode number " + std::to_string(mode) + " of frequency " +
                    std::to_string(i + 1) + " (allowed: whole numbers 1..1000, ascending, each once)");
      }
    }
  }
  if (setup.measured_mass_kg && !(*setup.measured_mass_kg > 0.0 && std::isfinite(*setup.measured_mass_kg))) {
    return fail("--mass: must be a positive mass in kg");
  }
  const std::vector<MaterialIndex> used = used_materials(setup.layout);
  if (used.empty()) return fail("--layout: the part has no occupied voxel");
  const std::vector<MaterialIndex> fitted = materials.empty() ? used : materials;
  for (MaterialIndex m : fitted) {
    if (std::find(used.begin(), used.end(), m) == used.end()) {
      return fail("--fit-materials: material " + std::to_string(m) + " is not used by the layout (it cannot be observed)");
    }
  }
  const std::size_t parameters = fitted.size() * fields.size();
  if (const auto& c = setup.measured_constants) {
    if (c->constants.size() != setup.measured_hz.size()) {
      return fail(setup.measured_origin + ": modal constants of " + std::to_string(c->constants.size()) + " modes for " +
                  std::to_string(setup.measured_hz.size()) + " frequencies (allowed: one row per frequency)");
    }
    for (const auto& row : c->constants) {
      if (row.size() != c->point_dofs.size() || row.empty()) {
        return fail(setup.measured_origin + ": a mode's modal constants at " + std::to_string(row.size()) + " points, and " +
                    std::to_string(c->point_dofs.size()) + " points are measured (allowed: one per point)");
      }
      for (const std::complex<double>& a : row) {
        if (!std::isfinite(a.real()) || !std::isfinite(a.imag())) return fail(setup.measured_origin + ": a modal constant is not finite");
      }
    }
  }
  if (setup.measured_constants && !distinct.count(MaterialField::kDensity)) {
    return fail("--reference-at: the modal constants weigh the part, so they tell densities; add density to --fit");
  }
  if (setup.measured_constants && setup.measured_mass_kg) {
    return fail("--reference-at with --mass: both weigh the part; give one");
  }
  const std::size_t residuals =
      setup.measured_hz.size() + (setup.measured_mass_kg ? 1 : 0) + (setup.measured_constants ? 1 : 0);
  if (residuals < parameters) {
    return fail(setup.measured_origin + ": " + std::to_string(residuals) + " measurement(s) for " + std::to_string(parameters) +
                " parameters; a fit needs at least as many measurements as parameters");
  }
  const bool all_materials = fitted.size() == used.size();
  if (all_materials && distinct.count(MaterialField::kYoungsModulus) && distinct.count(MaterialField::kDensity) &&
      !setup.measured_mass_kg && !setup.measured_constants) {
    return fail("--fit E,density of every material of the part: frequencies depend on E / density only, so scaling "
                "both by the same factor changes nothing; give the part's measured mass with --mass (or, with --shapes "
                "from calibrated receptances, the reference point with --reference-at), or fit fewer");
  }
  if (max_iterations < 1 || max_iterations > 10000) return fail("max_iterations must be in 1..10000");
  return true;
}

namespace {

// The fitted parameters in order (material by material, fields in the options' order) and
// their nominal values in the internal form.
std::vector<Parameter> fitted_parameters(const CalibrationSetup& setup, const CalibrationOptions& options,
                                         std::vector<double>* nominal_values) {
  std::vector<Parameter> parameters;
  for (MaterialIndex m : fitted_materials(setup, options)) {
    for (MaterialField f : options.fields) {
      parameters.push_back({m, f});
      const Material& nominal = setup.library.at(m);
      if (nominal_values) {
        nominal_values->push_back(f == MaterialField::kYoungsModulus ? std::log(nominal.youngs_modulus_pa)
                                  : f == MaterialField::kDensity     ? std::log(nominal.density_kg_per_m3)
                                                                     : nominal.poisson_ratio);
      }
    }
  }
  return parameters;
}

}  // namespace

CalibrationResiduals calibration_residuals(const CalibrationSetup& setup, const CalibrationOptions& options,
                                           std::span<const double> parameters) {
  std::string error;
  if (!options.IsValid(setup, &error)) throw InputError(error);
  CalibrationModel model(setup, fitted_parameters(setup, options, nullptr));
  if (parameters.size() != model.parameters().size()) {
    throw InputError("calibration: " + std::to_string(parameters.size()) + " parameter values for " +
                     std::to_string(model.parameters().size()) + " parameters");
  }
  FrequencyCost cost(model, setup);
  CalibrationResiduals r;
  r.residuals.resize(static_cast<std::size_t>(cost.num_residuals()));
  r.jacobian.resize(r.residuals.size() * parameters.size());
  const double* blocks[] = {parameters.data()};
  double* jacobians[] = {r.jacobian.data()};
  r.ok = cost.Evaluate(blocks, r.residuals.data(), jacobians);
  return r;
}

CalibrationResult calibrate(const CalibrationSetup& setup, const CalibrationOptions& options) {
  const auto began = std::chrono::steady_clock::now();
  std::string error;
  if (!options.IsValid(setup, &error)) throw InputError(error);
  std::vector<double> p;
  const std::vector<Parameter> parameters = fitted_parameters(setup, options, &p);
  CalibrationModel model(setup, parameters);
  // The model must give as many modes as were measured before any fit starts.
  {
    const auto nominal = [&]() {
      try {
        return model.evaluate(p.data(), false);
      } catch (const InputError& e) {  // e.g. more modes measured than the mesh has
        throw InputError("--layout: the nominal model cannot be solved for " + std::to_string(model.modes().back()) +
                         " modes: " + e.what());
      }
    };
    const CalibrationModel::Values first = nominal();
    if (!first.ok && first.constants_undefined) {
      throw InputError(setup.measured_origin + ": " + first.status);
    }
    if (!first.ok) {
      throw InputError("--layout: the nominal model cannot be solved for " + std::to_string(model.modes().back()) +
                       " modes: " + first.status);
    }
    // A measurement no fit within the ranges can approach is a wrong unit, mode list or part,
    // not a material property; refused before its residual overflows.
    const double beyond = 10.0 * kCalibrationRangeFactor;
    const auto far = [&](double measured, double model) { return measured > beyond * model || measured * beyond < model; };
    for (std::size_t i = 0; i < setup.measured_hz.size(); ++i) {
      if (far(setup.measured_hz[i], first.frequencies_hz[i])) {
        throw InputError(setup.measured_origin + ": mode " + std::to_string(model.modes()[i]) + " = " + format_number(setup.measured_hz[i]) +
                         " Hz is more than " + format_number(beyond) + " times away from the nominal model's " +
                         format_number(first.frequencies_hz[i]) + " Hz, and a fit moves a frequency by at most a factor " +
                         format_number(kCalibrationRangeFactor) +
                         " (E and density each within a factor 100 of nominal, frequencies as sqrt(E / density)); check "
                         "the unit (Hz), the modes (lowest first) and the part's layout and clamps");
      }
    }
    if (setup.measured_mass_kg && far(*setup.measured_mass_kg, first.mass_kg)) {
      throw InputError("--mass " + format_number(*setup.measured_mass_kg) + " kg is more than " + format_number(beyond) +
                       " times away from the nominal model's " + format_number(first.mass_kg) +
                       " kg, beyond any density within a factor 100 of nominal; check the unit (kg) and the part");
    }
  }
  detail::quiet_ceres_logging();
  ceres::Problem problem;
  auto* cost = new FrequencyCost(model, setup);  // owned by the problem
  problem.AddResidualBlock(cost, nullptr, p.data());
  std::vector<double> lower(p.size()), upper(p.size());  // internal form
  for (std::size_t k = 0; k < parameters.size(); ++k) {
    const int i = static_cast<int>(k);
    if (parameters[k].field == MaterialField::kPoissonRatio) {
      lower[k] = kCalibrationPoissonMin;
      upper[k] = kCalibrationPoissonMax;
    } else {
      lower[k] = p[k] - std::log(kCalibrationRangeFactor);
      upper[k] = p[k] + std::log(kCalibrationRangeFactor);
    }
    problem.SetParameterLowerBound(p.data(), i, lower[k]);
    problem.SetParameterUpperBound(p.data(), i, upper[k]);
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = options.function_tolerance;
  solver.parameter_tolerance = options.parameter_tolerance;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);

  CalibrationResult result;
  result.iterations = static_cast<int>(summary.iterations.size());
  result.message = summary.message;
  result.status = summary.termination_type == ceres::CONVERGENCE ? CalibrationStatus::kConverged
                  : summary.termination_type == ceres::NO_CONVERGENCE ? CalibrationStatus::kNotConverged
                                                                       : CalibrationStatus::kFailed;
  const CalibrationModel::Values at = model.evaluate(p.data(), false);
  if (!at.ok) {
    result.status = CalibrationStatus::kFailed;
    result.message = at.status;
    return result;
  }
  result.modes = model.modes();
  result.model_hz = at.frequencies_hz;
  result.model_mass_kg = at.mass_kg;
  double sum = 0.0;
  for (std::size_t i = 0; i < setup.measured_hz.size(); ++i) {
    result.relative_residuals.push_back(at.frequencies_hz[i] / setup.measured_hz[i] - 1.0);
    sum += result.relative_residuals.back() * result.relative_residuals.back();
  }
  result.rms_relative_residual = std::sqrt(sum / static_cast<double>(setup.measured_hz.size()));
  result.constant_ratios = at.constant_ratios;
  result.calibrated = model.library_at(p.data());

  // Standard errors: Ceres' covariance (J^T J)^-1 scaled by the residual variance.
  const std::size_t residuals =
      setup.measured_hz.size() + (setup.measured_mass_kg ? 1 : 0) + (setup.measured_constants ? 1 : 0);
  std::vector<double> covariance(parameters.size() * parameters.size(), 0.0);
  bool have_covariance = false;
  double variance = 2.0 * summary.final_cost / static_cast<double>(std::max<std::size_t>(1, residuals - parameters.size()));
  std::string scale_note;
  if (setup.measured_constants) {
    // The frequencies' variance for the parameters they fix, and the constants' residual
    // weighted so that the scale it fixes has the variance of the modes' median log ratio:
    // 1.253 sigma / sqrt(n), sigma from the median absolute deviation (1.4826 MAD), so that the
    // mode the median leaves out does not widen it either.
    const std::size_t n = setup.measured_hz.size();
    double squares = 0.0;
    for (const double r : result.relative_residuals) squares += r * r;
    const double centre = median_of_logs(at.constant_ratios);
    std::vector<double> deviations;
    for (const double q : at.constant_ratios) deviations.push_back(std::abs(std::log(q) - centre));
    const double sigma = 1.4826 * median(deviations);
    const std::size_t frequency_dof = n + 1 > parameters.size() ? n + 1 - parameters.size() : 0;
    const double median_se = n > 1 ? 1.2533 * sigma / std::sqrt(static_cast<double>(n)) : 0.0;
    variance = frequency_dof > 0 ? squares / static_cast<double>(frequency_dof) : 0.0;
    if (frequency_dof > 0 && n > 1 && median_se > 0.0 && variance > 0.0) {
      cost->constant_weight = std::sqrt(variance) / median_se;
      scale_note = "; the constants' scale from the scatter of the " + std::to_string(n) +
                   " modes' log ratios (standard error of their median " + format_number(median_se) + ")";
    } else {
      variance = 0.0;  // no scatter to say how well the constants fix the scale
    }
  }
  if (residuals > parameters.size() && (!setup.measured_constants || variance > 0.0)) {
    ceres::Covariance::Options covariance_options;
    covariance_options.algorithm_type = ceres::DENSE_SVD;
    ceres::Covariance c(covariance_options);
    std::vector<std::pair<const double*, const double*>> blocks{{p.data(), p.data()}};
    if (c.Compute(blocks, &problem)) have_covariance = c.GetCovarianceBlock(p.data(), p.data(), covariance.data());
  }
  result.covariance_note = residuals <= parameters.size()
                               ? "as many measurements as parameters: the fit is exact, no standard error"
                           : have_covariance ? "Ceres covariance (dense SVD) times the residual variance " +
                                                   std::to_string(variance) + " (" + std::to_string(residuals - parameters.size()) +
                                                   " degrees of freedom)" + scale_note
                           : setup.measured_constants && variance == 0.0
                               ? "no scatter of the frequencies or of the modes' constant ratios to estimate errors from"
                               : "the Jacobian is rank deficient: the parameters are not all determined";
  for (std::size_t k = 0; k < parameters.size(); ++k) {
    FittedParameter f;
    f.material = parameters[k].material;
    f.material_name = setup.library.at(f.material).name;
    f.field = parameters[k].field;
    f.unit = unit_of(f.field);
    const Material& nominal = setup.library.at(f.material);
    const Material& fitted = result.calibrated.at(f.material);
    switch (f.field) {
      case MaterialField::kYoungsModulus:
        f.nominal = nominal.youngs_modulus_pa;
        f.estimate = fitted.youngs_modulus_pa;
        break;
      case MaterialField::kDensity:
        f.nominal = nominal.density_kg_per_m3;
        f.estimate = fitted.density_kg_per_m3;
        break;
      case MaterialField::kPoissonRatio:
        f.nominal = nominal.poisson_ratio;
        f.estimate = fitted.poisson_ratio;
        break;
    }
    // At a bound (to within the solver's parameter tolerance) the estimate is the range's edge.
    const double slack = 10.0 * options.parameter_tolerance * std::max(1.0, std::abs(p[k]));
    f.bound = p[k] <= lower[k] + slack ? BoundReached::kLower : p[k] >= upper[k] - slack ? BoundReached::kUpper : BoundReached::kNone;
    const bool log_form = f.field != MaterialField::kPoissonRatio;
    f.lower_bound = log_form ? f.nominal / kCalibrationRangeFactor : lower[k];
    f.upper_bound = log_form ? f.nominal * kCalibrationRangeFactor : upper[k];
    if (have_covariance && f.bound == BoundReached::kNone) {
      const double se = std::sqrt(std::max(0.0, variance * covariance[k * parameters.size() + k]));
      // Log parameters: the delta method carries the error to the value itself.
      f.standard_error = f.field == MaterialField::kPoissonRatio ? se : f.estimate * se;
    }
    result.parameters.push_back(f);
  }
  std::string at_bounds;
  for (const FittedParameter& f : result.parameters) {
    if (f.bound == BoundReached::kNone) continue;
    at_bounds += std::string(at_bounds.empty() ? "" : ", ") + f.material_name + " " + std::string(to_string(f.field)) + " at its " +
                 std::string(core::name_of(f.bound)) + " bound " +
                 format_number(f.bound == BoundReached::kLower ? f.lower_bound : f.upper_bound) + " " + f.unit;
  }
  if (!at_bounds.empty() && result.status != CalibrationStatus::kFailed) {
    result.status = CalibrationStatus::kAtBound;
    result.message = "ended with " + at_bounds +
                     ": the measurements (" + setup.measured_origin +
                     ") lie beyond what the allowed materials give (or other modes, units or "
                     "clamps than the part's were given); the solver said: " + result.message;
    result.covariance_note += "; none for an estimate at its bound";
  }
  result.solves = model.solves;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  return result;
}

}  // namespace evovox::resonance
