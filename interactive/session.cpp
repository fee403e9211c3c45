#include "evovox/interactive/session.h"

#include <cmath>
#include <set>

#include "evovox/core/parallel_for.h"
#include "evovox/cppn/decoder.h"
#include "evovox/cppn/genome_io.h"
#include "evovox/cppn/inputs.h"
#include "evovox/cppn/network.h"
#include "evovox/engines/cppn_evolution.h"
#include "evovox/interactive/preference_evaluator.h"
#include "evovox/materials/json_input.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/material.h"
#include "evovox/materials/material_library.h"

namespace evovox::interactive {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string library_of(const std::string& kind) {
  return kind == "robots" ? "soft-robot" : kind == "beams" ? "paper-two" : "shapes";
}

// Present where output 0 > 0, then the material of the largest of the other outputs: for shapes
// red, yellow or blue (the built-in "shapes" library, printable in colour); for robots chapter 2's
// four soft-robot materials (two muscles, soft and stiff tissue), as `evovox robot` decodes them.
// Beams fill the whole grid and take the stiff material where the output is > 0, as `evovox tune`
// decodes two materials.
cppn::DecoderSpec decoder_for(const SessionOptions& o) {
  if (o.kind == "robots") return {cppn::DecoderKind::kPresenceArgmax, {1, 2, 3, 4}, std::nullopt};
  if (o.kind == "beams") {
    VoxelLayout envelope(o.grid, o.voxel_size_m);
    for (MaterialIndex& m : envelope.materials()) m = 1;
    return {cppn::DecoderKind::kStiffOrSoft, {1, 2}, envelope};  // paper-two: 1 soft, 2 stiff
  }
  return {cppn::DecoderKind::kPresenceArgmax, {1, 2, 3}, std::nullopt};
}
// Chapter 7's inputs for beams (those of `evovox tune`), chapter 2's otherwise.
std::vector<cppn::CppnInput> inputs_for(const std::string& kind) {
  return kind == "beams" ? cppn::chapter7_inputs() : cppn::chapter2_inputs();
}

json options_json(const SessionOptions& o) {
  return {{"kind", o.kind},
          {"designs", o.designs},
          {"grid", {o.grid.nx, o.grid.ny, o.grid.nz}},
          {"voxel_size_m", o.voxel_size_m},
          {"seed", o.seed},
          {"goal", o.goal},
          {"dwell_limit_s", o.dwell_limit_s}};
}

SessionOptions options_from(const json& j) {
  SessionOptions o;
  o.kind = j.value("kind", std::string("shapes"));
  o.designs = j.at("designs").get<int>();
  const auto g = j.at("grid").get<std::vector<int>>();
  if (g.size() != 3) throw InputError("grid must have three sides");
  o.grid = {g[0], g[1], g[2]};
  o.voxel_size_m = j.at("voxel_size_m").get<double>();
  o.seed = j.at("seed").get<std::uint64_t>();
  o.goal = j.at("goal").get<std::string>();
  o.dwell_limit_s = j.at("dwell_limit_s").get<double>();
  return o;
}

engines::NeatOptions neat_options(const SessionOptions& o) {
  engines::NeatOptions neat;
  neat.population_size = o.designs;
  return neat;
}

}  // namespace

bool SessionOptions::IsValid(std::string* error) const {
  const auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (kind != "shapes" && kind != "robots" && kind != "beams") {
    return fail("kind = '" + kind + "' (allowed: shapes, robots, beams)");
  }
  if (designs < 2 || designs > 100) return fail("designs = " + std::to_string(designs) + " is outside 2..100");
  const std::string given = "grid " + std::to_string(grid.nx) + "x" + std::to_string(grid.ny) + "x" + std::to_string(grid.nz);
  if (kind == "beams") {
    if (grid.nx < 2 || grid.nx > 64 || grid.ny < 2 || grid.ny > 64 || grid.nz < 1 || grid.nz > 32) {
      return fail(given + ": a beam's grid must have x and y in 2..64 and z in 1..32 (1: a 2-D beam)");
    }
  } else {
    for (int side : {grid.nx, grid.ny, grid.nz}) {
      if (side < 2 || side > 32) return fail(given + ": every side of the grid must lie in 2..32");
    }
  }
  if (!(voxel_size_m > 0.0 && voxel_size_m <= 1.0)) return fail("voxel_size_m must lie in (0, 1] m");
  if (!(dwell_limit_s > 0.0 && dwell_limit_s <= 60.0)) return fail("dwell_limit_s must lie in (0, 60] s");
  return true;
}

