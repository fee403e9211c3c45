#pragma once
// Settings of a tuning run, their JSON form (config files, the run directory's config.json)
// and the problem they describe.

#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "evovox/cppn/decoder.h"
#include "evovox/cppn/inputs.h"
#include "evovox/engines/direct_evolution.h"
#include "evovox/engines/neat.h"
#include "evovox/resonance/resonance_task.h"

namespace evovox::cli {

struct TuneSettings {
  // The problem.
  std::string shape = "40x10";
  std::string layout;  // envelope file; overrides shape
  std::string envelope;             // a closed mesh (.stl/.off/.obj/.ply) voxelised into the envelope
  int resolution = 40;              // voxels along the envelope mesh's longest side
  std::string envelope_unit = "mm"; // unit of the mesh file's coordinates: mm or m
  std::string materials = "paper-two";
  double voxel_size_m = 1e-3;
  std::vector<std::string> clamp{"x-min"};
  int modes = 10;
  std::string weights = "linear";
  std::string targets;  // file; empty = generated profile
  long profile_seed = 1;
  std::string decoder = "auto";  // auto, threshold, ordered
  std::vector<std::string> inputs{"x", "y", "z", "d", "r_xy", "theta_xy", "r_yz", "theta_yz", "r_xz", "theta_xz", "bias"};
  // The evolution.
  int generations = 1000;
  int population = 30;
  long seed = 1;
  int runs = 1;
  std::string selection = "fitness";
  std::string encoding = "cppn";
  int threads = 0;
  int checkpoint_every = 25;
  std::string out = "evovox-run";
  // How to run it (not saved).
  std::string config_file;
  std::string resume_dir;
  bool quiet = false;
};

// Options shared by `tune` and `profile`.
void add_problem_options(CLI::App& command, TuneSettings& settings);

nlohmann::json settings_to_json(const TuneSettings& settings);
// Fills `base` from a JSON object; unknown keys and wrong types are InputErrors naming the file.
TuneSettings settings_from_json_file(const std::filesystem::path& path, TuneSettings base);
// Applies --config: every key the command line did not set explicitly.
void apply_config_file(TuneSettings& settings, const CLI::App& command);
// Throws InputError for values no option check covers (e.g. from config files).
void validate(const TuneSettings& settings);

struct TuneProblem {
  std::shared_ptr<resonance::ResonanceTask> task;
  resonance::FrequencyBounds bounds;
  engines::NeatOptions neat;
  engines::DirectOptions direct;
  std::vector<cppn::CppnInput> inputs;
  cppn::DecoderSpec decoder;
  std::vector<std::string> warnings;
  std::array<double, 3> envelope_origin_m{};  // grid origin in the mesh's frame (0 for shapes)
};
TuneProblem build_problem(const TuneSettings& settings);

}  // namespace evovox::cli
