// Example 6: a new task in a few dozen lines, evolved by the engines that tune and walk.
//
// A Task says what it measures (named objectives with unit and goal) and how to evaluate a
// phenotype; the engines, the pool, the run files and `evovox stats` need nothing else. This
// one asks for a layout whose stiff voxels fill a target share of the grid and sit, on average,
// as far from the clamped end (x = 0) as a target distance: a toy stand-in for a mass and
// balance requirement. Adding it to evovox is this file plus one line in CMakeLists.txt.
//
// Sample runs:
//   build/examples/ex6_new_task                 # 30% stiff, centroid at 60% of the length
//   build/examples/ex6_new_task 0.5 0.25        # half stiff, centroid at a quarter
// Exit code 0 when the best layout is within 2% on both objectives.

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "evovox/core/evaluation_pool.h"
#include "evovox/core/run_files.h"
#include "evovox/engines/cppn_evolution.h"

namespace {

using namespace evovox;

// 1. The task: two objectives, each a signed error that should go to zero.
class StiffShareTask : public core::Task {
 public:
  StiffShareTask(double share, double centroid) : share_(share), centroid_(centroid) {
    description_.name = "stiff-share";
    description_.phenotype = "any two-material layout (1 soft, 2 stiff); empty voxels count as soft";
    description_.objectives = {{"share_error", "stiff share error", "1", core::Goal::kTowardZero, "", 0},
                               {"centroid_error", "stiff centroid error", "1", core::Goal::kTowardZero, "", 0}};
  }
  const core::TaskDescription& description() const override { return description_; }
  std::unique_ptr<core::TaskEvaluator> make_evaluator() const override { return std::make_unique<Evaluator>(*this); }

 private:
  struct Evaluator : core::TaskEvaluator {
    explicit Evaluator(const StiffShareTask& t) : task(t) {}
    core::Evaluation evaluate(const VoxelLayout& layout) override {
      double stiff = 0.0, x_sum = 0.0;
      for (int z = 0; z < layout.size().nz; ++z)
        for (int y = 0; y < layout.size().ny; ++y)
          for (int x = 0; x < layout.size().nx; ++x) {
            if (layout.at(x, y, z) != 2) continue;
            stiff += 1.0;
            x_sum += (x + 0.5) / layout.size().nx;
          }
      core::Evaluation e;
      e.objectives = {stiff / static_cast<double>(layout.size().count()) - task.share_,
                      stiff > 0 ? x_sum / stiff - task.centroid_ : 1.0};
      e.fitness = 1.0 / (1e-6 + e.objectives[0] * e.objectives[0] + e.objectives[1] * e.objectives[1]);
      e.valid = true;
      e.status = "ok";
      return e;
    }
    const StiffShareTask& task;
  };
  double share_, centroid_;
  core::TaskDescription description_;
};

}  // namespace

int main(int argc, char** argv) {
  const double share = argc > 1 ? std::atof(argv[1]) : 0.3;
  const double centroid = argc > 2 ? std::atof(argv[2]) : 0.6;

  // 2. The engine: CPPN-NEAT with chapter 7's inputs and decoder, over the threaded pool.
  const StiffShareTask task(share, centroid);
  core::EvaluationPool pool(task, 2);
  const cppn::DecoderSpec decoder{cppn::DecoderKind::kStiffOrSoft, {1, 2}, std::nullopt};
  engines::NeatOptions neat;
  neat.population_size = 20;
  engines::CppnEvolution evolution(neat, cppn::chapter7_inputs(), decoder, {20, 5, 1}, 1e-3, pool, 1);
  for (int g = 0; g < 60; ++g) evolution.step();

  // 3. The run records know the task only through its description.
  std::printf("%s", core::generations_csv(task.description(), {evolution.history().back()}).c_str());
  const core::Evaluation& best = evolution.best()->evaluation;
  std::printf("best: share error %+.3f, centroid error %+.3f after %ld evaluations\n", best.objectives[0],
              best.objectives[1], pool.evaluations());
  return std::abs(best.objectives[0]) < 0.02 && std::abs(best.objectives[1]) < 0.02 ? 0 : 1;
}