Session::Session(fs::path dir, SessionOptions options) : dir_(std::move(dir)), options_(std::move(options)) {
  const fs::path file = dir_ / "session.json";
  if (fs::exists(file)) {
    const std::string origin = file.string();
    try {
      const json doc = json::parse(read_text_file(file));
      if (!doc.is_object() || doc.value("format", std::string()) != "evovox-session") {
        throw InputError(origin + ": not an evovox session (field 'format')");
      }
      options_ = options_from(doc.at("options"));
      run_ = doc.at("run").get<int>();
      auto parents = doc.at("parents").get<std::vector<std::vector<std::string>>>();
      history_ = doc.at("history");
      saved_ = doc.at("saved");
      std::string why;
      if (!options_.IsValid(&why)) throw InputError(origin + ": field 'options': " + why);
      if (run_ < 0 || !history_.is_array() || !saved_.is_array()) throw InputError(origin + ": fields 'run', 'history', 'saved'");
      start_run();
      evolution_->restore(doc.at("engine"), origin + ": field 'engine'");
      if (parents.size() != static_cast<std::size_t>(options_.designs)) {
        throw InputError(origin + ": field 'parents' must hold one list per design");
      }
      parents_ = std::move(parents);
    } catch (const json::exception& e) {
      throw InputError(origin + ": damaged session: " + describe_json_error(e));
    }
    return;
  }
  std::string why;
  if (!options_.IsValid(&why)) throw InputError("session: " + why);
  create_output_directory(dir_);
  start_run();
  persist();
}

Session::~Session() = default;

std::optional<SessionOptions> Session::recorded_options(const fs::path& dir) {
  const fs::path file = dir / "session.json";
  if (!fs::exists(file)) return std::nullopt;
  try {
    const json doc = json::parse(read_text_file(file));
    if (!doc.is_object() || doc.value("format", std::string()) != "evovox-session") {
      throw InputError(file.string() + ": not an evovox session (field 'format')");
    }
    return options_from(doc.at("options"));
  } catch (const json::exception& e) {
    throw InputError(file.string() + ": damaged session: " + describe_json_error(e));
  }
}

void Session::start_run() {
  evaluator_ = std::make_unique<PreferenceEvaluator>();
  evolution_ = std::make_unique<engines::CppnEvolution>(neat_options(options_), inputs_for(options_.kind), decoder_for(options_),
                                                        options_.grid, options_.voxel_size_m, *evaluator_,
                                                        options_.seed + static_cast<std::uint64_t>(run_));
  parents_.assign(static_cast<std::size_t>(options_.designs), {});
}

int Session::iteration() const { return evolution_->generation(); }

std::string Session::design_id(int iteration, std::size_t index) const {
  return std::to_string(run_) + "-" + std::to_string(iteration) + "-" + std::to_string(index);
}

std::vector<VoxelLayout> Session::layouts() const {
  std::vector<VoxelLayout> out;
  for (const engines::Individual& individual : evolution_->engine().population()) {
    VoxelLayout layout = evolution_->decode(individual.genome);
    layout.set_library(std::make_shared<const MaterialLibrary>(MaterialLibrary::builtin(library_of(options_.kind))));
    out.push_back(std::move(layout));
  }
  return out;
}

