// Example 3: resonance tuning through the library, on a small beam.
//
// Shows the pieces `evovox tune` wires together: a ResonanceTask (envelope, materials, targets
// generated as in section 7.3.4), a CPPN decoder that keeps the envelope and places the stiff
// or the soft material, and CPPN-NEAT driving it for a few generations.
//
// Run: build/examples/ex3_tune_small_beam
// Exit code 0 when the best fitness never decreased and the best layout beats generation 0.

#include <cstdio>

#include "evovox/core/evaluation_pool.h"
#include "evovox/engines/cppn_evolution.h"
#include "evovox/resonance/resonance_task.h"

int main() {
  using namespace evovox;

  // 1. The problem: a 16x4 cantilever of paper-two materials, first 4 modes.
  resonance::ResonanceSetup setup;
  setup.envelope = VoxelLayout({16, 4, 1}, 1e-3, MaterialIndex{1});
  setup.library = MaterialLibrary::builtin("paper-two");
  setup.modal.mode_count = 4;
  setup.targets_hz.assign(4, 1.0);  // placeholder until the bounds are known

  // 2. Targets from the middle half between the all-soft and all-stiff beams.
  const resonance::FrequencyBounds bounds = resonance::frequency_bounds(setup);
  setup.targets_hz = resonance::generate_profile(bounds, 5);
  const resonance::ResonanceTask task(setup);

  // 3. Decoder: CPPN output > 0 -> stiff (index 2), else soft (index 1), inside the envelope.
  cppn::DecoderSpec decoder{cppn::DecoderKind::kStiffOrSoft, {1, 2}, setup.envelope};

  // 4. NEAT with a small population, two evaluation threads.
  engines::NeatOptions neat;
  neat.population_size = 16;
  core::EvaluationPool pool(task, 2);
  engines::CppnEvolution evolution(neat, cppn::chapter7_inputs(), decoder, {16, 4, 1}, 1e-3, pool, 1);
  for (int g = 0; g < 25; ++g) evolution.step();

  // 5. Report and check.
  const auto& best = *evolution.best();
  std::printf("mode   target (Hz)  achieved (Hz)   error\n");
  for (int i = 0; i < 4; ++i) {
    std::printf("%4d %13.1f %14.1f %7.2f%%\n", i + 1, setup.targets_hz[static_cast<std::size_t>(i)],
                best.evaluation.measurements[static_cast<std::size_t>(i)],
                100.0 * best.evaluation.objectives[static_cast<std::size_t>(i)]);
  }
  const auto& history = evolution.history();
  bool monotone = true;
  for (std::size_t g = 1; g < history.size(); ++g) monotone = monotone && history[g].best_ever_fitness >= history[g - 1].best_ever_fitness;
  return monotone && history.back().best_ever_fitness >= history.front().best_fitness ? 0 : 1;
}
