#include "tune_options.h"

#include "enum_option.h"
#include "number_checks.h"
#include "option_use.h"

namespace evovox::cli {

void add_problem_options(CLI::App& cmd, runs::TuneSettings& s) {
  cmd.add_option("--shape", s.shape, "Built-in envelope NXxNY or NXxNYxNZ, every voxel filled")->capture_default_str();
  cmd.add_option("--layout", s.layout, "Layout file whose occupied voxels form the envelope")->check(CLI::ExistingFile);
  cmd.add_option("--envelope", s.envelope,
                 "Closed mesh of an existing part (.stl/.off/.obj/.ply), voxelised into the envelope; overrides "
                 "--shape and --layout")
      ->check(CLI::ExistingFile);
  cmd.add_option("--resolution", s.resolution, "Voxels along the --envelope mesh's longest side")
      ->check(CLI::Range(1, 2000))
      ->capture_default_str();
  add_enum_option(cmd, "--envelope-unit", s.envelope_unit, "Unit of the --envelope mesh's coordinates");
  cmd.add_option("--materials", s.materials,
                 "Material library: built-in name or JSON file (default: a --layout file's own, else paper-two)");
  cmd.add_option("--voxel-size", s.voxel_size_m, "Voxel edge in metres (for --shape)")
      ->check(kPositive)
      ->capture_default_str();
  cmd.add_option("--clamp", s.clamp,
                 "Clamped region(s): grid faces x-min ... z-max, boxes box:X0,Y0,Z0,X1,Y1,Z1 in metres (in the "
                 "--envelope mesh's frame), or none")
      ->capture_default_str();
  cmd.add_option("--modes", s.modes, "Number of frequencies to match")->check(CLI::Range(1, 100))->capture_default_str();
  add_enum_option(cmd, "--weights", s.weights, "Error weighting");
  cmd.add_option("--targets", s.targets, "Target frequencies (Hz): CSV/text (a list, or a table with a header naming a Hz column and optionally a mode column) or a JSON list; default a generated profile")
      ->check(CLI::ExistingFile);
  cmd.add_option("--profile-seed", s.profile_seed, "Seed of the generated target profile (section 7.3.4)")
      ->capture_default_str();
  add_enum_option(cmd, "--decoder", s.decoder,
                  "threshold: output > 0 stiffest, else most compliant; ordered: output binned over all materials by "
                  "stiffness; auto: threshold for two materials, ordered otherwise");
  cmd.add_option("--inputs", s.inputs,
                 "CPPN inputs (x y z d r_xy theta_xy r_yz theta_yz r_xz theta_xz bias); default all of chapter 7's")
      ->capture_default_str();
  cmd.add_option("--avoid", s.avoid, "Frequency band LOW:HIGH (Hz) no mode may enter (repeatable); a penalty in the loss");
  cmd.add_option("--band-modes", s.band_modes, "Modes checked against --avoid bands (default: --modes)")
      ->check(CLI::Range(0, 200))
      ->capture_default_str();
  cmd.add_option("--max-stiff-fraction", s.max_stiff_fraction, "Largest share of the stiffest material (0..1)")
      ->check(CLI::Range(0.0, 1.0));
  cmd.add_option("--max-mass", s.max_mass_kg, "Largest mass of the part (kg)")->check(kPositive);
  add_enum_option(cmd, "--match", s.match,
                  "sorted: target i is the i-th lowest frequency; shape: the mode most like reference mode i (MAC)");
  cmd.add_option("--match-reference", s.match_reference,
                 "Layout whose mode shapes the targets follow with --match shape (default: the all-stiff envelope)")
      ->check(CLI::ExistingFile);
}

void refuse_unused_problem_options(const runs::TuneSettings& s, const CLI::App& command) {
  const auto refuse = [&](const char* option, bool unused, const std::string& why) { refuse_if_given(command, {option}, unused, why); };
  const std::string given = !s.envelope.empty() ? "--envelope " + s.envelope : "--layout " + s.layout;
  const bool from_file = !s.envelope.empty() || !s.layout.empty();
  refuse("--shape", from_file, "the envelope is " + given + "'s; give one of --shape, --layout and --envelope");
  refuse("--layout", !s.envelope.empty(), "the envelope is " + given + "'s; give one of --shape, --layout and --envelope");
  refuse("--voxel-size", from_file,
         "sets the voxels of --shape; " + given + " has its own" + (s.envelope.empty() ? "" : " (from --resolution)"));
  refuse("--resolution", s.envelope.empty(), "sets how an --envelope mesh is voxelised, and none is given");
  refuse("--envelope-unit", s.envelope.empty(), "is the unit of an --envelope mesh, and none is given");
  refuse("--profile-seed", !s.targets.empty(), "generates targets, and --targets " + s.targets + " gives them");
  refuse("--band-modes", s.avoid.empty(), "sets the modes checked against --avoid bands, and none is given");
}

}  // namespace evovox::cli