json Session::state() const {
  const Eigen::ArrayXXd inputs = cppn::input_table(options_.grid, inputs_for(options_.kind));
  const MaterialLibrary library = MaterialLibrary::builtin(library_of(options_.kind));
  const cppn::DecoderSpec decoder = decoder_for(options_);
  const bool beam = options_.kind == "beams";
  json colours = json::array();
  for (std::size_t m = 1; m <= library.size(); ++m) colours.push_back(format_rgb(library.at(static_cast<MaterialIndex>(m)).color));
  json designs = json::array();
  const auto& population = evolution_->engine().population();
  for (std::size_t k = 0; k < population.size(); ++k) {
    const Eigen::ArrayXXd outputs = cppn::CompiledNetwork(population[k].genome).evaluate(inputs);
    const VoxelLayout layout = cppn::decode(decoder, outputs, options_.grid, options_.voxel_size_m);
    json presence = json::array();
    std::string materials(layout.materials().size(), '0');
    std::string tints(layout.materials().size(), '1');
    for (Eigen::Index v = 0; v < outputs.rows(); ++v) {
      // 3 digits are plenty for a surface; a beam fills its grid.
      presence.push_back(beam ? 1.0 : std::round(outputs(v, 0) * 1000.0) / 1000.0);
      materials[static_cast<std::size_t>(v)] = static_cast<char>('0' + layout.materials()[static_cast<std::size_t>(v)]);
      if (beam) {
        tints[static_cast<std::size_t>(v)] = materials[static_cast<std::size_t>(v)];
        continue;
      }
      // The colour a voxel would have if present, so a smoothed surface between a present and an
      // absent voxel keeps the present one's colour.
      Eigen::Index best = 1;
      for (Eigen::Index c = 2; c < outputs.cols(); ++c) best = outputs(v, c) > outputs(v, best) ? c : best;
      tints[static_cast<std::size_t>(v)] = static_cast<char>('0' + best);
    }
    designs.push_back({{"id", design_id(iteration(), k)}, {"parents", parents_[k]}, {"presence", presence}, {"materials", materials},
                       {"tints", tints}, {"voxels", layout.occupied_count()}});
  }
  if (describer_) {
    const std::string key = std::to_string(run_) + "-" + std::to_string(iteration());
    if (looks_of_ != key) {
      // Simulating 15 robots is the slow part of an iteration: on every core.
      const std::vector<VoxelLayout> shown = layouts();
      looks_.assign(shown.size(), json());
      core::parallel_for(shown.size(), 0, [&](std::size_t k) {
        try {
          looks_[k] = describer_(shown[k]);
        } catch (const std::exception& e) {  // a design that cannot be shown is still a design
          looks_[k] = {{"status", std::string("not shown: ") + e.what()}};
        }
      });
      looks_of_ = key;
    }
    for (std::size_t k = 0; k < looks_.size(); ++k) designs[k]["look"] = looks_[k];
  }
  return {{"kind", options_.kind},
          {"run", run_},
          {"iteration", iteration()},
          {"goal", options_.goal},
          {"dwell_limit_s", options_.dwell_limit_s},
          {"grid", {options_.grid.nx, options_.grid.ny, options_.grid.nz}},
          {"colours", colours},
          {"designs", designs},
          {"saved", saved_}};
}

void Session::check_iteration(int iteration) const {
  if (iteration != this->iteration()) {
    throw InputError("iteration " + std::to_string(iteration) + " is not the one on screen (" +
                     std::to_string(this->iteration()) + "): reload the page");
  }
}

void Session::submit(int iteration, const std::vector<double>& fitness, const std::string& signal) {
  check_iteration(iteration);
  if (fitness.size() != static_cast<std::size_t>(options_.designs)) {
    throw InputError("'fitness' must hold " + std::to_string(options_.designs) + " values, one per design, not " +
                     std::to_string(fitness.size()));
  }
  if (signal != "dwell" && signal != "clicks" && signal != "gaze") {
    throw InputError("'signal' = '" + signal + "' (allowed: dwell, clicks, gaze)");
  }
  evaluator_->set_preferences(fitness);  // refuses negative or non-finite values
  // Every design shown is kept with its genome and fitness before the engine replaces them.
  json shown = shown_designs();
  for (std::size_t k = 0; k < shown.size(); ++k) shown[k]["fitness"] = fitness[k];
  evolution_->step();
  history_.push_back({{"run", run_}, {"iteration", iteration}, {"signal", signal}, {"designs", shown}});
  const auto& after = evolution_->engine().population();
  for (std::size_t k = 0; k < after.size(); ++k) {
    parents_[k].clear();
    for (int p : after[k].parents) parents_[k].push_back(design_id(iteration, static_cast<std::size_t>(p)));
  }
  persist();
}

std::string Session::save_set(int iteration, const std::string& png) {
  check_iteration(iteration);
  const fs::path saved = dir_ / "saved";
  create_output_directory(saved);
  const std::string name = "run-" + std::to_string(run_) + "-iteration-" + std::to_string(iteration);
  json designs = shown_designs();
  const std::vector<VoxelLayout> shown = layouts();
  for (std::size_t k = 0; k < shown.size(); ++k) designs[k]["layout"] = json::parse(shown[k].to_json_text());
  write_file_atomically(saved / (name + ".json"),
                        json{{"run", run_}, {"iteration", iteration}, {"goal", options_.goal}, {"designs", designs}}.dump(1));
  if (!png.empty()) write_file_atomically(saved / (name + ".png"), png);
  saved_.push_back({{"name", name}, {"run", run_}, {"iteration", iteration}, {"picture", !png.empty()}});
  persist();
  return name + ".json";
}

