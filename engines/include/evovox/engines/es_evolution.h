#pragma once
// Chapters 5 and 6's engine: a (mu + lambda) (or (mu, lambda)) evolution strategy over dual CPPN
// genomes, one network for the body and one for its open-loop control, without crossover or
// speciation. Each survivor makes lambda / mu mutants; a mutation acts on one network only
// (structural or weight changes equally likely, NEAT's operators) and counts only if it changes
// the phenotype and the caller accepts the robot. Selection keeps mu of the evaluated
// individuals: by fitness (rank selection with elitism), or with morphological (control)
// innovation protection by Pareto fronts on fitness and the body's (controller's) age, which a
// body (control) mutation resets to 0 when it changes at least `change_threshold` of the grid
// (6.2.2, 6.2.8-6.2.10).

#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "evovox/core/batch_evaluator.h"
#include "evovox/core/enum_names.h"
#include "evovox/core/evolution.h"
#include "evovox/cppn/control_decoder.h"
#include "evovox/cppn/decoder.h"
#include "evovox/cppn/inputs.h"
#include "evovox/engines/neat.h"

namespace evovox::engines {

enum class Protection { kNone, kMorphology, kControl };
enum class Frozen { kNone, kBody, kControl };

}  // namespace evovox::engines

template <>
struct evovox::core::EnumNames<evovox::engines::Protection> {
  using P = evovox::engines::Protection;
  static constexpr std::array<std::pair<P, std::string_view>, 3> pairs{
      {{P::kNone, "none"}, {P::kMorphology, "morphology"}, {P::kControl, "control"}}};
};
template <>
struct evovox::core::EnumNames<evovox::engines::Frozen> {
  using F = evovox::engines::Frozen;
  static constexpr std::array<std::pair<F, std::string_view>, 3> pairs{
      {{F::kNone, "none"}, {F::kBody, "body"}, {F::kControl, "control"}}};
};

template <>
struct evovox::core::EnumNames<evovox::cppn::ControllerKind> {
  using K = evovox::cppn::ControllerKind;
  static constexpr std::array<std::pair<K, std::string_view>, 2> pairs{
      {{K::kOpenLoop, "open-loop"}, {K::kClosedLoop, "closed-loop"}}};
};

namespace evovox::engines {

struct EsOptions {
  int parents = 25;    // mu (6.2.3)
  int offspring = 25;  // lambda, a multiple of mu
  bool plus = true;    // (mu + lambda): parents compete with their mutants; false: (mu, lambda)
  Protection protection = Protection::kNone;
  // A body (control) mutation resets the age only when it changes at least this fraction of all
  // grid voxels (6.2.10: 0.2 or 0.4; 0: any change).
  double change_threshold = 0.0;
  Frozen frozen = Frozen::kNone;  // chapter 5: evolve one network only
  // Tries for a mutation that changes the phenotype and is accepted; after that the last try.
  int mutation_attempts = 100;
  // NEAT's operators and their parameters (activations: chapter 6's by default).
  NeatOptions operators = [] {
    NeatOptions o;
    o.activations = {cppn::Activation::kSigmoid, cppn::Activation::kSine,      cppn::Activation::kAbs,
                     cppn::Activation::kNegAbs,  cppn::Activation::kSquare,    cppn::Activation::kNegSquare,
                     cppn::Activation::kSqrtAbs, cppn::Activation::kNegSqrtAbs};
    return o;
  }();

  bool IsValid(std::string* error) const;
};

// One robot's genome: its body network and its control network, and their ages (generations
// since the last resetting mutation).
struct DualGenome {
  cppn::Genome body;
  cppn::Genome control;
  int body_age = 0;
  int control_age = 0;
};

class EsEvolution : public core::Evolution {
 public:
  // `body` decodes the body network (its materials: the robot's); `control` the control network
  // (two outputs for an open-loop controller, 32 for a closed-loop one). `accept` says whether a robot may enter the population (6.2.3: at least 10 %
  // of the grid filled, 5 % muscle); empty accepts all. Throws InputError for invalid options.
  EsEvolution(const EsOptions& options, std::vector<cppn::CppnInput> inputs, cppn::DecoderSpec body,
              cppn::ControlDecoderSpec control, GridSize grid, double voxel_size_m, core::BatchEvaluator& evaluator,
              std::uint64_t seed, std::function<bool(const VoxelLayout&)> accept = {});

  const core::GenerationStats& step() override;
  int generation() const override { return generation_; }
  nlohmann::json checkpoint() const override;
  void restore(const nlohmann::json& doc, const std::string& origin) override;

  VoxelLayout decode(const DualGenome& genome) const;
  const std::vector<DualGenome>& population() const { return population_; }
  // The best individual's body age at each generation (chapter 5's early convergence).
  const std::vector<int>& best_body_age() const { return best_body_age_; }

  // One mutant of `parent` (exposed for tests): which network changed is in `body_changed`, its
  // phenotype (already decoded to compare it with the parent's) in `phenotype`.
  DualGenome mutate(const DualGenome& parent, const VoxelLayout& parent_phenotype, bool* body_changed,
                    VoxelLayout* phenotype = nullptr);
  // The survivors' indices among `fitness` / `ages` by the options' rule (exposed for tests).
  std::vector<std::size_t> select(const std::vector<double>& fitness, const std::vector<int>& ages) const;

 private:
  EsOptions options_;
  std::vector<cppn::CppnInput> inputs_;
  cppn::DecoderSpec body_decoder_;
  cppn::ControlDecoderSpec control_decoder_;
  GridSize grid_;
  double voxel_size_m_;
  Eigen::ArrayXXd input_table_;
  core::BatchEvaluator& evaluator_;
  std::function<bool(const VoxelLayout&)> accept_;
  NeatEngine operators_;  // NEAT's mutation operators, innovations and their random numbers
  // A closed-loop controller's networks have 32 outputs, so their node and innovation numbers are
  // their own engine's; open-loop ones share operators_ (as they always have: same results).
  std::optional<NeatEngine> control_operators_;
  NeatEngine& control_ops() { return control_operators_ ? *control_operators_ : operators_; }
  std::mt19937_64 rng_;
  int generation_ = 0;
  std::vector<DualGenome> population_;  // the generation to evaluate: survivors, then mutants
  // Their decoded robots, once each (survivors keep theirs; rebuilt on restore).
  std::vector<VoxelLayout> phenotypes_;
  std::vector<int> best_body_age_;
};

}  // namespace evovox::engines
