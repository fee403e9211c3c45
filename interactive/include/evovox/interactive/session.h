#pragma once
// Chapter 8's interactive evolution: a person looks at 15 CPPN designs (coloured 3-D objects),
// the looking time (or clicks) each gathers is its fitness, and CPPN-NEAT breeds the next 15
// from it. A session lives in a directory: session.json (the engine's exact state, every
// design of every iteration with its genome, parents and fitness; written atomically after each
// change) and saved/ (the sets the person saved). Opening the directory again resumes exactly
// where it stood, after a page reload or a server restart.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "evovox/materials/voxel_layout.h"

namespace evovox::engines {
class CppnEvolution;
}

namespace evovox::interactive {

class PreferenceEvaluator;

// What a design is shown with besides its voxels: for robots their gait, for beams their mode
// shapes, computed by a caller that knows the physics (the command wires the locomotion task's
// simulation and the modal solver in; this library knows neither).
using DesignDescriber = std::function<nlohmann::json(const VoxelLayout&)>;

struct SessionOptions {
  // What the designs are: "shapes" (chapter 8's coloured objects, library shapes), "robots"
  // (chapter 2's walking robots, library soft-robot, picked by their gait) or "beams" (chapter
  // 7's beams, library paper-two: every voxel of the grid filled, soft or stiff as tune's CPPNs
  // place them, with chapter 7's inputs; picked by their mode shapes).
  std::string kind = "shapes";
  int designs = 15;  // a 3 x 5 grid (8.6.2)
  // The design space each CPPN is drawn in; 4 mm voxels make a 48 mm printable object.
  GridSize grid{12, 12, 12};
  double voxel_size_m = 0.004;
  std::uint64_t seed = 1;  // run r of the session starts from seed + r
  // Goal-directed session: what the person is asked to design (8.6.3, e.g. "a small red cube");
  // empty for an open-ended one.
  std::string goal;
  // The iteration ends when one design has gathered this much looking time (8.6.2: 1.5 s).
  double dwell_limit_s = 1.5;

  // kind shapes, robots or beams; designs in 2..100; every grid side in 2..32 (beams: x and y in
  // 2..64, z in 1..32, 1 being a 2-D beam); voxel size in (0, 1] m; dwell limit in (0, 60] s.
  bool IsValid(std::string* error) const;
};

class Session {
 public:
  // Resumes the session in `dir` (its recorded options win over `options`) or starts one there.
  // Throws InputError for invalid options or a damaged session.json (naming the file).
  Session(std::filesystem::path dir, SessionOptions options);
  ~Session();

  // The options a session in `dir` was started with, or none when `dir` holds no session; throws
  // InputError naming session.json when it is damaged.
  static std::optional<SessionOptions> recorded_options(const std::filesystem::path& dir);

  const SessionOptions& options() const { return options_; }
  // Each design on screen is shown with describer(its layout) as "look" (computed once per set).
  void set_describer(DesignDescriber describer) { describer_ = std::move(describer); }
  int run() const { return run_; }
  int iteration() const;
  // What the browser draws: per design its id ("run-iteration-index"), parents' ids, presence
  // field (the CPPN's output 0 at every grid voxel, in [-1, 1]) and material per voxel (the
  // phenotype: present where output 0 > 0, colour by the largest of outputs 1-3), the palette's
  // colours, and the saved sets.
  nlohmann::json state() const;
  // The designs currently shown, decoded (for export and tests).
  std::vector<VoxelLayout> layouts() const;

  // The person's fitness for the designs of `iteration` (one each, >= 0): NEAT breeds the next
  // set. `signal` says how they were gathered ("dwell", "clicks" or "gaze"). Throws InputError
  // for a stale iteration, a wrong count or bad values.
  void submit(int iteration, const std::vector<double>& fitness, const std::string& signal);
  // Key S: saves the set of `iteration` (every genome, the layouts and `png`, the screen's
  // picture, when not empty) under saved/; returns the JSON file's name.
  std::string save_set(int iteration, const std::string& png);
  // Key Q: ends the run (its final set saved as with S) and starts the next one from a new
  // random set, as the seed's open-ended trials did.
  std::string quit(int iteration, const std::string& png);
  // Branching: ends the run and starts a new one from the design `id` (any design ever shown in
  // this session, "run-iteration-index") and its mutants. Throws InputError for an unknown id.
  void branch(const std::string& id);
  // One design ever shown: its run, iteration, parents, fitness (when given), genome and layout
  // (the phenotype, a layout file that `evovox export` turns into STL, 3MF or VXA).
  nlohmann::json design(const std::string& id) const;
  // That design's layout alone (with its library). Throws InputError for an unknown id.
  VoxelLayout design_layout(const std::string& id) const;
  // Its ancestors, nearest first (each with id, parents and fitness), back to the run's first
  // iteration or the design a branch started from, at most 1000.
  nlohmann::json lineage(const std::string& id) const;

 private:
  void start_run();
  void persist() const;
  void check_iteration(int iteration) const;
  std::string design_id(int iteration, std::size_t index) const;
  // Every design ever shown, by id (from the history and the set on screen).
  std::map<std::string, nlohmann::json> all_designs() const;
  // The set on screen: ids, parents and genomes.
  nlohmann::json shown_designs() const;

  std::filesystem::path dir_;
  SessionOptions options_;
  int run_ = 0;
  std::unique_ptr<PreferenceEvaluator> evaluator_;
  std::unique_ptr<engines::CppnEvolution> evolution_;
  // Parents of the designs shown (ids of the previous iteration's designs).
  std::vector<std::vector<std::string>> parents_;
  nlohmann::json history_ = nlohmann::json::array();  // every submitted iteration and every ended run
  nlohmann::json saved_ = nlohmann::json::array();
  DesignDescriber describer_;
  // The looks of the set on screen, and which set they are of ("run-iteration").
  mutable std::vector<nlohmann::json> looks_;
  mutable std::string looks_of_;
};

}  // namespace evovox::interactive