json Session::shown_designs() const {
  json shown = json::array();
  const auto& population = evolution_->engine().population();
  for (std::size_t k = 0; k < population.size(); ++k) {
    shown.push_back({{"id", design_id(iteration(), k)}, {"parents", parents_[k]}, {"genome", cppn::to_json(population[k].genome)}});
  }
  return shown;
}

std::string Session::quit(int iteration, const std::string& png) {
  const std::string name = save_set(iteration, png);
  // The last set joins the history too (without fitness: nobody chose among it).
  history_.push_back({{"run", run_}, {"iteration", iteration}, {"ended", true}, {"designs", shown_designs()}});
  ++run_;
  start_run();
  persist();
  return name;
}

void Session::persist() const {
  const json doc = {{"format", "evovox-session"}, {"version", 1},          {"options", options_json(options_)},
                    {"run", run_},               {"parents", parents_},   {"engine", evolution_->checkpoint()},
                    {"history", history_},        {"saved", saved_}};
  write_file_atomically(dir_ / "session.json", doc.dump());
}

}  // namespace evovox::interactive

namespace evovox::interactive {

std::map<std::string, json> Session::all_designs() const {
  std::map<std::string, json> out;
  for (const json& entry : history_) {
    if (!entry.contains("designs")) continue;
    for (const json& d : entry["designs"]) {
      json copy = d;
      copy["run"] = entry["run"];
      copy["iteration"] = entry["iteration"];
      out[d["id"].get<std::string>()] = std::move(copy);
    }
  }
  const auto& population = evolution_->engine().population();
  for (std::size_t k = 0; k < population.size(); ++k) {
    out[design_id(iteration(), k)] = {{"id", design_id(iteration(), k)}, {"parents", parents_[k]},
                                      {"genome", cppn::to_json(population[k].genome)}, {"run", run_},
                                      {"iteration", iteration()}};
  }
  return out;
}

json Session::design(const std::string& id) const {
  const auto designs = all_designs();
  const auto it = designs.find(id);
  if (it == designs.end()) throw InputError("no design '" + id + "' in this session");
  json d = it->second;
  d["layout"] = json::parse(design_layout(id).to_json_text());
  return d;
}

VoxelLayout Session::design_layout(const std::string& id) const {
  const auto designs = all_designs();
  const auto it = designs.find(id);
  if (it == designs.end()) throw InputError("no design '" + id + "' in this session");
  const cppn::Genome genome = cppn::genome_from_json(it->second["genome"], "session design " + id);
  VoxelLayout layout = evolution_->decode(genome);
  layout.set_library(std::make_shared<const MaterialLibrary>(MaterialLibrary::builtin(library_of(options_.kind))));
  return layout;
}

json Session::lineage(const std::string& id) const {
  const auto designs = all_designs();
  if (!designs.count(id)) throw InputError("no design '" + id + "' in this session");
  json out = json::array();
  std::vector<std::string> queue{id};
  std::set<std::string> seen{id};
  for (std::size_t at = 0; at < queue.size() && out.size() < 1000; ++at) {
    const auto it = designs.find(queue[at]);
    if (it == designs.end()) continue;
    const json& d = it->second;
    if (at > 0) out.push_back({{"id", d["id"]}, {"parents", d["parents"]}, {"fitness", d.value("fitness", json())}});
    for (const json& p : d["parents"]) {
      if (seen.insert(p.get<std::string>()).second) queue.push_back(p.get<std::string>());
    }
  }
  return out;
}

void Session::branch(const std::string& id) {
  const auto designs = all_designs();
  const auto it = designs.find(id);
  if (it == designs.end()) throw InputError("no design '" + id + "' in this session to branch from");
  const cppn::Genome genome = cppn::genome_from_json(it->second["genome"], "session design " + id);
  history_.push_back(
      {{"run", run_}, {"iteration", iteration()}, {"ended", true}, {"branched_from", id}, {"designs", shown_designs()}});
  ++run_;
  start_run();
  evolution_->seed_population(genome);
  parents_.assign(static_cast<std::size_t>(options_.designs), {id});
  persist();
}

}  // namespace evovox::interactive
