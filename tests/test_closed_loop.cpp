// Chapter 6.2.5's closed-loop controllers: the layout's "closed_loop" field (file, wire, cache),
// the muscle networks computed by hand (clock, touch, own and neighbours' previous outputs, bias,
// recurrence), the decoder's 32 bits, robots driven by them (strains of +-14 % at output +-1, the
// touch sensor, independence of the integration step), and the es engine evolving them.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "evovox/core/evaluation_pool.h"
#include "evovox/cppn/control_decoder.h"
#include "evovox/engines/es_evolution.h"
#include "evovox/locomotion/locomotion_task.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/material_library.h"
#include "evovox/runs/distributed_evaluation.h"
#include "evovox/softbody/muscle_networks.h"
#include "support/errors.h"

namespace evovox {
namespace {

// Synapse numbers (ClosedLoopControl): input i -> hidden j is 2 i + j; hidden j -> hidden k is
// 10 + 2 j + k; hidden j -> output is 14 + j.
constexpr int kClock = 0, kTouch = 1, kOwn = 2, kNeighbours = 3, kBias = 4;
constexpr std::size_t to_hidden(int input, int hidden) { return static_cast<std::size_t>(2 * input + hidden); }
constexpr std::size_t recurrent(int from, int to) { return static_cast<std::size_t>(10 + 2 * from + to); }
constexpr std::size_t to_output(int hidden) { return static_cast<std::size_t>(14 + hidden); }

SynapseWeights synapses(std::initializer_list<std::pair<std::size_t, int>> set) {
  SynapseWeights w{};
  for (const auto& [index, weight] : set) w[index] = static_cast<std::int8_t>(weight);
  return w;
}

ClosedLoopControl uniform_control(std::size_t voxels, const SynapseWeights& w) {
  ClosedLoopControl c;
  c.synapses.assign(voxels, w);
  return c;
}

// One muscle cell alone in a 1x1x1 grid.
softbody::MuscleNetworks single(const SynapseWeights& w) {
  return softbody::MuscleNetworks(uniform_control(1, w), GridSize{1, 1, 1}, {{{0, 0, 0}, true}});
}

TEST(MuscleNetworks, ClockThroughOneHiddenNode) {
  auto net = single(synapses({{to_hidden(kClock, 0), 1}, {to_output(0), 1}}));
  for (double t : {0.0, 0.0125, 0.025, 0.06, 0.075}) {
    net.update(t, {});
    const double clock = std::sin(2.0 * std::numbers::pi * 10.0 * t);
    EXPECT_NEAR(net.outputs()[0], std::tanh(std::tanh(clock)), 1e-15) << t;
  }
  // An inhibitory output synapse flips the sign; a missing one silences the muscle.
  auto flipped = single(synapses({{to_hidden(kClock, 1), 1}, {to_output(1), -1}}));
  flipped.update(0.025, {});
  EXPECT_NEAR(flipped.outputs()[0], -std::tanh(std::tanh(1.0)), 1e-15);
  auto silent = single(synapses({{to_hidden(kClock, 0), 1}, {to_output(1), 1}}));
  silent.update(0.025, {});
  EXPECT_EQ(silent.outputs()[0], 0.0);
}

TEST(MuscleNetworks, TouchBiasRecurrenceAndOwnPreviousOutput) {
  auto touch = single(synapses({{to_hidden(kTouch, 0), 1}, {to_output(0), 1}}));
  touch.update(0.0, {1});
  EXPECT_NEAR(touch.outputs()[0], std::tanh(std::tanh(1.0)), 1e-15);
  touch.update(0.001, {0});
  EXPECT_EQ(touch.outputs()[0], 0.0);
  touch.update(0.002, {});  // no sensors: nothing touches
  EXPECT_EQ(touch.outputs()[0], 0.0);

  // h0(k) = tanh(bias - h0(k-1)): the recurrent synapse reads the previous update's value.
  auto recur = single(synapses({{to_hidden(kBias, 0), 1}, {recurrent(0, 0), -1}, {to_output(0), 1}}));
  double h = 0.0;
  for (int k = 0; k < 6; ++k) {
    recur.update(0.001 * k, {});
    h = std::tanh(1.0 - h);
    EXPECT_NEAR(recur.outputs()[0], std::tanh(h), 1e-15) << k;
  }
  // Cross-coupled hidden nodes: h1(k) = tanh(h0(k-1)), h0(k) = tanh(bias); out = tanh(h1).
  auto cross = single(synapses({{to_hidden(kBias, 0), 1}, {recurrent(0, 1), 1}, {to_output(1), 1}}));
  cross.update(0.0, {});
  EXPECT_EQ(cross.outputs()[0], 0.0);
  cross.update(0.001, {});
  EXPECT_NEAR(cross.outputs()[0], std::tanh(std::tanh(std::tanh(1.0))), 1e-15);

  // o(k) = tanh(tanh(bias + o(k-1))).
  auto own = single(synapses({{to_hidden(kBias, 0), 1}, {to_hidden(kOwn, 0), 1}, {to_output(0), 1}}));
  double o = 0.0;
  for (int k = 0; k < 5; ++k) {
    own.update(0.001 * k, {});
    o = std::tanh(std::tanh(1.0 + o));
    EXPECT_NEAR(own.outputs()[0], o, 1e-15) << k;
  }
}

TEST(MuscleNetworks, NeighboursMeanCountsLinkedCellsAndPassiveOnesAsZero) {
  // A row of three cells: a leader (bias only), a follower (reads its neighbours), and a passive
  // cell beside the follower. Grid 3x1x1, cells in simulator order 0, 1, 2.
  ClosedLoopControl c;
  c.synapses = {synapses({{to_hidden(kBias, 0), 1}, {to_output(0), 1}}),
                synapses({{to_hidden(kNeighbours, 0), 1}, {to_output(0), 1}}),
                synapses({{to_hidden(kBias, 0), 1}, {to_output(0), 1}})};
  softbody::MuscleNetworks net(c, GridSize{3, 1, 1}, {{{0, 0, 0}, true}, {{1, 0, 0}, true}, {{2, 0, 0}, false}});
  net.update(0.0, {});
  const double leader = std::tanh(std::tanh(1.0));
  EXPECT_NEAR(net.outputs()[0], leader, 1e-15);
  EXPECT_EQ(net.outputs()[1], 0.0) << "neighbours had not moved yet";
  EXPECT_EQ(net.outputs()[2], 0.0) << "passive cells have no network";
  net.update(0.001, {});
  EXPECT_NEAR(net.outputs()[1], std::tanh(std::tanh(0.5 * leader)), 1e-15) << "mean of the leader and the passive cell";
  std::vector<double> strains;
  net.strains(strains);
  EXPECT_NEAR(strains[0], 0.14 * leader, 1e-15);

  // Updates happen at 0, 1, 2 ... ms whatever the step that reaches them.
  EXPECT_EQ(net.updates_until(-1e-9), 0);
  EXPECT_EQ(net.updates_until(0.0), 1);
  EXPECT_EQ(net.updates_until(0.00099), 1);
  EXPECT_EQ(net.updates_until(0.001), 2);
  EXPECT_EQ(net.updates_until(0.0025), 3);
}

TEST(ClosedLoopControl, SurvivesTheFileAndTheWireAndIsPartOfThePhenotype) {
  VoxelLayout robot(GridSize{2, 1, 1}, 0.01, MaterialIndex{2});
  ClosedLoopControl c;
  c.clock_frequency_hz = 8.0;
  c.update_interval_s = 0.002;
  c.synapses = {synapses({{0, 1}, {14, -1}}), synapses({{3, -1}, {15, 1}, {9, 1}})};
  robot.set_closed_loop(c);
  const VoxelLayout back = VoxelLayout::from_json_text(robot.to_json_text(), "robot.json");
  ASSERT_TRUE(back.closed_loop());
  EXPECT_EQ(*back.closed_loop(), c);
  EXPECT_EQ(runs::decode_layout(runs::encode_layout(robot)).closed_loop(), robot.closed_loop());
  EXPECT_EQ(synapses_to_text(c.synapses[1]), "000-00000+00000+");

  // The evaluation cache tells the same body with other synapses apart.
  struct CountSynapses : core::Task {
    core::TaskDescription d{"synapses", {{"score", "score", "1", core::Goal::kMaximize, "", 0}}, {}, "any"};
    const core::TaskDescription& description() const override { return d; }
    struct E : core::TaskEvaluator {
      core::Evaluation evaluate(const VoxelLayout& p) override {
        core::Evaluation e;
        e.valid = true;
        e.fitness = p.closed_loop() ? static_cast<double>(p.closed_loop()->synapses[0][0]) : -5.0;
        e.objectives = {e.fitness};
        return e;
      }
    };
    std::unique_ptr<core::TaskEvaluator> make_evaluator() const override { return std::make_unique<E>(); }
  } task;
  core::EvaluationPool pool(task, 1);
  VoxelLayout other = robot;
  ClosedLoopControl inhibited = c;
  inhibited.synapses[0][0] = -1;
  other.set_closed_loop(inhibited);
  const auto e = pool.evaluate({robot, other, VoxelLayout(GridSize{2, 1, 1}, 0.01, MaterialIndex{2})});
  EXPECT_EQ(e[0].fitness, 1.0);
  EXPECT_EQ(e[1].fitness, -1.0);
  EXPECT_EQ(e[2].fitness, -5.0);
  EXPECT_EQ(pool.evaluations(), 3);

  // One controller per robot; bad values are refused naming the field and the range.
  EXPECT_NE(test::input_error_of([&] { robot.set_control(ActuationControl{5.0, {0.0, 0.0}}); }).find("one controller"),
            std::string::npos);
  const auto refused = [](const std::string& closed) {
    return test::input_error_of([&] {
      VoxelLayout::from_json_text(R"({"size": [2, 1, 1], "voxel_size_m": 0.01, "closed_loop": )" + closed +
                                      R"(, "layers": [["22"]]})",
                                  "robot.json");
    });
  };
  const std::string ok = R"("0000000000000000")";
  EXPECT_NE(refused(R"({"synapses": [)" + ok + "]}").find("has synapses for 1 voxels, the grid has 2"), std::string::npos);
  EXPECT_NE(refused(R"({"synapses": [)" + ok + R"(, "00000000000000x0"]})").find("entry 1 of 'synapses'"),
            std::string::npos);
  EXPECT_NE(refused(R"({"clock_frequency_hz": 0, "synapses": [)" + ok + "," + ok + "]}").find("(0, 1000] Hz"),
            std::string::npos);
  EXPECT_NE(refused(R"({"strain_amplitude": 0.9, "synapses": [)" + ok + "," + ok + "]}").find("(0, 0.5]"),
            std::string::npos);
  EXPECT_NE(refused(R"({"update_interval_s": 0.09, "synapses": [)" + ok + "," + ok + "]}").find("half a clock period"),
            std::string::npos);
  EXPECT_NE(refused(R"({"synapses": 3})").find("robot.json: field 'closed_loop'"), std::string::npos);
  EXPECT_NE(test::input_error_of([] {
              VoxelLayout::from_json_text(
                  R"({"size": [1, 1, 1], "voxel_size_m": 0.01, "control": {"frequency_hz": 5, "phase_offsets_rad": [0]},
                      "closed_loop": {"synapses": ["0000000000000000"]}, "layers": [["2"]]})",
                  "both.json");
            }).find("one controller"),
            std::string::npos);
}

