#pragma once
// Settings of a soft-robot run (`evovox robot`): what config.json and --config files hold,
// validated once, and the problem they describe (palette, locomotion or cage task, decoder).

#include <memory>
#include <optional>
#include <string>

#include "evovox/core/enum_names.h"
#include "evovox/cage/cage_task.h"
#include "evovox/cppn/decoder.h"
#include "evovox/electro/electro_task.h"
#include "evovox/engines/es_evolution.h"
#include "evovox/engines/neat.h"
#include "evovox/locomotion/locomotion_task.h"
#include "evovox/runs/settings_table.h"

namespace evovox::runs {

// How CPPN outputs become a robot.
enum class RobotDecoder {
  kPresence,      // chapter 2: presence, then the largest of one output per material
  kHierarchical,  // chapter 3: present / muscle or tissue / muscle type
  kTwoTraits,     // chapter 4: present / conductive / muscle (the electro task's cells)
};

}  // namespace evovox::runs

template <>
struct evovox::core::EnumNames<evovox::runs::RobotDecoder> {
  using D = evovox::runs::RobotDecoder;
  static constexpr std::array<std::pair<D, std::string_view>, 3> pairs{
      {{D::kPresence, "presence"}, {D::kHierarchical, "hierarchical"}, {D::kTwoTraits, "two-traits"}}};
};

namespace evovox::runs {

// Everything that shapes a robot run, with the defaults `evovox robot` runs without arguments.
// What `task` may name, and the message's list of them.
bool is_robot_task(const std::string& name);
inline constexpr const char* kRobotTasks = "locomotion, cage-reach, cage-move, electro";

struct RobotSettings {
  // What the robots are evolved for: locomotion (chapter 2), cage-reach or cage-move (chapter 3:
  // reach out of, or squeeze out of, a cage through its apertures), electro (chapter 4: walk,
  // driven by action potentials through conductive cells).
  std::string task = "locomotion";
  // Cage tasks: the cage's footprint x footprint x height in voxels, and its apertures' diameter.
  std::string cage = "15x15x11";
  int aperture = 10;
  // Electro: the pacemaker's cell (centre, top-centre, top-corner or X,Y,Z; 4.3.1), what starts
  // the waves (pacemaker or touch, 4.3.3), the pacemaker's beats per second (40 or 80, 4.3.2),
  // the simulated time after settling (0.5 s: 20 beats at 40 per second) and which stroke a
  // firing muscle makes first (contraction or expansion, 4.3.4).
  std::string pacemaker = "centre";
  std::string drive = "pacemaker";
  double pacemaker_rate_hz = 40.0;
  double evaluation_s = 0.5;
  std::string first_stroke = "contraction";
  // A 4x4x4 grid and 20 generations finish in two to four minutes on two cores; chapter 6's
  // 5x5x5 takes several times longer, because robots with stiff voxels need a ten times smaller
  // time step (see docs/soft-robots.md).
  std::string shape = "4x4x4";
  // Unset, these take the task's defaults (task_defaults()): for walking and caged robots 1 cm
  // voxels as in evosoro, the soft-robot palette, the presence decoder and 0.5 s of settling; for
  // electro robots 1 mm voxels (VoxCad's lattice, at which the seed's 40-80 beats per second are
  // slower than the body's own vibrations), the electro palette, the two-traits decoder and
  // 0.05 s of settling. A run's config.json records the values used.
  std::optional<double> voxel_size_m;
  std::optional<std::string> materials;
  std::optional<RobotDecoder> decoder;
  std::optional<double> settle_s;
  engines::Encoding encoding = engines::Encoding::kCppn;
  // The engine: neat (CPPN-NEAT over one network) or es (chapters 5-6: a (mu + lambda) strategy
  // over a body network and a control network, each robot carrying its own open-loop
  // controller; the population splits into mu = lambda = population / 2). For es: innovation
  // protection (none, morphology, control), the fraction of the grid a body mutation must change
  // to reset the age (6.2.10), a network kept frozen (none, body, control; chapter 5), and
  // (mu, lambda) instead of (mu + lambda). The es controller: open-loop (a phase per voxel and a
  // global frequency) or closed-loop (6.2.5: a recurrent network per muscle voxel with touch
  // and proprioception, clocked at 10 Hz; cycles count the clock's periods).
  std::string engine = "neat";
  cppn::ControllerKind controller = cppn::ControllerKind::kOpenLoop;
  engines::Protection protect = engines::Protection::kNone;
  double change_threshold = 0.0;
  engines::Frozen freeze = engines::Frozen::kNone;
  bool comma = false;
  // fitness: NEAT; pareto: multi-objective NEAT on the task's objectives (chapter 3: behaviour and
  // size); random: parents drawn at random (the control treatment).
  engines::SelectionMode selection = engines::SelectionMode::kFitness;
  // Engine neat: the best fraction of each species that may be parents (NEAT's survival
  // threshold, engines::NeatOptions::survival_fraction); 1, every member, is the seed's.
  double survival_fraction = 1.0;
  int generations = 20;
  // Unset, these take the engine's and task's defaults (task_defaults()), the seed's setups:
  // chapter 2's NEAT 30 robots measured over 10 cycles, any body with a muscle voxel; chapter 3's
  // cages 20 cycles (3.3.1); chapters 5-6's es 25 parents + 25 mutants over 20 cycles, robots
  // refused below 10 % of the grid filled or 5 % of it muscle (5.3.3, 6.2.3). min_muscle counts
  // the body's voxels, min_muscle_grid the grid's.
  std::optional<int> population;
  long seed = 1;
  int threads = 0;
  std::optional<int> cycles;
  double frequency_hz = 4.0;
  locomotion::Penalty penalty = locomotion::Penalty::kNone;
  // Locomotion: also simulate each robot at half its step and divide the fitness of one whose
  // displacement changes by more than this on halving by change / tolerance
  // (LocomotionOptions::step_tolerance). Unset: one simulation per robot (runs saved before it
  // existed resume so).
  std::optional<double> step_tolerance;
  std::optional<double> min_fill;
  std::optional<double> min_muscle;
  std::optional<double> min_muscle_grid;
  bool self_collision = false;
  // The soft-body model (softbody::PhysicsModel): voxelyze, voxelyze-mid-frame,
  // voxelyze-corrected or classic. A run directory from before this setting existed resumes with
  // classic, one from before physics_revision 2 with voxelyze-mid-frame for voxelyze: the models
  // it was made with.
  std::string physics = "voxelyze";
  // What the physics names meant when the settings were written (softbody::kPhysicsRevision);
  // saved in config.json so that a run saved before it resumes as it was made.
  int physics_revision = softbody::kPhysicsRevision;
  int checkpoint_every = 5;
  // Independent runs with consecutive seeds, out/seed-N each (across MPI ranks under mpirun).
  int runs = 1;
  std::string out = "evovox-robot";
  // How to run it (not saved).
  std::string config_file;
  std::string resume_dir;
  bool quiet = false;

