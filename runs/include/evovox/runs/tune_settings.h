#pragma once
// Settings of a tuning run (`evovox tune`, `evovox profile`): what config.json and --config files
// hold, validated once, and the problem they describe (task, decoder, engine options).

#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "evovox/core/enum_names.h"
#include "evovox/cppn/decoder.h"
#include "evovox/cppn/inputs.h"
#include "evovox/engines/direct_evolution.h"
#include "evovox/engines/neat.h"
#include "evovox/gradient/gradient_design.h"
#include "evovox/resonance/resonance_task.h"
#include "evovox/runs/settings_table.h"

namespace evovox::runs {

// How CPPN outputs become materials in a tuning run.
enum class ResonanceDecoder {
  kAuto,       // threshold for two materials, ordered otherwise
  kThreshold,  // output > 0: the stiffest material, else the most compliant
  kOrdered,    // output binned over all materials in order of stiffness
};
// How a tuning run optimizes.
enum class TuneMethod {
  kEvolution,     // the --encoding's evolutionary engine (CPPN-NEAT by default)
  kGradient,      // gradient design from continuous materials (--optimizer, MMA by default)
  kHybrid,        // CPPN-NEAT for --hybrid-share of the budget, then gradient design from its best
  kLeastSquares,  // gradient design with Ceres least squares on the residuals
};
// The unit of a mesh file's coordinates.
enum class LengthUnit { kMillimetre, kMetre };

}  // namespace evovox::runs

template <>
struct evovox::core::EnumNames<evovox::runs::ResonanceDecoder> {
  using D = evovox::runs::ResonanceDecoder;
  static constexpr std::array<std::pair<D, std::string_view>, 3> pairs{
      {{D::kAuto, "auto"}, {D::kThreshold, "threshold"}, {D::kOrdered, "ordered"}}};
};
template <>
struct evovox::core::EnumNames<evovox::runs::TuneMethod> {
  using M = evovox::runs::TuneMethod;
  static constexpr std::array<std::pair<M, std::string_view>, 4> pairs{
      {{M::kEvolution, "evolution"}, {M::kGradient, "gradient"}, {M::kHybrid, "hybrid"}, {M::kLeastSquares, "lsq"}}};
};
template <>
struct evovox::core::EnumNames<evovox::runs::LengthUnit> {
  using U = evovox::runs::LengthUnit;
  static constexpr std::array<std::pair<U, std::string_view>, 2> pairs{{{U::kMillimetre, "mm"}, {U::kMetre, "m"}}};
};

namespace evovox::runs {

struct TuneSettings {
  std::string task = "resonance";  // what config.json says the run does (task_from_config)
  // The problem.
  std::string shape = "40x10";
  std::string layout;                             // envelope file; overrides shape
  std::string envelope;                           // a closed mesh (.stl/.off/.obj/.ply) voxelised into the envelope
  int resolution = 40;                            // voxels along the envelope mesh's longest side
  LengthUnit envelope_unit = LengthUnit::kMillimetre;
  // Built-in name or JSON file; empty: the --layout file's recorded library, else paper-two.
  std::string materials;
  double voxel_size_m = 1e-3;
  std::vector<std::string> clamp{"x-min"};
  int modes = 10;
  resonance::ErrorWeighting weights = resonance::ErrorWeighting::kLinear;
  std::string targets;  // file; empty = generated profile
  long profile_seed = 1;
  ResonanceDecoder decoder = ResonanceDecoder::kAuto;
  std::vector<std::string> inputs{"x", "y", "z", "d", "r_xy", "theta_xy", "r_yz", "theta_yz", "r_xz", "theta_xz", "bias"};
  // Frequency bands no mode may enter, "LOW:HIGH" in Hz, checked over max(modes, band_modes)
  // modes; limits on the stiff fraction (0..1) and the mass (kg). Absent limits: none.
  std::vector<std::string> avoid;
  int band_modes = 0;
  std::optional<double> max_stiff_fraction;
  std::optional<double> max_mass_kg;
  // Which solved mode a target is compared with (sorted, or by shape against the modes of
  // `match_reference`, a layout on the envelope's grid; empty: the all-stiff envelope).
  resonance::ModeMatching match = resonance::ModeMatching::kSorted;
  std::string match_reference;
  // The method, and the gradient methods' settings (gradient_design.h has their meaning).
  TuneMethod method = TuneMethod::kEvolution;
  gradient::Algorithm optimizer = gradient::Algorithm::kMma;
  int starts = 4;
  long budget = 2000;           // modal solves of a gradient, hybrid or lsq run
  double filter_radius = 1.5;   // voxel edges
  double penalty = 3.0;         // SIMP exponent of the continuation
  gradient::PolishMoves polish = gradient::PolishMoves::kPairs;
  double polish_share = 0.25;   // of the budget kept for the discrete polish
  double hybrid_share = 0.5;    // of the budget spent by CPPN-NEAT in a hybrid run
  // The evolution.
  int generations = 1000;
  int population = 30;
  long seed = 1;
  int runs = 1;
  engines::SelectionMode selection = engines::SelectionMode::kFitness;
  // CPPN-NEAT: the best fraction of each species that may be parents (NEAT's survival
  // threshold, engines::NeatOptions::survival_fraction); 1, every member, is the seed's.
  double survival_fraction = 1.0;
  engines::Encoding encoding = engines::Encoding::kCppn;
  int threads = 0;
  double max_memory_gib = 0.0;  // for all threads' models together; 0: the machine's memory
  int checkpoint_every = 25;
  std::string out = "evovox-run";
  // How to run it (not saved).
  std::string config_file;
  std::string resume_dir;
  bool quiet = false;

  // Ranges no option check covers (values from config files); the message names the field.
  bool IsValid(std::string* error) const;
  // The gradient engine's options these settings ask for (seed, budget, starts, ...).
  gradient::GradientOptions gradient_options() const;
};

// config.json, --config and resume: every saved setting of TuneSettings.
const SettingsTable<TuneSettings>& tune_settings_table();

struct TuneProblem {
  std::shared_ptr<resonance::ResonanceTask> task;
  resonance::FrequencyBounds bounds;
  engines::NeatOptions neat;
  engines::DirectOptions direct;
  gradient::GradientOptions gradient;  // for the gradient methods (hybrid: the whole budget)
  std::vector<cppn::CppnInput> inputs;
  cppn::DecoderSpec decoder;
  std::vector<std::string> warnings;       // targets outside the all-soft .. all-stiff range
  std::vector<std::string> band_warnings;  // targets inside a band to avoid
  std::array<double, 3> envelope_origin_m{};  // grid origin in the mesh's frame (0 for shapes)
  // The `materials` setting that names the library used, for config.json: the setting itself
  // when given, else the built-in's name, else empty (the --layout file's own library).
  std::string materials_setting;
};
// Throws InputError for invalid settings or inputs (files, targets, clamps).
TuneProblem build_problem(const TuneSettings& settings);

}  // namespace evovox::runs
