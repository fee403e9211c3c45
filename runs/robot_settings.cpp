#include "evovox/runs/robot_settings.h"

#include <algorithm>
#include <cstdio>

#include "evovox/core/evolution.h"
#include "evovox/materials/input_error.h"
#include "evovox/runs/neat_selection.h"
#include "evovox/softbody/robot.h"

namespace evovox::runs {

const SettingsTable<RobotSettings>& robot_settings_table() {
  using S = RobotSettings;
  static const SettingsTable<RobotSettings> table({
      setting("task", "--task", &S::task),
      setting("cage", "--cage", &S::cage),
      setting("aperture", "--aperture", &S::aperture),
      setting("pacemaker", "--pacemaker", &S::pacemaker),
      setting("drive", "--drive", &S::drive),
      setting("pacemaker_rate_hz", "--pacemaker-rate", &S::pacemaker_rate_hz),
      setting("evaluation_s", "--evaluation-time", &S::evaluation_s),
      setting("first_stroke", "--first-stroke", &S::first_stroke),
      setting("shape", "--shape", &S::shape),
      optional_setting("voxel_size_m", "--voxel-size", &S::voxel_size_m),
      optional_setting("materials", "--materials", &S::materials),
      optional_setting("decoder", "--decoder", &S::decoder),
      setting("encoding", "--encoding", &S::encoding),
      setting("engine", "--engine", &S::engine),
      setting("controller", "--controller", &S::controller),
      setting("protect", "--protect", &S::protect),
      setting("change_threshold", "--change-threshold", &S::change_threshold),
      setting("freeze", "--freeze", &S::freeze),
      setting("comma", "--comma", &S::comma),
      setting("selection", "--selection", &S::selection),
      setting("survival_fraction", "--survival-fraction", &S::survival_fraction),
      setting("generations", "--generations", &S::generations),
      optional_setting("population", "--population", &S::population),
      setting("seed", "--seed", &S::seed),
      setting("threads", "--threads", &S::threads),
      optional_setting("cycles", "--cycles", &S::cycles),
      optional_setting("settle_s", "--settle", &S::settle_s),
      setting("frequency_hz", "--frequency", &S::frequency_hz),
      setting("penalty", "--penalty", &S::penalty),
      optional_setting("step_tolerance", "--step-tolerance", &S::step_tolerance),
      optional_setting("min_fill", "--min-fill", &S::min_fill),
      optional_setting("min_muscle", "--min-muscle", &S::min_muscle),
      optional_setting("min_muscle_grid", "--min-muscle-grid", &S::min_muscle_grid),
      setting("self_collision", "--self-collision", &S::self_collision),
      setting("physics", "--physics", &S::physics),
      setting("physics_revision", "", &S::physics_revision),  // no option: written by evovox
      setting("checkpoint_every", "--checkpoint-every", &S::checkpoint_every),
      setting("runs", "--runs", &S::runs),
      setting("out", "--out", &S::out),
  });
  return table;
}

bool RobotSettings::IsValid(std::string* error) const {
  // The values a run would use: unset ones are the task's defaults.
  if (!population || !cycles || !min_fill || !min_muscle || !min_muscle_grid || !settle_s || !voxel_size_m) {
    return task_defaults().IsValid(error);
  }
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!is_robot_task(task)) return fail("task = '" + task + "' (allowed: " + kRobotTasks + ")");
  const bool electro = task == "electro";
  if (decoder && (*decoder == RobotDecoder::kTwoTraits) != electro) {
    return fail(electro ? "decoder = " + std::string(core::name_of(*decoder)) +
                              ": the electro task's cells need decoder = two-traits (present / conductive / muscle)"
                        : "decoder = two-traits is the electro task's (present / conductive / muscle); task = " + task +
                              " takes presence or hierarchical");
  }
  if (!(pacemaker_rate_hz > 0.0 && pacemaker_rate_hz <= 1e4)) {
    return fail("pacemaker_rate_hz = " + std::to_string(pacemaker_rate_hz) + " is outside (0, 10000] beats per second");
  }
  if (!(evaluation_s > 0.0 && evaluation_s <= 60.0)) {
    return fail("evaluation_s = " + std::to_string(evaluation_s) + " is outside (0, 60] s");
  }
  if (!core::run_size_is_valid(generations, *population, error)) return false;
  if (*cycles < 1 || *cycles > 100000) return fail("cycles = " + std::to_string(*cycles) + " is outside the allowed range 1..100000");
  for (const auto& [name, value] : {std::pair{"min_fill", *min_fill}, std::pair{"min_muscle", *min_muscle},
                                    std::pair{"min_muscle_grid", *min_muscle_grid}}) {
    if (!(value >= 0.0 && value <= 1.0)) return fail(std::string(name) + " = " + std::to_string(value) + " is outside [0, 1]");
  }
  if (engine != "neat" && engine != "es") return fail("engine = '" + engine + "' (allowed: neat, es)");
  if (engine == "es") {
    if (*population % 2 != 0) {
      return fail("population = " + std::to_string(*population) + ": engine es needs an even population (mu = lambda = half)");
    }
    if (task != "locomotion") return fail("engine = es evolves walking robots with their controllers: task must be locomotion");
    if (encoding != engines::Encoding::kCppn || selection != engines::SelectionMode::kFitness) {
      return fail("engine = es has its own selection (--protect): leave encoding = cppn and selection = fitness");
    }
    if (decoder) return fail("engine = es decodes its body network itself (present, muscle or tissue): leave decoder unset");
  } else if (protect != engines::Protection::kNone || freeze != engines::Frozen::kNone || comma || change_threshold != 0.0 ||
             controller != cppn::ControllerKind::kOpenLoop) {
    return fail("controller, protect, freeze, comma and change_threshold belong to engine = es");
  }
  if (!(change_threshold >= 0.0 && change_threshold <= 1.0)) {
    return fail("change_threshold = " + std::to_string(change_threshold) + " is outside [0, 1]");
  }
  if (selection == engines::SelectionMode::kPareto && encoding == engines::Encoding::kDirect) {
    return fail("selection = pareto needs encoding = cppn (multi-objective NEAT)");
  }
  if (engine == "es" && survival_fraction != 1.0) {
    return fail("survival_fraction applies to engine = neat's species; engine es selects by --protect");
  }
  if (!survival_fraction_is_valid(survival_fraction, encoding, selection, error)) return false;
  if (step_tolerance && !(*step_tolerance > 0.0 && *step_tolerance <= 1.0)) {
    char shown[40];
    std::snprintf(shown, sizeof shown, "%.6g", *step_tolerance);
    return fail("step_tolerance = " + std::string(shown) +
                " is outside (0, 1] (a relative change of the displacement on halving the step; 0.02 is 2 %)");
  }
  if (step_tolerance && task != "locomotion") {
    return fail("step_tolerance checks a walking robot's displacement at half the step: task must be locomotion, not " + task);
  }
  // Pareto selection ranks on the displacement as well as on the fitness, and would keep a robot
  // the tolerance divides on the first front.
  if (step_tolerance && selection == engines::SelectionMode::kPareto) {
    return fail("step_tolerance divides the fitness, but selection = pareto also ranks on the displacement it leaves "
                "unchanged: use selection = fitness or random");
  }
  if (threads > 1024) return fail("threads = " + std::to_string(threads) + " is outside the allowed range 0..1024");
  if (physics_revision != softbody::kPhysicsRevision) {
    return fail("physics_revision = " + std::to_string(physics_revision) + ": this evovox writes revision " +
                std::to_string(softbody::kPhysicsRevision) + " (a run saved without one is read as it was made)");
  }
  if (checkpoint_every < 1) return fail("checkpoint_every must be >= 1");
  if (runs < 1 || runs > 10000) return fail("runs = " + std::to_string(runs) + " is outside the allowed range 1..10000");
  if (threads < 0) return fail("threads must be >= 0");
  if (voxel_size_m && !(*voxel_size_m > 0)) return fail("voxel_size_m must be > 0");
  return true;
}

