#include "evovox/runs/tune_settings.h"

#include <cmath>
#include <thread>

#include "evovox/core/evolution.h"
#include "evovox/fem/boundary_conditions.h"
#include "evovox/fem/memory_estimate.h"
#include "evovox/geometry/voxelize.h"
#include "evovox/materials/grading.h"
#include "evovox/materials/input_error.h"
#include "evovox/runs/clamp_spec.h"
#include "evovox/runs/neat_selection.h"

namespace evovox::runs {

const SettingsTable<TuneSettings>& tune_settings_table() {
  using S = TuneSettings;
  static const SettingsTable<TuneSettings> table({
      setting("task", "", &S::task),
      setting("shape", "--shape", &S::shape),
      setting("layout", "--layout", &S::layout),
      setting("envelope", "--envelope", &S::envelope),
      setting("resolution", "--resolution", &S::resolution),
      setting("envelope_unit", "--envelope-unit", &S::envelope_unit),
      setting("materials", "--materials", &S::materials),
      setting("voxel_size_m", "--voxel-size", &S::voxel_size_m),
      setting("clamp", "--clamp", &S::clamp),
      setting("modes", "--modes", &S::modes),
      setting("weights", "--weights", &S::weights),
      setting("targets", "--targets", &S::targets),
      setting("profile_seed", "--profile-seed", &S::profile_seed),
      setting("decoder", "--decoder", &S::decoder),
      setting("inputs", "--inputs", &S::inputs),
      setting("generations", "--generations", &S::generations),
      setting("population", "--population", &S::population),
      setting("seed", "--seed", &S::seed),
      setting("runs", "--runs", &S::runs),
      setting("selection", "--selection", &S::selection),
      setting("survival_fraction", "--survival-fraction", &S::survival_fraction),
      setting("encoding", "--encoding", &S::encoding),
      setting("threads", "--threads", &S::threads),
      setting("max_memory_gib", "--max-memory", &S::max_memory_gib),
      setting("checkpoint_every", "--checkpoint-every", &S::checkpoint_every),
      setting("avoid", "--avoid", &S::avoid),
      setting("band_modes", "--band-modes", &S::band_modes),
      optional_setting("max_stiff_fraction", "--max-stiff-fraction", &S::max_stiff_fraction),
      optional_setting("max_mass_kg", "--max-mass", &S::max_mass_kg),
      setting("match", "--match", &S::match),
      setting("match_reference", "--match-reference", &S::match_reference),
      setting("method", "--method", &S::method),
      setting("optimizer", "--optimizer", &S::optimizer),
      setting("starts", "--starts", &S::starts),
      setting("budget", "--budget", &S::budget),
      setting("filter_radius", "--filter-radius", &S::filter_radius),
      setting("penalty", "--penalty", &S::penalty),
      setting("polish", "--polish", &S::polish),
      setting("polish_share", "--polish-share", &S::polish_share),
      setting("hybrid_share", "--hybrid-share", &S::hybrid_share),
      setting("out", "--out", &S::out),
  });
  return table;
}

bool TuneSettings::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (task != "resonance") return fail("task = '" + task + "' (a tuning run is a resonance task)");
  if (modes < 1 || modes > 100) return fail("modes = " + std::to_string(modes) + " is outside the allowed range 1..100");
  if (!core::run_size_is_valid(generations, population, error)) return false;
  if (runs < 1 || runs > 10000) return fail("runs = " + std::to_string(runs) + " is outside the allowed range 1..10000");
  if (threads < 0 || threads > 1024) return fail("threads = " + std::to_string(threads) + " is outside the allowed range 0..1024");
  if (!(max_memory_gib >= 0.0 && std::isfinite(max_memory_gib))) return fail("max_memory_gib must be >= 0 GiB (0: the machine's)");
  if (checkpoint_every < 1) return fail("checkpoint_every must be >= 1");
  if (!(voxel_size_m > 0)) return fail("voxel_size_m must be > 0");
  if (resolution < 1 || resolution > 2000) {
    return fail("resolution = " + std::to_string(resolution) + " is outside the allowed range 1..2000");
  }
  if (inputs.empty()) return fail("inputs: the CPPN needs at least one input");
  if (band_modes < 0 || band_modes > 200) return fail("band_modes = " + std::to_string(band_modes) + " is outside 0..200");
  if (max_stiff_fraction && !(*max_stiff_fraction >= 0.0 && *max_stiff_fraction <= 1.0)) {
    return fail("max_stiff_fraction = " + std::to_string(*max_stiff_fraction) + " is outside the allowed range [0, 1]");
  }
  if (max_mass_kg && !(*max_mass_kg > 0.0 && std::isfinite(*max_mass_kg))) {
    return fail("max_mass_kg = " + std::to_string(*max_mass_kg) + " must be a positive mass in kg");
  }
  if (!(hybrid_share > 0.0 && hybrid_share < 1.0)) {
    return fail("hybrid_share = " + std::to_string(hybrid_share) + " is outside the allowed range (0, 1)");
  }
  if (method == TuneMethod::kLeastSquares && (max_stiff_fraction || max_mass_kg)) {
    return fail("method = lsq takes no max_stiff_fraction or max_mass_kg (Ceres bounds only); use gradient");
  }
  if (method == TuneMethod::kHybrid && encoding == engines::Encoding::kDirect) {
    return fail("encoding = direct with method = hybrid: a hybrid run's first part is CPPN-NEAT (encoding = cppn), "
                "whose best layout starts the gradient method");
  }
  if (selection == engines::SelectionMode::kPareto && encoding == engines::Encoding::kDirect) {
    return fail("selection = pareto needs encoding = cppn (multi-objective NEAT)");
  }
  if (!survival_fraction_is_valid(survival_fraction, encoding, selection, error)) return false;
  if (method == TuneMethod::kEvolution) return true;  // the gradient settings are not used
  const gradient::GradientOptions gradient = gradient_options();
  if (!gradient.IsValid(error)) return false;
  if (method == TuneMethod::kHybrid) {
    // CPPN-NEAT stops after the generation that reaches its share, so it may take up to one
    // population more; the gradient method gets what is left, and that must hold its starts.
    const long neat_at_most = static_cast<long>(hybrid_share * static_cast<double>(budget)) + population - 1;
    const long left = budget - neat_at_most;
    if (left < gradient.minimum_budget()) {
      return fail("budget = " + std::to_string(budget) + " modal solves with hybrid_share = " + nlohmann::json(hybrid_share).dump() +
                  " leaves the gradient method as few as " + std::to_string(left) + " after CPPN-NEAT's share (and up to one " +
                  "generation of " + std::to_string(population) + " more), below the " +
                  std::to_string(gradient.minimum_budget()) + " that its " + std::to_string(starts) +
                  " start(s) need; raise the budget, or lower hybrid_share or the starts");
    }
  }
  return true;
}