  // Ranges no option check covers (values from config files); the message names the field.
  bool IsValid(std::string* error) const;
  // These settings with every unset one given the task's default (see voxel_size_m).
  RobotSettings task_defaults() const;
  double voxel_size() const { return *task_defaults().voxel_size_m; }
  double settle_time() const { return *task_defaults().settle_s; }
  int population_size() const { return *task_defaults().population; }
  int actuation_cycles() const { return *task_defaults().cycles; }
};

// config.json, --config and resume: every saved setting of RobotSettings.
const SettingsTable<RobotSettings>& robot_settings_table();

struct RobotProblem {
  GridSize grid;
  MaterialLibrary library;
  locomotion::LocomotionOptions options;
  cppn::DecoderSpec decoder;
  std::shared_ptr<core::Task> task;                    // the run's task, one of:
  std::shared_ptr<locomotion::LocomotionTask> locomotion;
  std::shared_ptr<cage::CageTask> cage;
  std::shared_ptr<electro::ElectroTask> electro;
};
// Throws InputError for invalid settings (the message names the field and the allowed range).
RobotProblem build_problem(const RobotSettings& settings);

// The locomotion options the settings describe (cycles, settling, frequency, penalty, rules).
locomotion::LocomotionOptions locomotion_options(const RobotSettings& settings);
// How a run simulates its robots, for its best_robot.json ("simulation"), so that `evovox
// simulate` replays a robot as the run measured it: task, cycles, settle_s, frequency_hz, physics,
// self_collision, and the task's own (electro: pacemaker, drive, pacemaker_rate_hz, evaluation_s,
// first_stroke; cage tasks: cage, aperture). Task defaults resolved.
nlohmann::json simulation_record(const RobotSettings& settings);

// The electro task's options the settings describe for a robot grid (the pacemaker's cell is
// placed in it); throws InputError naming the setting.
electro::ElectroOptions electro_options(const RobotSettings& settings, const GridSize& grid);
// Settings newer than a saved run (its config.json) take the value the run was made with, so a
// resumed or rebuilt run is the one it was: the first physics model (classic) when the file names
// none, voxelyze-mid-frame for a voxelyze run saved without a physics_revision, no muscle rule on
// the grid when it has no min_muscle_grid.
void keep_saved_run_semantics(RobotSettings& settings, const nlohmann::json& saved_config);

// The cage task's options the settings describe (cage, aperture, behaviour, cycles, physics);
// throws InputError naming the setting.
cage::CageOptions cage_options(const RobotSettings& settings);

}  // namespace evovox::runs
