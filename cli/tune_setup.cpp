#include "tune_setup.h"

#include <functional>

#include "clamp_spec.h"
#include "evovox/fem/boundary_conditions.h"
#include "evovox/geometry/voxelize.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"

namespace evovox::cli {
namespace {

using nlohmann::json;

// One entry per saved setting: its JSON key, its command-line option, and how to move it.
struct Field {
  const char* key;
  const char* option;
  std::function<json(const TuneSettings&)> get;
  std::function<void(TuneSettings&, const json&)> set;
};

template <typename T>
Field field(const char* key, const char* option, T TuneSettings::*member) {
  return Field{key, option, [member](const TuneSettings& s) { return json(s.*member); },
               [member](TuneSettings& s, const json& v) { s.*member = v.get<T>(); }};
}

const std::vector<Field>& fields() {
  static const std::vector<Field> all = {
      field("shape", "--shape", &TuneSettings::shape),
      field("layout", "--layout", &TuneSettings::layout),
      field("envelope", "--envelope", &TuneSettings::envelope),
      field("resolution", "--resolution", &TuneSettings::resolution),
      field("envelope_unit", "--envelope-unit", &TuneSettings::envelope_unit),
      field("materials", "--materials", &TuneSettings::materials),
      field("voxel_size_m", "--voxel-size", &TuneSettings::voxel_size_m),
      field("clamp", "--clamp", &TuneSettings::clamp),
      field("modes", "--modes", &TuneSettings::modes),
      field("weights", "--weights", &TuneSettings::weights),
      field("targets", "--targets", &TuneSettings::targets),
      field("profile_seed", "--profile-seed", &TuneSettings::profile_seed),
      field("decoder", "--decoder", &TuneSettings::decoder),
      field("inputs", "--inputs", &TuneSettings::inputs),
      field("generations", "--generations", &TuneSettings::generations),
      field("population", "--population", &TuneSettings::population),
      field("seed", "--seed", &TuneSettings::seed),
      field("runs", "--runs", &TuneSettings::runs),
      field("selection", "--selection", &TuneSettings::selection),
      field("encoding", "--encoding", &TuneSettings::encoding),
      field("threads", "--threads", &TuneSettings::threads),
      field("checkpoint_every", "--checkpoint-every", &TuneSettings::checkpoint_every),
      field("out", "--out", &TuneSettings::out),
  };
  return all;
}

// A TOML settings file (key = value, strings quoted, arrays in brackets) read with CLI11's
// parser, turned into the JSON object the settings table understands; each value takes the
// type of the setting's default.
json read_toml_object(const std::filesystem::path& path) {
  std::vector<CLI::ConfigItem> items;
  try {
    items = CLI::ConfigTOML().from_file(path.string());
  } catch (const CLI::Error& e) {
    throw InputError(path.string() + ": malformed TOML: " + e.what());
  }
  const json defaults = settings_to_json(TuneSettings{});
  json doc = json::object();
  for (const CLI::ConfigItem& item : items) {
    if (item.name == "++" || item.name == "--") continue;  // section markers
    const std::string key = item.fullname();
    if (!defaults.contains(key)) {
      std::string known;
      for (const auto& [k, v] : defaults.items()) known += (known.empty() ? "" : ", ") + k;
      throw InputError(path.string() + ": unknown setting '" + key + "' (known: " + known + ")");
    }
    const json& kind = defaults.at(key);
    try {
      if (kind.is_array()) {
        doc[key] = item.inputs;
      } else if (item.inputs.size() != 1) {
        throw InputError(path.string() + ": setting '" + key + "' takes one value");
      } else if (kind.is_number_integer()) {
        std::size_t used = 0;
        doc[key] = std::stol(item.inputs[0], &used);
        if (used != item.inputs[0].size()) throw std::invalid_argument("trailing characters");
      } else if (kind.is_number()) {
        std::size_t used = 0;
        doc[key] = std::stod(item.inputs[0], &used);
        if (used != item.inputs[0].size()) throw std::invalid_argument("trailing characters");
      } else {
        doc[key] = item.inputs[0];
      }
    } catch (const std::logic_error&) {
      throw InputError(path.string() + ": setting '" + key + "' = '" + item.inputs[0] + "' is not a number");
    }
  }
  return doc;
}

json read_json_object(const std::filesystem::path& path) {
  if (path.extension() == ".toml") return read_toml_object(path);
  json doc;
  try {
    doc = json::parse(read_text_file(path));
  } catch (const json::parse_error& e) {
    throw InputError(path.string() + ": malformed JSON: " + e.what());
  }
  if (!doc.is_object()) throw InputError(path.string() + ": the top level must be a JSON object of settings");
  return doc;
}

void set_field(TuneSettings& settings, const Field& f, const json& value, const std::string& origin) {
  try {
    f.set(settings, value);
  } catch (const json::exception&) {
    throw InputError(origin + ": field '" + f.key + "' has the wrong type (" + std::string(value.type_name()) + ")");
  }
}

const Field& find_field(const std::string& key, const std::string& origin) {
  for (const Field& f : fields()) {
    if (key == f.key) return f;
  }
  std::string known;
  for (const Field& f : fields()) known += (known.empty() ? "" : ", ") + std::string(f.key);
  throw InputError(origin + ": unknown setting '" + key + "' (known: " + known + ")");
}

}  // namespace

void add_problem_options(CLI::App& cmd, TuneSettings& s) {
  cmd.add_option("--shape", s.shape, "Built-in envelope NXxNY or NXxNYxNZ, every voxel filled")->capture_default_str();
  cmd.add_option("--layout", s.layout, "Layout file whose occupied voxels form the envelope")->check(CLI::ExistingFile);
  cmd.add_option("--envelope", s.envelope,
                 "Closed mesh of an existing part (.stl/.off/.obj/.ply), voxelised into the envelope; overrides "
                 "--shape and --layout")
      ->check(CLI::ExistingFile);
  cmd.add_option("--resolution", s.resolution, "Voxels along the --envelope mesh's longest side")
      ->check(CLI::Range(1, 2000))
      ->capture_default_str();
  cmd.add_option("--envelope-unit", s.envelope_unit, "Unit of the --envelope mesh's coordinates")
      ->check(CLI::IsMember({"mm", "m"}))
      ->capture_default_str();
  cmd.add_option("--materials", s.materials, "Material library: built-in name or JSON file")->capture_default_str();
  cmd.add_option("--voxel-size", s.voxel_size_m, "Voxel edge in metres (for --shape)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--clamp", s.clamp,
                 "Clamped region(s): grid faces x-min ... z-max, boxes box:X0,Y0,Z0,X1,Y1,Z1 in metres (in the "
                 "--envelope mesh's frame), or none")
      ->capture_default_str();
  cmd.add_option("--modes", s.modes, "Number of frequencies to match")->check(CLI::Range(1, 100))->capture_default_str();
  cmd.add_option("--weights", s.weights, "Error weighting: linear, quadratic, uniform, first")
      ->check(CLI::IsMember({"linear", "quadratic", "uniform", "first"}))
      ->capture_default_str();
  cmd.add_option("--targets", s.targets, "Target frequencies (Hz): CSV/text or JSON list; default a generated profile")
      ->check(CLI::ExistingFile);
  cmd.add_option("--profile-seed", s.profile_seed, "Seed of the generated target profile (section 7.3.4)")
      ->capture_default_str();
  cmd.add_option("--decoder", s.decoder,
                 "auto, threshold (output > 0: stiffest, else most compliant) or ordered (output binned over all "
                 "materials by stiffness); auto = threshold for two materials, ordered otherwise")
      ->check(CLI::IsMember({"auto", "threshold", "ordered"}))
      ->capture_default_str();
  cmd.add_option("--inputs", s.inputs,
                 "CPPN inputs (x y z d r_xy theta_xy r_yz theta_yz r_xz theta_xz bias); default all of chapter 7's")
      ->capture_default_str();
}

json settings_to_json(const TuneSettings& settings) {
  json doc = json::object();
  for (const Field& f : fields()) doc[f.key] = f.get(settings);
  return doc;
}

TuneSettings settings_from_json_file(const std::filesystem::path& path, TuneSettings base) {
  const json doc = read_json_object(path);
  for (const auto& [key, value] : doc.items()) set_field(base, find_field(key, path.string()), value, path.string());
  return base;
}

void apply_config_file(TuneSettings& settings, const CLI::App& command) {
  if (settings.config_file.empty()) return;
  const json doc = read_json_object(settings.config_file);
  for (const auto& [key, value] : doc.items()) {
    const Field& f = find_field(key, settings.config_file);
    if (command.count(f.option) == 0) set_field(settings, f, value, settings.config_file);
  }
}

void validate(const TuneSettings& s) {
  auto range = [](bool ok, const std::string& what) {
    if (!ok) throw InputError(what);
  };
  range(s.modes >= 1 && s.modes <= 100, "modes = " + std::to_string(s.modes) + " is outside the allowed range 1..100");
  range(s.generations >= 1, "generations = " + std::to_string(s.generations) + " must be >= 1");
  range(s.population >= 2, "population = " + std::to_string(s.population) + " must be >= 2");
  range(s.runs >= 1, "runs must be >= 1");
  range(s.threads >= 0, "threads must be >= 0");
  range(s.checkpoint_every >= 1, "checkpoint_every must be >= 1");
  range(s.voxel_size_m > 0, "voxel_size_m must be > 0");
  range(s.resolution >= 1 && s.resolution <= 2000,
        "resolution = " + std::to_string(s.resolution) + " is outside the allowed range 1..2000");
  range(s.envelope_unit == "mm" || s.envelope_unit == "m", "envelope_unit = '" + s.envelope_unit + "' (allowed: mm, m)");
  range(s.selection == "fitness" || s.selection == "random", "selection = '" + s.selection + "' (allowed: fitness, random)");
  range(s.encoding == "cppn" || s.encoding == "direct", "encoding = '" + s.encoding + "' (allowed: cppn, direct)");
  range(s.decoder == "auto" || s.decoder == "threshold" || s.decoder == "ordered",
        "decoder = '" + s.decoder + "' (allowed: auto, threshold, ordered)");
  resonance::parse_weighting(s.weights, "weights");
}

TuneProblem build_problem(const TuneSettings& s) {
  resonance::ResonanceSetup setup;
  setup.library = MaterialLibrary::load(s.materials);
  std::array<double, 3> origin_m{};
  if (!s.envelope.empty()) {
    geometry::VoxelizeOptions voxelize;
    voxelize.resolution = s.resolution;
    const geometry::VoxelizeResult part =
        geometry::voxelize_file(s.envelope, s.envelope_unit == "m" ? 1.0 : 1e-3, voxelize);
    setup.envelope = part.layout;
    origin_m = part.origin_m;
  } else if (!s.layout.empty()) {
    setup.envelope = VoxelLayout::load_file(s.layout);
  } else {
    setup.envelope = VoxelLayout(parse_grid_size(s.shape, "--shape"), s.voxel_size_m, MaterialIndex{1});
  }
  if (setup.envelope.occupied_count() == 0) {
    throw InputError((!s.envelope.empty() ? s.envelope : s.layout.empty() ? std::string("--shape") : s.layout) +
                     ": the envelope has no occupied voxel");
  }
  setup.conditions = parse_clamps(s.clamp, origin_m, "--clamp");
  setup.modal.mode_count = s.modes;
  setup.modal.skip_rigid_body_modes = !clamps_anything(setup.conditions);
  setup.weighting = resonance::parse_weighting(s.weights, "--weights");

  TuneProblem problem;
  problem.envelope_origin_m = origin_m;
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

  const auto order = setup.library.indices_by_stiffness();
  const std::string decoder = s.decoder == "auto" ? (order.size() == 2 ? "threshold" : "ordered") : s.decoder;
  if (decoder == "threshold") {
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
  problem.neat.selection = s.selection == "random" ? engines::SelectionMode::kRandom : engines::SelectionMode::kFitness;
  problem.direct.population_size = s.population;
  problem.direct.selection = problem.neat.selection;
  problem.task = std::make_shared<resonance::ResonanceTask>(std::move(setup));
  return problem;
}

}  // namespace evovox::cli