TEST(ControlDecoder, ClosedLoopReadsAPresenceAndASignBitPerSynapse) {
  cppn::ControlDecoderSpec spec;
  spec.kind = cppn::ControllerKind::kClosedLoop;
  EXPECT_EQ(spec.outputs_needed(), 32);
  Eigen::ArrayXXd out = Eigen::ArrayXXd::Constant(2, 32, -0.3);  // all absent
  out(0, 0) = 0.2;   // synapse 0 present, sign output -0.3: inhibitory
  out(0, 30) = 0.9;  // synapse 15 present
  out(0, 31) = 0.1;  //   excitatory
  out(1, 2) = 1e-9;  // synapse 1 present...
  out(1, 3) = 0.0;   //   sign exactly 0: inhibitory
  const ClosedLoopControl c = cppn::decode_closed_loop(spec, out);
  EXPECT_EQ(synapses_to_text(c.synapses[0]), "-00000000000000+");
  EXPECT_EQ(synapses_to_text(c.synapses[1]), "0-00000000000000");
  EXPECT_EQ(c.clock_frequency_hz, 10.0);
  EXPECT_EQ(c.strain_amplitude, 0.14);
  spec.closed_loop.update_interval_s = 0.2;
  EXPECT_NE(test::input_error_of([&] { spec.validate(); }).find("update_interval_s"), std::string::npos);
}