RobotSettings RobotSettings::task_defaults() const {
  RobotSettings s = *this;
  const bool electro = task == "electro";
  if (!s.voxel_size_m) s.voxel_size_m = electro ? 0.001 : 0.01;
  if (!s.materials) s.materials = electro ? "electro" : "soft-robot";
  if (!s.decoder && engine != "es") s.decoder = electro ? RobotDecoder::kTwoTraits : RobotDecoder::kPresence;
  if (!s.settle_s) s.settle_s = electro ? 0.05 : 0.5;
  const bool es = engine == "es";
  const bool caged = task == "cage-reach" || task == "cage-move";
  if (!s.population) s.population = es ? 50 : 30;
  if (!s.cycles) s.cycles = es || caged ? 20 : 10;
  if (!s.min_fill) s.min_fill = es ? 0.1 : 0.0;
  if (!s.min_muscle) s.min_muscle = 1e-9;  // a muscle voxel
  if (!s.min_muscle_grid) s.min_muscle_grid = es ? 0.05 : 0.0;
  return s;
}

bool is_robot_task(const std::string& name) {
  return name == "locomotion" || name == "cage-reach" || name == "cage-move" || name == "electro";
}

nlohmann::json simulation_record(const RobotSettings& asked) {
  const RobotSettings s = asked.task_defaults();
  nlohmann::json r{{"task", s.task},           {"cycles", *s.cycles},         {"settle_s", *s.settle_s},
                   {"frequency_hz", s.frequency_hz}, {"physics", s.physics}, {"physics_revision", softbody::kPhysicsRevision},
                   {"self_collision", s.self_collision}};
  if (s.task == "electro") {
    r.erase("frequency_hz");  // its muscles contract when their cells fire, for evaluation_s
    r.erase("cycles");
    r.update({{"pacemaker", s.pacemaker},
              {"drive", s.drive},
              {"pacemaker_rate_hz", s.pacemaker_rate_hz},
              {"evaluation_s", s.evaluation_s},
              {"first_stroke", s.first_stroke}});
  }
  if (s.task == "cage-reach" || s.task == "cage-move") r.update({{"cage", s.cage}, {"aperture", s.aperture}});
  return r;
}