gradient::GradientOptions TuneSettings::gradient_options() const {
  gradient::GradientOptions o;
  o.algorithm = method == TuneMethod::kLeastSquares ? gradient::Algorithm::kLeastSquares : optimizer;
  o.starts = starts;
  o.seed = static_cast<std::uint64_t>(seed);
  o.budget = budget;
  o.filter_radius = filter_radius;
  o.penalty = penalty;
  o.polish = polish;
  o.polish_share = polish_share;
  return o;
}

TuneProblem build_problem(const TuneSettings& s) {
  std::string error;
  if (!s.IsValid(&error)) throw InputError(error);
  resonance::ResonanceSetup setup;
  std::array<double, 3> origin_m{};
  if (!s.envelope.empty()) {
    geometry::VoxelizeOptions voxelize;
    voxelize.resolution = s.resolution;
    const geometry::VoxelizeResult part =
        geometry::voxelize_file(s.envelope, s.envelope_unit == LengthUnit::kMetre ? 1.0 : 1e-3, voxelize);
    setup.envelope = part.layout;
    origin_m = part.origin_m;
  } else if (!s.layout.empty()) {
    setup.envelope = VoxelLayout::load_file(s.layout);
  } else {
    setup.envelope = VoxelLayout(parse_grid_size(s.shape, "--shape"), s.voxel_size_m, MaterialIndex{1});
  }
  // A layout file's own library unless --materials names one.
  setup.library = library_for(setup.envelope, s.materials.empty() ? "paper-two" : s.materials, !s.materials.empty());
  const std::string materials_setting =
      !s.materials.empty() ? s.materials : setup.library.is_builtin() ? setup.library.name() : std::string();
  if (setup.envelope.occupied_count() == 0) {
    throw InputError((!s.envelope.empty() ? s.envelope : s.layout.empty() ? std::string("--shape") : s.layout) +
                     ": the envelope has no occupied voxel");
  }
  setup.conditions = parse_clamps(s.clamp, origin_m, "--clamp");
  setup.modal.mode_count = s.modes;
  setup.modal.skip_rigid_body_modes = !clamps_anything(setup.conditions);
  {
    // Each evaluation thread holds a model: they share the memory.
    const int threads = s.threads > 0 ? s.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    const std::size_t limit =
        s.max_memory_gib > 0.0 ? static_cast<std::size_t>(s.max_memory_gib * 1073741824.0) : fem::physical_memory_bytes();
    const std::size_t elements = fem::modal_model_elements(setup.envelope, setup.mesh.refinement);
    const std::size_t per_model = fem::estimated_modal_model_bytes(elements, setup.envelope.is_2d() ? 2 : 3);
    fem::check_memory(per_model * static_cast<std::size_t>(threads), limit,
                      std::to_string(threads) + " thread(s), each with the modal model of " +
                          std::to_string(setup.envelope.occupied_count()) + " voxels,");
    setup.modal.max_memory_bytes = limit / static_cast<std::size_t>(threads);
  }
  setup.weighting = s.weights;
  for (const std::string& band : s.avoid) setup.bands.push_back(resonance::parse_band(band, "--avoid"));
  setup.band_modes = s.band_modes;
  setup.max_stiff_fraction = s.max_stiff_fraction;
  setup.max_mass_kg = s.max_mass_kg;
  setup.matching = s.match;
  if (!s.match_reference.empty()) {
    if (s.match != resonance::ModeMatching::kShape) throw InputError("--match-reference needs --match shape");
    const VoxelLayout reference = VoxelLayout::load_file(s.match_reference);
    refuse_graded_layout(s.match_reference, reference, setup.library.size(),
                         "--match-reference solves the reference with one material per voxel");
    if (!(reference.size() == setup.envelope.size())) {
      throw InputError(s.match_reference + ": the reference layout's grid is not the envelope's");
    }
    for (std::size_t g = 0; g < reference.materials().size(); ++g) {
      if ((reference.materials()[g] == kEmptyVoxel) != (setup.envelope.materials()[g] == kEmptyVoxel) ||
          reference.materials()[g] > setup.library.size()) {
        throw InputError(s.match_reference + ": voxel " + std::to_string(g) +
                         " does not fit the envelope and library (occupied exactly where the envelope is, materials 1.." +
                         std::to_string(setup.library.size()) + ")");
      }
    }
    fem::ModalOptions shapes;
    shapes.mode_count = s.modes;
    shapes.skip_rigid_body_modes = setup.modal.skip_rigid_body_modes;
    fem::ModalModel model(setup.envelope, setup.library, setup.mesh, setup.conditions, shapes);
    const fem::ModalResult modes = model.solve(reference);
    if (!modes.ok()) throw std::runtime_error(s.match_reference + ": modes of the reference layout: " + modes.message);
    setup.reference_shapes = modes.mode_shapes;
  }

  TuneProblem problem;
  problem.envelope_origin_m = origin_m;
  problem.materials_setting = materials_setting;
  // Bounds use a placeholder target list; the real targets follow.
  setup.targets_hz.assign(static_cast<std::size_t>(s.modes), 1.0);
  problem.bounds = resonance::frequency_bounds(setup);
  if (!s.targets.empty()) {
    setup.targets_hz = resonance::load_targets(s.targets);
    resonance::validate_targets(setup.targets_hz, s.modes, s.targets);
    setup.targets_hz.resize(static_cast<std::size_t>(s.modes));
  } else {
    setup.targets_hz = resonance::generate_profile(problem.bounds, static_cast<std::uint64_t>(s.profile_seed));
  }
  problem.warnings = resonance::reachability_warnings(setup.targets_hz, problem.bounds);
  problem.band_warnings = resonance::band_warnings(setup.targets_hz, setup.bands);

  const auto order = setup.library.indices_by_stiffness();
  const ResonanceDecoder decoder =
      s.decoder == ResonanceDecoder::kAuto ? (order.size() == 2 ? ResonanceDecoder::kThreshold : ResonanceDecoder::kOrdered)
                                           : s.decoder;
  if (decoder == ResonanceDecoder::kThreshold) {
    if (order.size() < 2) throw InputError("--decoder threshold needs a library of at least two materials");
    problem.decoder.kind = cppn::DecoderKind::kStiffOrSoft;
    problem.decoder.materials = {static_cast<MaterialIndex>(order.front()), static_cast<MaterialIndex>(order.back())};
  } else {
    problem.decoder.kind = cppn::DecoderKind::kOrderedMaterials;
    for (std::size_t m : order) problem.decoder.materials.push_back(static_cast<MaterialIndex>(m));
  }
  problem.decoder.envelope = setup.envelope;
  if (s.inputs.empty()) throw InputError("inputs: the CPPN needs at least one input");
  for (const std::string& name : s.inputs) problem.inputs.push_back(cppn::parse_input(name, "--inputs"));
  problem.neat.population_size = s.population;
  problem.neat.selection = s.selection;
  problem.neat.survival_fraction = s.survival_fraction;
  problem.direct.population_size = s.population;
  problem.direct.selection = problem.neat.selection;
  problem.gradient = s.gradient_options();
  problem.task = std::make_shared<resonance::ResonanceTask>(std::move(setup));
  return problem;
}

}  // namespace evovox::runs
