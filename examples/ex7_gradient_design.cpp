// Example 7: gradient frequency design and material calibration through the library.
//
// Shows what `evovox tune --method gradient` and `evovox calibrate` wire together: the
// resonance task's continuous relaxation (a per-voxel fraction between the soft and the stiff
// material), the gradient engine (MMA with filtering, projection and a discrete polish) turning
// it into a printable two-material layout, and a calibration that recovers the materials of
// the "printed" layout from its frequencies.
//
// Sample runs:
//   build/examples/ex7_gradient_design
//   evovox tune --method gradient --shape 24x6 --modes 6 --budget 600 --out ex7-run   (the same, as a run)
// Exit code 0 when the printable layout reaches its targets within 1 % on every mode and the
// calibration recovers both Young's moduli within 1 %.

#include <cmath>
#include <cstdio>

#include "evovox/core/evaluation_pool.h"
#include "evovox/gradient/gradient_design.h"
#include "evovox/resonance/calibration.h"
#include "evovox/resonance/resonance_task.h"

int main() {
  using namespace evovox;

  // 1. A reachable target: the frequencies of a known two-material layout of a 24x6 beam.
  resonance::ResonanceSetup setup;
  setup.envelope = VoxelLayout({24, 6, 1}, 1e-3, MaterialIndex{1});
  setup.library = MaterialLibrary::builtin("paper-two");
  setup.modal.mode_count = 6;
  setup.targets_hz.assign(6, 1.0);
  VoxelLayout hidden = setup.envelope;
  for (int x = 0; x < 24; ++x)
    for (int y = 0; y < 6; ++y) hidden.set(x, y, 0, (x < 12 && (y == 0 || y == 5)) || x % 7 == 3 ? 2 : 1);
  setup.targets_hz = resonance::ResonanceTask(setup).make_evaluator()->evaluate(hidden).measurements;
  const resonance::ResonanceTask task(setup);

  // 2. Gradient design from the uniform middle design and three random ones, 600 modal solves.
  gradient::GradientOptions options;
  options.budget = 600;
  core::EvaluationPool pool(task, 2);
  const gradient::GradientSummary summary = gradient::GradientDesign(task, pool, options).run();
  std::printf("%s\n", summary.message.c_str());
  bool ok = summary.termination != gradient::Termination::kFailed;
  for (std::size_t i = 0; ok && i < summary.final_evaluation.objectives.size(); ++i) {
    const double error = summary.final_evaluation.objectives[i];
    std::printf("mode %zu: target %.1f Hz, printable layout %.1f Hz (%+.3f%%)\n", i + 1, setup.targets_hz[i],
                summary.final_evaluation.measurements[i], 100.0 * error);
    ok = ok && std::abs(error) < 0.01;
  }

  // 3. "Print" the layout with materials 10 % softer and 5 % stiffer than nominal, "measure"
  //    its frequencies, and calibrate the library back from them.
  const VoxelLayout printed = task.phenotype(summary.final_design);
  std::vector<Material> as_printed = setup.library.materials();
  as_printed[0].youngs_modulus_pa *= 0.90;
  as_printed[1].youngs_modulus_pa *= 1.05;
  fem::ModalOptions measure;
  measure.mode_count = 6;
  fem::ModalModel bench(printed, MaterialLibrary("as printed", "", as_printed), {}, {}, measure);
  resonance::CalibrationSetup calibration;
  calibration.layout = printed;
  calibration.library = setup.library;
  calibration.measured_hz = bench.solve(printed).frequencies_hz;
  const resonance::CalibrationResult fit = resonance::calibrate(calibration, {});
  for (const auto& p : fit.parameters) {
    const double truth = as_printed[p.material - 1].youngs_modulus_pa;
    std::printf("%s: E nominal %.4g Pa, calibrated %.4g Pa, as printed %.4g Pa\n", p.material_name.c_str(), p.nominal,
                p.estimate, truth);
    ok = ok && std::abs(p.estimate / truth - 1.0) < 0.01;
  }
  return ok && fit.status == resonance::CalibrationStatus::kConverged ? 0 : 1;
}