// A 2x1x1 muscle bar in free space: its length while the controller holds a constant output.
double bar_length(const SynapseWeights& w, const locomotion::LocomotionOptions& options, double* displacement = nullptr) {
  const MaterialLibrary library = MaterialLibrary::builtin("soft-robot");
  VoxelLayout bar(GridSize{2, 1, 1}, 0.01, MaterialIndex{1});  // muscle
  EXPECT_TRUE(softbody::is_actuated(library.at(1)));
  bar.set_closed_loop(uniform_control(2, w));
  locomotion::Recording rec;
  rec.frame_interval_s = 0.01;
  const locomotion::LocomotionResult r = locomotion::simulate_locomotion(bar, library, options, &rec);
  EXPECT_EQ(r.status, softbody::SimulationStatus::kCompleted) << r.message;
  if (displacement) *displacement = r.displacement_voxels;
  const auto& last = rec.frames.back();
  return std::hypot(last[1][0] - last[0][0], last[1][1] - last[0][1], last[1][2] - last[0][2]);
}

locomotion::LocomotionOptions free_space() {
  locomotion::LocomotionOptions o;
  o.physics.gravity_m_per_s2 = 0.0;
  o.physics.floor = false;
  o.settle_time_s = 0.05;
  o.actuation_cycles = 3;  // 0.3 s of the 10 Hz clock
  return o;
}