locomotion::LocomotionOptions locomotion_options(const RobotSettings& asked) {
  const RobotSettings s = asked.task_defaults();
  locomotion::LocomotionOptions o;
  o.actuation_cycles = *s.cycles;
  o.settle_time_s = s.settle_time();
  o.physics.actuation_frequency_hz = s.frequency_hz;
  o.penalty = s.penalty;
  o.step_tolerance = s.step_tolerance;
  o.rules.min_fill_fraction = *s.min_fill;
  o.rules.min_muscle_fraction = *s.min_muscle;
  o.rules.min_muscle_grid_fraction = *s.min_muscle_grid;
  o.physics.self_collision = s.self_collision;
  o.physics.model = softbody::parse_physics_model(s.physics, "physics");
  std::string error;
  if (!o.IsValid(&error)) throw InputError("robot settings: " + error);
  return o;
}

namespace {

// The decoder of chapter 2 (presence, then the largest of one output per material) or of
// chapter 3 (present / muscle or tissue / muscle type), over the palette's roles.
cppn::DecoderSpec robot_decoder(RobotDecoder kind, const MaterialLibrary& library) {
  cppn::DecoderSpec spec;
  if (kind == RobotDecoder::kTwoTraits) {
    const electro::CellPalette cells = electro::cell_palette(library);
    spec.kind = cppn::DecoderKind::kTwoTraits;
    spec.materials = {cells.insulating_tissue, cells.conductive_tissue, cells.insulating_muscle, cells.conductive_muscle};
  } else if (kind == RobotDecoder::kPresence) {
    spec.kind = cppn::DecoderKind::kPresenceArgmax;
    for (std::size_t m = 1; m <= library.size(); ++m) spec.materials.push_back(static_cast<MaterialIndex>(m));
  } else {
    // tissue, muscle A, muscle B: the first passive material and the first two actuated ones.
    const softbody::MaterialRoles roles = softbody::material_roles(library);
    if (roles.passive.empty() || roles.actuated.size() < 2) {
      throw InputError("--decoder hierarchical needs a library with a passive material and two actuated ones; '" +
                       library.name() + "' has " + std::to_string(roles.passive.size()) + " and " +
                       std::to_string(roles.actuated.size()));
    }
    spec.kind = cppn::DecoderKind::kHierarchical;
    spec.materials = {roles.passive.front(), roles.actuated[0], roles.actuated[1]};
  }
  spec.validate();
  return spec;
}

}  // namespace

electro::ElectroOptions electro_options(const RobotSettings& asked, const GridSize& grid) {
  const RobotSettings s = asked.task_defaults();
  const locomotion::LocomotionOptions walking = locomotion_options(s);
  electro::ElectroOptions e;
  e.physics = walking.physics;
  e.settle_time_s = *s.settle_s;
  e.evaluation_time_s = s.evaluation_s;
  e.rules = walking.rules;
  e.membrane.drive = softbody::parse_drive(s.drive, "drive");
  e.membrane.first_stroke = softbody::parse_first_stroke(s.first_stroke, "first_stroke");
  e.membrane.pacemaker_rate_hz = s.pacemaker_rate_hz;
  e.pacemaker = electro::pacemaker_cell(s.pacemaker, grid, "pacemaker");
  std::string error;
  if (!e.IsValid(&error)) throw InputError(error);
  return e;
}

