#pragma once
// The resonance-tuning task of Cheney 2017, chapter 7: place materials inside a fixed envelope
// so that its lowest natural frequencies match a target profile.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "evovox/fem/boundary_conditions.h"
#include "evovox/fem/mesh.h"
#include "evovox/fem/modal_model.h"
#include "evovox/materials/material_library.h"
#include "evovox/resonance/frequency_objective.h"
#include "evovox/core/differentiable_task.h"
#include "evovox/core/task.h"

namespace evovox::resonance {

// Weight of the squared relative error of mode i (1-based) of n in the fitness.
enum class ErrorWeighting {
  kLinear,     // (n - i + 1) / n, the seed's default (7.3.3)
  kQuadratic,  // ((n - i + 1) / n)^2, the seed's first-mode experiment (7.4.2)
  kUniform,    // 1
  kFirstMode,  // 1 for mode 1, 0 otherwise
};
}  // namespace evovox::resonance

namespace evovox::resonance {
// Which solved mode a target is compared with.
enum class ModeMatching {
  kSorted,  // target i: the i-th lowest frequency (the seed's rule)
  kShape,   // target i: the solved mode most like reference mode i by the modal assurance criterion
};
}  // namespace evovox::resonance

template <>
struct evovox::core::EnumNames<evovox::resonance::ModeMatching> {
  using M = evovox::resonance::ModeMatching;
  static constexpr std::array<std::pair<M, std::string_view>, 2> pairs{{{M::kSorted, "sorted"}, {M::kShape, "shape"}}};
};

template <>
struct evovox::core::EnumNames<evovox::resonance::ErrorWeighting> {
  using W = evovox::resonance::ErrorWeighting;
  static constexpr std::array<std::pair<W, std::string_view>, 4> pairs{
      {{W::kLinear, "linear"}, {W::kQuadratic, "quadratic"}, {W::kUniform, "uniform"}, {W::kFirstMode, "first"}}};
};

namespace evovox::resonance {

// Throws InputError naming `field` and the allowed names.
inline ErrorWeighting parse_weighting(const std::string& text, const std::string& field) {
  return core::parse_enum<ErrorWeighting>(text, field);
}
std::vector<double> mode_weights(ErrorWeighting weighting, int modes);


struct ResonanceSetup {
  VoxelLayout envelope;  // occupied voxels form the fixed shape
  MaterialLibrary library;
  fem::MeshOptions mesh;
  fem::BoundaryConditions conditions;
  // modal.mode_count = number of targets. The fitness needs frequencies only, hence the looser
  // (and faster) tolerances of FrequenciesOnly().
  fem::ModalOptions modal = fem::ModalOptions::FrequenciesOnly();
  std::vector<double> targets_hz;
  ErrorWeighting weighting = ErrorWeighting::kLinear;
  // Frequency bands no mode may lie in (a penalty in the loss, frequency_objective.h), checked
  // over the lowest max(targets, band_modes) modes.
  std::vector<FrequencyBand> bands;
  int band_modes = 0;
  // Limits on the share of the stiffest material (mean design variable, 0..1) and on the mass
  // (kg); a layout beyond one is invalid for the evolutionary engines and a constraint for the
  // gradient methods. Absent: no limit.
  std::optional<double> max_stiff_fraction;
  std::optional<double> max_mass_kg;
  // Mode tracking by shape: with kShape, target i follows reference mode i (a column of
  // `reference_shapes`, over the mesh's dofs; empty: the modes of the envelope filled with the
  // stiffest material), so that a target means "first torsion" rather than "third lowest"
  // when modes cross. 2 x targets modes are solved as candidates; each target takes, greedily
  // from the largest MAC down, a distinct one.
  ModeMatching matching = ModeMatching::kSorted;
  Eigen::MatrixXd reference_shapes;
};

// Also a DifferentiableTask: one variable per envelope voxel, its position between the most
// compliant (0) and the stiffest (1) material; with more than two materials the variable runs
// through the library in order of stiffness (levels = library size), blending neighbours.
class ResonanceTask : public core::DifferentiableTask {
 public:
  // Throws InputError when the targets do not fit (count, order, sign) or the envelope is bad.
  explicit ResonanceTask(ResonanceSetup setup);
  // Objectives error_mode_1 .. error_mode_n, the signed relative errors (f_i - t_i) / t_i;
  // measurements frequency_mode_1 .. frequency_mode_n in Hz.
  const core::TaskDescription& description() const override { return description_; }
  std::unique_ptr<core::TaskEvaluator> make_evaluator() const override;
  // The per-mode table (target, achieved, error) and the mean and largest absolute errors.
  nlohmann::json report(const core::Evaluation& evaluation) const override;
  const ResonanceSetup& setup() const { return setup_; }
  // The objective the fitness is built from, shared with the gradient methods.
  const FrequencyObjective& objective() const { return objective_; }

