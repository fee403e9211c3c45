// evovox voxelize: a design envelope from the closed triangle mesh of an existing part.

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.h"
#include "number_checks.h"
#include "option_use.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/geometry/picture.h"
#include "evovox/geometry/voxelize.h"
#include "evovox/materials/material_library.h"

namespace evovox::cli {
namespace {

struct VoxelizeSettings {
  std::string mesh_file;
  int resolution = 40;
  double voxel_size_m = 0.0;
  std::string unit = "mm";
  std::string out;
  std::string picture;
};

int run_voxelize(const VoxelizeSettings& s) {
  geometry::VoxelizeOptions options;
  options.resolution = s.resolution;
  options.voxel_size_m = s.voxel_size_m;
  const geometry::VoxelizeResult result = geometry::voxelize_file(s.mesh_file, s.unit == "m" ? 1.0 : 1e-3, options);
  const std::string out = s.out.empty() ? std::filesystem::path(s.mesh_file).stem().string() + "_layout.json" : s.out;
  if (const auto parent = std::filesystem::path(out).parent_path(); !parent.empty()) {
    create_output_directory(parent);
  }
  result.layout.save_file(out);
  const GridSize g = result.layout.size();
  std::printf("%s: %dx%dx%d grid of %.6g m voxels, origin (%.6g, %.6g, %.6g) m, %zu voxels inside, %d piece%s\n",
              s.mesh_file.c_str(), g.nx, g.ny, g.nz, result.layout.voxel_size_m(), result.origin_m[0],
              result.origin_m[1], result.origin_m[2], result.inside_voxels, result.face_connected_pieces,
              result.face_connected_pieces == 1 ? "" : "s");
  if (result.face_connected_pieces > 1) {
    std::fprintf(stderr, "evovox: warning: the part falls apart into %d pieces at this resolution; use a finer one\n",
                 result.face_connected_pieces);
  }
  std::printf("layout: %s\n", out.c_str());
  if (!s.picture.empty()) {
    geometry::write_layout_png(result.layout, MaterialLibrary::builtin("paper-two"), s.picture);
    std::printf("picture: %s\n", s.picture.c_str());
  }
  return kExitSuccess;
}

}  // namespace

Action register_voxelize_command(CLI::App& app) {
  auto settings = std::make_shared<VoxelizeSettings>();
  CLI::App* cmd = app.add_subcommand("voxelize", "Turn a closed triangle mesh (STL, OFF, OBJ, PLY) into a layout envelope");
  cmd->add_option("mesh", settings->mesh_file, "Closed, manifold, self-intersection-free mesh of the part")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--resolution", settings->resolution, "Voxels along the longest side of the part")
      ->check(CLI::Range(1, 2000))
      ->capture_default_str();
  cmd->add_option("--voxel-size", settings->voxel_size_m, "Voxel edge in metres (instead of --resolution)")
      ->check(kPositive);
  cmd->add_option("--unit", settings->unit, "Unit of the mesh file's coordinates")
      ->check(CLI::IsMember({"mm", "m"}))
      ->capture_default_str();
  cmd->add_option("--out", settings->out, "Layout JSON to write (default: MESH_layout.json)");
  cmd->add_option("--picture", settings->picture, "Also draw the envelope as a PNG");
  return [settings, cmd]() {
    refuse_if_given(*cmd, {"--resolution"}, cmd->count("--voxel-size") > 0,
                    "--voxel-size sets the grid instead; give one of them");
    return run_voxelize(*settings);
  };
}

}  // namespace evovox::cli