TEST(ClosedLoopRobot, OutputOneStrainsAMuscleByTheAmplitude) {
  // Bias -> h0 -> output: a constant output tanh(tanh(1)) = 0.642, strain 0.0899.
  const double strain = 0.14 * std::tanh(std::tanh(1.0));
  EXPECT_NEAR(bar_length(synapses({{to_hidden(kBias, 0), 1}, {to_output(0), 1}}), free_space()), 0.01 * (1.0 + strain),
              0.01 * 1e-3);
  EXPECT_NEAR(bar_length(synapses({{to_hidden(kBias, 0), 1}, {to_output(0), -1}}), free_space()), 0.01 * (1.0 - strain),
              0.01 * 1e-3);
  // No synapses: the muscles rest and the robot does not move.
  double moved = 1.0;
  EXPECT_NEAR(bar_length(SynapseWeights{}, free_space(), &moved), 0.01, 1e-9);
  EXPECT_LT(moved, 1e-9);
}

TEST(ClosedLoopRobot, TouchSensorsReadTheFloor) {
  // Touch -> h0 -> output: on the floor the bar lengthens; in free space it never does.
  const SynapseWeights touch = synapses({{to_hidden(kTouch, 0), 1}, {to_output(0), 1}});
  locomotion::LocomotionOptions on_floor;
  on_floor.settle_time_s = 0.2;
  on_floor.actuation_cycles = 3;
  EXPECT_NEAR(bar_length(touch, on_floor), 0.01 * (1.0 + 0.14 * std::tanh(std::tanh(1.0))), 0.01 * 2e-3);
  EXPECT_NEAR(bar_length(touch, free_space()), 0.01, 1e-9);
}

TEST(ClosedLoopRobot, TheControllerDoesNotDependOnTheIntegrationStep) {
  // A clocked, self-exciting network (clock, own output and a recurrent node): its bar's length
  // after 0.3 s at two fixed steps agrees because the networks update every 1 ms either way.
  const SynapseWeights w = synapses({{to_hidden(kClock, 0), 1}, {to_hidden(kOwn, 0), -1}, {recurrent(0, 1), 1},
                                     {to_hidden(kBias, 1), -1}, {to_output(0), 1}, {to_output(1), 1}});
  locomotion::LocomotionOptions coarse = free_space(), fine = free_space();
  coarse.physics.fixed_time_step_s = 1e-4;
  fine.physics.fixed_time_step_s = 0.5e-4;
  const double a = bar_length(w, coarse), b = bar_length(w, fine);
  EXPECT_NEAR(a, b, 0.01 * 2e-3) << a << " vs " << b;
  EXPECT_GT(std::abs(a - 0.01), 1e-4) << "the muscle moved";
}

// Scores a closed-loop robot by its share of excitatory synapses, and its muscle share.
class SynapseTask : public core::Task {
 public:
  SynapseTask() { description_ = {"synapse-share", {{"score", "score", "1", core::Goal::kMaximize, "", 0}}, {}, "any"}; }
  const core::TaskDescription& description() const override { return description_; }
  std::unique_ptr<core::TaskEvaluator> make_evaluator() const override { return std::make_unique<Evaluator>(); }