  // The continuous relaxation (differentiable_task.h). The loss is the objective's L; where two
  // solved eigenvalues come within 1e-3 of each other (a square section's bending pair) the
  // continuous loss sees them smoothed (smooth_close_pairs), so it stays differentiable where
  // they cross; elsewhere it is the discrete loss exactly.
  core::DesignSpace design_space() const override;
  std::vector<core::LinearConstraint> constraints() const override;
  std::unique_ptr<core::ContinuousEvaluator> make_continuous_evaluator(const core::RelaxationOptions& options) const override;
  VoxelLayout phenotype(std::span<const double> x) const override;
  std::vector<double> design_of(const VoxelLayout& phenotype) const override;
  double loss(const core::Evaluation& evaluation) const override;
  // sqrt(w_i) (f_i / t_i - 1); none with frequency bands (their modes are not in an evaluation).
  std::vector<double> residuals(const core::Evaluation& evaluation) const override;
  // The material blend of a design (for pictures and direct solves).
  fem::MaterialBlend blend_of(std::span<const double> x, double penalty) const;
  // Modes solved per evaluation: max(targets, band_modes, and 2 x targets with shape matching).
  int solved_modes() const;
  // The order in which a solve's modes meet the objective: with sorted matching 0, 1, 2, ...;
  // with shape matching the mode matched to each target first, then the others ascending (for
  // the band check).
  std::vector<int> mode_order(const fem::ModalResult& result) const;
  // Mass (kg) and stiff fraction of a layout on the envelope.
  double mass_kg(const VoxelLayout& layout) const;
  double stiff_fraction(const VoxelLayout& layout) const;
  // A result against the run's limits, from one solve of its lowest solved_modes() modes: its
  // stiff fraction and mass (kg) with their limits (null: none) and whether each holds
  // (`stiff_fraction_met`, `mass_met`), and for every avoided band the
  // modes inside it (numbered by frequency, lowest first, with their Hz) or, when it is clear,
  // the nearest solved mode and its distance from the band (Hz); `modes_checked` says how many
  // modes that covers (a band above them all is clear only as far as they go). `met`: false when
  // a limit or a band is broken. The penalty keeps optima out of bands but cannot promise it,
  // hence the check. Throws std::runtime_error when the solve fails.
  nlohmann::json limits_report(const VoxelLayout& layout) const;

 private:
  ResonanceSetup setup_;
  FrequencyObjective objective_;
  core::TaskDescription description_;
  std::vector<std::size_t> design_voxels_;  // envelope voxels, ascending
  std::vector<MaterialIndex> order_;        // library indices, most compliant first
  Eigen::MatrixXd reference_;               // shape matching: one column per target
};

// The lowest frequencies of the envelope filled with the most compliant and with the stiffest
// material of the library: the range the targets of section 7.3.4 are drawn from. Throws
// std::runtime_error when either modal solve fails (a numerical failure, not bad input).
struct FrequencyBounds {
  std::vector<double> soft_hz;
  std::vector<double> stiff_hz;
};
FrequencyBounds frequency_bounds(const ResonanceSetup& setup);

// Section 7.3.4: f_i = (stiff_i + soft_i) / 2 + (stiff_i - soft_i) / 2 * U(-0.5, 0.5) for each
// mode (the middle 50 % of the range), then sorted ascending.
std::vector<double> generate_profile(const FrequencyBounds& bounds, std::uint64_t profile_seed);

// Targets from a file: JSON (a list of numbers, or an object with "targets_hz") or CSV/text
// (numbers separated by commas, spaces or newlines; '#' starts a comment). Throws InputError
// naming the file when a value is not a positive number or the list is not ascending.
// `what` names the values in messages ("target", "measured frequency").
std::vector<double> load_targets(const std::filesystem::path& path, const std::string& what = "target");
// The same files, but a table's `mode` column may leave modes out (measurements of the modes a
// test showed: whole numbers 1..1000, each once); the modes of each frequency, ascending.
struct NumberedFrequencies {
  std::vector<int> modes;
  std::vector<double> hz;
};
NumberedFrequencies load_numbered_frequencies(const std::filesystem::path& path, const std::string& what);
// Throws InputError unless there are at least `modes` targets, all positive and ascending.
void validate_targets(const std::vector<double>& targets, int modes, const std::string& origin,
                      const std::string& what = "target");
// Messages for targets outside [soft, stiff] (unreachable with the library); empty if none.
std::vector<std::string> reachability_warnings(const std::vector<double>& targets, const FrequencyBounds& bounds);
// Messages for targets inside a band to avoid: the objective asks for a mode there and the band
// penalty forbids it, so at most one of the two can be met; empty if none.
std::vector<std::string> band_warnings(const std::vector<double>& targets, const std::vector<FrequencyBand>& bands);

}  // namespace evovox::resonance
