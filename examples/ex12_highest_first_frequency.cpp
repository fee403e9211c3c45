// Example 12: the highest first natural frequency within a stiff-material budget.
//
// The classic eigenfrequency problem of topology optimization, between two printable materials
// rather than material and void: a cantilever may be at most 30 % stiff material; where should
// that material go so that the part's first natural frequency is as high as possible? One
// target far above the all-stiff frequency turns the tuning objective into it: below the
// target, (f / t - 1)^2 falls as f rises. The gradient engine then places the material, and
// the result is compared with the layouts an engineer would draw by hand on the same budget.
//
// Sample runs:
//   build/examples/ex12_highest_first_frequency
//   echo 1e7 > high.csv
//   evovox tune --method gradient --shape 24x6 --targets high.csv --modes 1 --max-stiff-fraction 0.3
//     (the same, as a run; its default budget of 2 000 solves)
// Exit code 0 when the designed layout keeps the budget and its first frequency is above every
// hand-drawn layout's.

#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "evovox/core/evaluation_pool.h"
#include "evovox/gradient/gradient_design.h"
#include "evovox/resonance/resonance_task.h"

int main() {
  using namespace evovox;
  constexpr int kLength = 24, kDepth = 6;
  constexpr double kBudget = 0.3;  // largest share of stiff voxels
  const MaterialIndex soft{1}, stiff{2};

  // 1. The 24x6 cantilever of paper-two (clamped at x = 0), one target far out of reach, the
  //    stiff share limited.
  resonance::ResonanceSetup setup;
  setup.envelope = VoxelLayout({kLength, kDepth, 1}, 1e-3, soft);
  setup.library = MaterialLibrary::builtin("paper-two");
  setup.modal.mode_count = 1;
  setup.targets_hz = {1e7};
  setup.max_stiff_fraction = kBudget;
  const resonance::ResonanceTask task(setup);

  // 2. Gradient design: MMA with the limit as a constraint, filtering, projection, a discrete
  //    polish that keeps the limit.
  gradient::GradientOptions options;
  options.budget = 1000;
  core::EvaluationPool pool(task, 2);
  const gradient::GradientSummary summary = gradient::GradientDesign(task, pool, options).run();
  std::printf("%s\n", summary.message.c_str());
  if (summary.termination == gradient::Termination::kFailed || !summary.final_evaluation.valid) return 1;
  const VoxelLayout designed = task.phenotype(summary.final_design);
  const double designed_hz = summary.final_evaluation.measurements[0];
  const double share = task.stiff_fraction(designed);
  std::printf("designed: first frequency %.1f Hz, stiff share %.3f, %ld modal solves\n", designed_hz, share,
              summary.solves);
  bool ok = share <= kBudget + 1e-12;

  // 3. Hand-drawn layouts with the same share of stiff voxels (43 of 144): the root third of
  //    the beam, the top and bottom fibres from the root, and a uniform sprinkle.
  const int stiff_voxels = static_cast<int>(kBudget * kLength * kDepth);
  auto drawn = [&](const std::function<bool(int x, int y)>& first_choice) {
    VoxelLayout layout = setup.envelope;
    int placed = 0;
    // Columns from the root; within a column the voxels first_choice prefers, then the others.
    for (int pass = 0; pass < 2; ++pass)
      for (int x = 0; x < kLength; ++x)
        for (int y = 0; y < kDepth; ++y)
          if (placed < stiff_voxels && first_choice(x, y) == (pass == 0) && layout.at(x, y, 0) != stiff) {
            layout.set(x, y, 0, stiff);
            ++placed;
          }
    return layout;
  };
  const std::vector<std::pair<std::string, VoxelLayout>> by_hand{
      {"root block", drawn([](int, int) { return true; })},
      {"fibres from the root", drawn([](int, int y) { return y == 0 || y == kDepth - 1; })},
      {"sprinkled", drawn([](int x, int y) { return (x * kDepth + y) % 10 < 3; })},
  };
  const auto evaluator = task.make_evaluator();
  for (const auto& [name, layout] : by_hand) {
    const core::Evaluation e = evaluator->evaluate(layout);
    if (!e.valid) {
      std::printf("%s: %s\n", name.c_str(), e.status.c_str());
      return 1;
    }
    const double hz = e.measurements[0];
    std::printf("by hand, %s: first frequency %.1f Hz, stiff share %.3f\n", name.c_str(), hz, task.stiff_fraction(layout));
    ok = ok && hz < designed_hz;
  }
  return ok ? 0 : 1;
}