cage::CageOptions cage_options(const RobotSettings& asked) {
  const RobotSettings s = asked.task_defaults();
  const locomotion::LocomotionOptions walking = locomotion_options(s);
  cage::CageOptions c;
  c.physics = walking.physics;
  c.settle_time_s = walking.settle_time_s;
  c.actuation_cycles = walking.actuation_cycles;
  c.rules = walking.rules;
  c.behaviour = s.task == "cage-reach" ? cage::Behaviour::kReach : cage::Behaviour::kMove;
  const GridSize box = parse_grid_size(s.cage, "cage");
  if (box.nx != box.ny) throw InputError("cage = " + s.cage + ": the footprint must be square (N x N x height)");
  c.geometry.footprint = box.nx;
  c.geometry.height = box.nz;
  c.geometry.aperture_diameter = s.aperture;
  // The seed's placement, scaled: one wall voxel above the hole, the hole centred along the wall
  // (an odd remainder puts the extra voxel on the far side: 2 and 3 of 15).
  c.geometry.aperture_side = std::max(1, (box.nx - s.aperture) / 2);
  c.geometry.aperture_above = std::min(1, box.nz - s.aperture);
  std::string error;
  if (!c.geometry.IsValid(&error)) throw InputError("cage = " + s.cage + ", aperture = " + std::to_string(s.aperture) + ": " + error);
  return c;
}

void keep_saved_run_semantics(RobotSettings& settings, const nlohmann::json& saved) {
  if (!saved.contains("physics")) settings.physics = std::string(softbody::to_string(softbody::PhysicsModel::kClassic));
  settings.physics = softbody::recorded_physics_name(settings.physics, saved.contains("physics_revision"));
  if (!saved.contains("min_muscle_grid")) settings.min_muscle_grid = 0.0;
}

RobotProblem build_problem(const RobotSettings& asked) {
  std::string error;
  if (!asked.IsValid(&error)) throw InputError(error);
  const RobotSettings s = asked.task_defaults();
  RobotProblem p;
  p.grid = parse_grid_size(s.shape, "--shape");
  // Bounded work: at the simulator's 8.4 M voxel-steps/s (docs/performance.md) each step of a
  // 65536-voxel robot takes 8 ms, and a robot's few simulated seconds take 10^4-10^5 steps (the
  // seed's largest robots were 11x11x11).
  if (p.grid.count() > 65536) {
    throw InputError("--shape = " + s.shape + ": " + std::to_string(p.grid.count()) +
                     " voxels, more than the 65536 (e.g. 40x40x40) a robot may have");
  }
  p.library = MaterialLibrary::load(*s.materials);
  p.options = locomotion_options(s);
  if (s.engine == "es") {
    // Chapters 5-6's body network: present, then muscle or tissue (the palette's first of each).
    const softbody::MaterialRoles roles = softbody::material_roles(p.library);
    if (roles.passive.empty() || roles.actuated.empty()) {
      throw InputError("engine = es needs a palette with a passive and an actuated material; '" + p.library.name() +
                       "' has " + std::to_string(roles.passive.size()) + " and " + std::to_string(roles.actuated.size()));
    }
    p.decoder.kind = cppn::DecoderKind::kPresenceBinary;
    p.decoder.materials = {roles.passive.front(), roles.actuated.front()};
    p.decoder.validate();
  } else {
    p.decoder = robot_decoder(*s.decoder, p.library);
  }
  if (s.task == "locomotion") {
    p.locomotion = std::make_shared<locomotion::LocomotionTask>(p.library, p.options);
    p.task = p.locomotion;
    return p;
  }
  if (s.task == "electro") {
    p.electro = std::make_shared<electro::ElectroTask>(p.library, electro_options(s, p.grid), p.grid);
    p.task = p.electro;
    return p;
  }
  p.cage = std::make_shared<cage::CageTask>(p.library, cage_options(s), p.grid);
  p.task = p.cage;
  return p;
}

}  // namespace evovox::runs