 private:
  struct Evaluator : core::TaskEvaluator {
    core::Evaluation evaluate(const VoxelLayout& p) override {
      core::Evaluation e;
      e.valid = p.closed_loop().has_value();
      double score = 0.0;
      if (e.valid) {
        for (const SynapseWeights& w : p.closed_loop()->synapses)
          for (std::int8_t s : w) score += s > 0 ? 1.0 : 0.0;
        score /= 16.0 * static_cast<double>(p.materials().size());
        for (MaterialIndex m : p.materials()) score += m == 1 ? 0.1 / static_cast<double>(p.materials().size()) : 0.0;
      }
      e.fitness = score;
      e.objectives = {score};
      e.status = "ok";
      return e;
    }
  };
  core::TaskDescription description_;
};

TEST(EsClosedLoop, EvolvesThirtyTwoOutputControlNetworksAndResumesExactly) {
  SynapseTask task;
  cppn::ControlDecoderSpec control;
  control.kind = cppn::ControllerKind::kClosedLoop;
  const cppn::DecoderSpec body{cppn::DecoderKind::kPresenceBinary, {1, 2}, std::nullopt};
  engines::EsOptions o;
  o.parents = 5;
  o.offspring = 5;
  o.protection = engines::Protection::kControl;
  const GridSize grid{4, 4, 3};
  core::EvaluationPool pool_a(task, 2), pool_b(task, 1), pool_c(task, 2);
  engines::EsEvolution whole(o, cppn::chapter2_inputs(), body, control, grid, 0.01, pool_a, 5);
  for (const engines::DualGenome& g : whole.population()) {
    EXPECT_EQ(g.body.output_count, 2);
    EXPECT_EQ(g.control.output_count, 32);
  }
  const VoxelLayout first = whole.decode(whole.population().front());
  ASSERT_TRUE(first.closed_loop());
  EXPECT_FALSE(first.control());
  EXPECT_EQ(first.closed_loop()->synapses.size(), grid.count());
  // Control mutations change the synapses (and grow the 32-output networks) without touching the body.
  core::EvaluationPool pool_probe(task, 1);
  engines::EsEvolution probe(o, cppn::chapter2_inputs(), body, control, grid, 0.01, pool_probe, 5);
  engines::DualGenome g = probe.population().front();
  int control_changes = 0;
  for (int k = 0; k < 30; ++k) {
    bool body_changed = true;
    VoxelLayout child_phenotype;
    const engines::DualGenome child = probe.mutate(g, first, &body_changed, &child_phenotype);
    if (!body_changed) {
      ++control_changes;
      EXPECT_EQ(child_phenotype.materials(), first.materials());
      EXPECT_NE(child_phenotype.closed_loop(), first.closed_loop());
      EXPECT_EQ(child.control_age, 0);
    }
  }
  EXPECT_GT(control_changes, 0);

  for (int gen = 0; gen < 10; ++gen) whole.step();
  engines::EsEvolution part(o, cppn::chapter2_inputs(), body, control, grid, 0.01, pool_b, 5);
  for (int gen = 0; gen < 4; ++gen) part.step();
  const nlohmann::json saved = nlohmann::json::parse(part.checkpoint().dump());
  ASSERT_TRUE(saved.at("engine").contains("control_operators"));
  engines::EsEvolution resumed(o, cppn::chapter2_inputs(), body, control, grid, 0.01, pool_c, 77);
  resumed.restore(saved, "checkpoint.json");
  for (int gen = 4; gen < 10; ++gen) resumed.step();
  for (std::size_t gen = 0; gen < whole.history().size(); ++gen) {
    EXPECT_EQ(resumed.history()[gen].best_fitness, whole.history()[gen].best_fitness) << gen;
    EXPECT_EQ(resumed.history()[gen].median_fitness, whole.history()[gen].median_fitness) << gen;
  }
  EXPECT_GT(whole.history().back().best_ever_fitness, whole.history().front().best_fitness);

  // A closed-loop checkpoint is not an open-loop run's, and the other way round.
  core::EvaluationPool pool_d(task, 1);
  engines::EsEvolution open(o, cppn::chapter2_inputs(), body, {}, grid, 0.01, pool_d, 5);
  EXPECT_NE(test::input_error_of([&] { open.restore(saved, "closed.json"); }).find("/engine/control_operators"),
            std::string::npos);
  nlohmann::json no_operators = saved;
  no_operators["engine"].erase("control_operators");
  EXPECT_NE(test::input_error_of([&] { resumed.restore(no_operators, "cut.json"); }).find("missing"), std::string::npos);
}

}  // namespace
}  // namespace evovox
