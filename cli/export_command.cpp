// evovox export: a layout as files for printers (STL per material, 3MF), for ParaView (VTU with
// mode shapes) and for people (PNG pictures), checked with CGAL on request.

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "evovox/materials/atomic_file.h"
#include "evovox/runs/clamp_spec.h"
#include "evovox/runs/robot_settings.h"
#include "commands.h"
#include "option_use.h"
#include "run_inputs.h"
#include "evovox/fem/modal_model.h"
#include "evovox/geometry/layout_export.h"
#include "evovox/geometry/mesh_io.h"
#include "evovox/geometry/picture.h"
#include "evovox/geometry/printer_slices.h"
#include "evovox/geometry/surface_check.h"
#include "evovox/geometry/three_mf.h"
#include "evovox/geometry/vtu.h"
#include "evovox/materials/grading.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"
#include "evovox/materials/vxa.h"
#include "recorded_robot.h"
#include "evovox/softbody/vxa_physics.h"

namespace evovox::cli {
namespace {

namespace fs = std::filesystem;

struct ExportSettings {
  std::string layout_file;
  std::vector<std::string> formats{"stl", "3mf"};
  std::string out;  // file stem; default: the layout's stem in the current directory
  std::string materials = "paper-two";
  std::string unit = "mm";
  bool no_merge = false;
  bool ascii = false;
  bool check = false;
  bool force = false;  // replace existing files
  int modes = 10;
  std::vector<std::string> clamp{"x-min"};
  // --format slices: the printer's grid and palette.
  std::string printer = "polyjet";
  double dpi_x = 600.0;
  double dpi_y = 600.0;
  std::string layer = "27um";
  std::string palette;  // JSON file; empty: every material as itself
  int compression = geometry::PrinterGrid{}.compression;
  int mix_levels = 10;  // graded layouts in STL and 3MF: mixture steps
};

// "27um", "0.027mm", "2.7e-5m" (a bare number is micrometres): the layer height in metres.
double parse_layer(const std::string& text) {
  static const std::regex form(R"(\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*(um|mm|m)?\s*)");
  std::smatch match;
  if (!std::regex_match(text, match, form)) {
    throw InputError("--layer = '" + text + "' is not a length (for example 27um, 0.016mm)");
  }
  const double value = std::stod(match[1].str());
  const std::string unit = match[2].str();
  return value * (unit == "m" ? 1.0 : unit == "mm" ? 1e-3 : 1e-6);
}

std::vector<std::string> split_formats(const std::vector<std::string>& given) {
  static const std::set<std::string> known{"stl", "3mf", "vtu", "png", "json", "vxa", "slices"};
  std::vector<std::string> formats;
  for (const std::string& item : given) {
    std::stringstream in(item);
    std::string f;
    while (std::getline(in, f, ',')) {
      if (!known.count(f)) throw InputError("--format = '" + f + "' (allowed: stl, 3mf, vtu, png, json, vxa, slices)");
      if (std::find(formats.begin(), formats.end(), f) == formats.end()) formats.push_back(f);
    }
  }
  return formats;
}

// Prints the CGAL verdict on one exported body; returns whether it is a valid solid of the
// expected volume.
bool report_check(const std::string& what, const geometry::TriangleSurface& surface, std::size_t voxels,
                  double voxel_size_m) {
  const geometry::SurfaceCheck check = geometry::check_surface(surface);
  const double expected = static_cast<double>(voxels) * std::pow(voxel_size_m / surface.unit_m, 3);
  const bool volume_ok = std::abs(check.volume - expected) <= 1e-6 * expected;
  std::printf("  %s: %s, %s, %zu self-intersections, volume %.6g (expected %.6g = %zu voxels)%s\n", what.c_str(),
              check.is_closed ? "closed" : "OPEN", check.is_polygon_mesh ? "manifold" : "NOT MANIFOLD",
              check.self_intersections, check.volume, expected, voxels, check.ok() && volume_ok ? "" : "  <-- FAILED");
  for (const std::string& p : check.problems) std::printf("    %s\n", p.c_str());
  return check.ok() && volume_ok;
}

int run_export(const ExportSettings& s, const CLI::App& command) {
  // A VoxCad file brings its own palette; --materials, when given, replaces it.
  const LoadedLayout loaded = load_layout_or_vxa(s.layout_file, s.materials, command.count("--materials") > 0);
  const VoxelLayout& layout = loaded.layout;
  const MaterialLibrary& library = loaded.library;
  if (layout.max_material_index() > library.size()) {
    throw InputError(s.layout_file + ": material index " + std::to_string(layout.max_material_index()) +
                     " is outside the library '" + library.name() + "' (allowed 1.." + std::to_string(library.size()) + ")");
  }
  const std::vector<std::string> formats = split_formats(s.formats);
  {
    // An option of a format not written would be ignored without a word: refused.
    const auto writes = [&](std::initializer_list<const char*> any) {
      return std::any_of(any.begin(), any.end(),
                         [&](const char* f) { return std::find(formats.begin(), formats.end(), f) != formats.end(); });
    };
    std::string listed;
    for (const std::string& f : formats) listed += (listed.empty() ? "" : ",") + f;
    const std::string not_written = ", which is not among the formats written (" + listed + ")";
    refuse_if_given(command, {"--printer", "--dpi-x", "--dpi-y", "--layer", "--palette", "--compression"}, !writes({"slices"}),
                    "applies to --format slices" + not_written);
    refuse_if_given(command, {"--ascii"}, !writes({"stl"}), "applies to --format stl" + not_written);
    refuse_if_given(command, {"--unit", "--no-merge", "--mix-levels", "--check"}, !writes({"stl", "3mf"}),
                    "applies to --format stl or 3mf" + not_written);
    refuse_if_given(command, {"--modes", "--clamp"}, !writes({"vtu"}), "applies to --format vtu" + not_written);
  }
  const fs::path stem = s.out.empty() ? fs::path(s.layout_file).stem() : fs::path(s.out);
  if (stem.has_parent_path()) create_output_directory(stem.parent_path());
  const auto with_suffix = [&stem](const std::string& suffix) {
    fs::path p = stem;
    p += suffix;
    return p;
  };
  geometry::SurfaceOptions surface_options;
  surface_options.merge_coplanar_faces = !s.no_merge;
  surface_options.unit_m = s.unit == "m" ? 1.0 : 1e-3;
  bool all_valid = true;
  // A layout file may grade its voxels between two materials (a gradient run's
  // continuous_layout.json): the slices dither them, STL and 3MF write one body per mixture.
  const std::optional<Grading> grading = load_part_grading(s.layout_file, layout, library.size());
  // A robot with its own controller (chapters 5-6: a phase per voxel, or networks) cannot be a
  // .vxa, whose actuation is one phase per material: it would be another robot.
  std::optional<VxaEnvironment> recorded;
  if (std::find(formats.begin(), formats.end(), "vxa") != formats.end()) {
    if (layout.has_controller()) {
      throw InputError(s.layout_file + ": the robot has its own controller (" +
                       std::string(layout.closed_loop() ? "closed-loop networks" : "a phase per voxel") +
                       "), which a VoxCad .vxa (one actuation phase per material) cannot hold; `evovox simulate " +
                       s.layout_file + "` replays it, --format json keeps it");
    }
    if (fs::path(s.layout_file).extension() == ".json") recorded = recorded_vxa_environment(s.layout_file);
  }
  for (const char* format : {"png", "vxa"}) {
    // One colour (a picture) or one palette entry (VoxCad) per voxel: the grading would be lost.
    if (std::find(formats.begin(), formats.end(), format) != formats.end()) {
      refuse_graded_layout(s.layout_file, layout, library.size(),
                           std::string("--format ") + format + " holds one material per voxel (a gradient run's "
                           "continuous.png pictures its graded optimum; slices, stl, 3mf, vtu and json keep the grading)");
    }
  }
  std::vector<geometry::MaterialBody> bodies;
  const auto need_bodies = [&]() -> const std::vector<geometry::MaterialBody>& {
    if (bodies.empty()) {
      bodies = grading ? geometry::graded_bodies(layout, library, *grading, s.mix_levels, surface_options)
                       : geometry::material_bodies(layout, library, surface_options);
    }
    return bodies;
  };
  const auto voxels_of = [&](const std::string& body_name) -> std::size_t {
    for (const geometry::MaterialBody& b : need_bodies()) {
      if (b.name == body_name) return b.voxels;
    }
    return 0;  // a body this export did not write: its volume check fails
  };

  // Every file this export writes, planned before any is written: two materials whose names
  // sanitise to the same file name get their position appended (so no body replaces another),
  // the input is never an output, and an existing file is replaced only with --force.
  std::vector<fs::path> body_paths;
  std::vector<fs::path> planned;
  // Slices alone go into --out itself (a directory); beside other formats into STEM_slices.
  const fs::path slices_dir = formats.size() == 1 && !s.out.empty() ? fs::path(s.out) : with_suffix("_slices");
  for (const std::string& format : formats) {
    if (format == "stl") {
      std::map<std::string, int> uses;
      for (const geometry::MaterialBody& body : need_bodies()) ++uses[geometry::file_safe(body.name)];
      for (std::size_t b = 0; b < need_bodies().size(); ++b) {
        const std::string safe = geometry::file_safe(need_bodies()[b].name);
        body_paths.push_back(with_suffix("_" + safe + (uses[safe] > 1 ? "-" + std::to_string(b + 1) : "") + ".stl"));
      }
      planned.insert(planned.end(), body_paths.begin(), body_paths.end());
    } else if (format == "vtu") {
      planned.push_back(with_suffix(".vtu"));
      planned.push_back(with_suffix("_modes"));
    } else if (format == "slices") {
      planned.push_back(slices_dir);
    } else {
      planned.push_back(with_suffix("." + format));
    }
  }
  geometry::PrinterGrid printer_grid;
  geometry::ResinPalette palette = geometry::ResinPalette::defaults(library);
  if (std::find(formats.begin(), formats.end(), "slices") != formats.end()) {
    printer_grid.dpi_x = s.dpi_x;
    printer_grid.dpi_y = s.dpi_y;
    printer_grid.layer_m = parse_layer(s.layer);
    printer_grid.compression = s.compression;
    std::string error;
    if (!printer_grid.IsValid(&error)) throw InputError("--dpi-x, --dpi-y, --layer, --compression: " + error);
    if (const std::string problem = geometry::tray_problem(layout, printer_grid, s.printer); !problem.empty()) {
      throw InputError(s.layout_file + ": " + problem);
    }
    if (!s.palette.empty()) {
      palette = geometry::ResinPalette::from_json_text(read_text_file(s.palette), s.palette, library);
    } else if (!palette.IsValid(&error)) {
      throw InputError("the library '" + library.name() + "' as a palette: " + error + "; give --palette FILE");
    }
  }
  {
    std::set<fs::path> distinct;
    const fs::path input = fs::weakly_canonical(s.layout_file);
    for (const fs::path& path : planned) {
      const fs::path canonical = fs::weakly_canonical(path);
      // file_safe() and the suffixes make every planned name distinct.
      assert(distinct.insert(canonical).second && "two exported files share a name");
      if (canonical == input) {
        throw InputError(path.string() + ": is the input layout; choose another --out to export it");
      }
      if (!s.force && fs::exists(path)) {
        throw InputError(path.string() + ": exists; pass --force to replace it or choose another --out");
      }
    }
  }

  for (const std::string& format : formats) {
    if (format == "stl") {
      for (std::size_t b = 0; b < need_bodies().size(); ++b) {
        const geometry::MaterialBody& body = need_bodies()[b];
        const fs::path& path = body_paths[b];
        geometry::write_stl(body.surface, path, !s.ascii);
        std::printf("%s: %s, %zu triangles (%s)\n", path.c_str(), body.name.c_str(), body.surface.triangle_count(),
                    s.unit.c_str());
        if (s.check) {
          // The body as written, with its connectivity (an STL file itself keeps only triangles).
          all_valid = report_check(body.name + " (as written)", body.surface, voxels_of(body.name), layout.voxel_size_m()) &&
                      all_valid;
        }
      }
    } else if (format == "3mf") {
      const fs::path path = with_suffix(".3mf");
      geometry::write_3mf(need_bodies(), path);
      std::printf("%s: %zu objects with base materials (%s)\n", path.c_str(), need_bodies().size(), s.unit.c_str());
      if (s.check) {
        for (const geometry::MaterialBody& body : geometry::read_3mf(path)) {
          all_valid = report_check(body.name + " (read back from 3MF)", body.surface, voxels_of(body.base_material),
                                   layout.voxel_size_m()) &&
                      all_valid;
        }
      }
    } else if (format == "json") {
      const fs::path path = with_suffix(".json");
      VoxelLayout recorded = layout;
      recorded.set_library(std::make_shared<const MaterialLibrary>(library));
      // What the layout file says beside the layout goes with it: its grading, and a run's record
      // of how it simulated the robot (which `evovox simulate` replays).
      std::vector<std::pair<std::string, std::string>> fields;
      if (grading) fields.emplace_back("grading", grading->to_json_text());
      if (fs::path(s.layout_file).extension() == ".json") {
        if (const nlohmann::json doc = read_json_file(s.layout_file); doc.is_object() && doc.contains("simulation")) {
          fields.emplace_back("simulation", doc.at("simulation").dump());
        }
      }
      write_file_atomically(path, recorded.to_json_text_with(fields));
      const bool simulation = fields.size() > (grading ? 1u : 0u);
      std::printf("%s: layout (with its library '%s'%s%s)\n", path.c_str(), library.name().c_str(),
                  grading ? " and its grading" : "", simulation ? ", and its run's simulation settings" : "");
      if (loaded.environment) {
        // A layout file holds no environment: the same robot measured otherwise, unless told.
        std::printf("  the .vxa's environment (stop time, step fraction, damping, actuation, clock) is not part of a "
                    "layout file, which simulates in evovox's defaults; `evovox simulate %s` replays the robot as "
                    "the .vxa describes\n",
                    s.layout_file.c_str());
      }
    } else if (format == "vxa") {
      const fs::path path = with_suffix(".vxa");
      // The environment the robot was simulated in: a .vxa's own, a run's recorded one (its
      // physics, frequency, cycles and settling), else evovox's default (settling first, then
      // actuation, in the default physics model), so the file simulates as `evovox simulate` does.
      save_vxa_file(path, layout, library,
                    loaded.environment ? *loaded.environment
                    : recorded        ? *recorded
                                      : softbody::vxa_from_physics(softbody::PhysicsOptions{}, 0.0,
                                                                   runs::RobotSettings{}.settle_time()));
      std::printf("%s: VoxCad file (layout and palette%s)\n", path.c_str(),
                  loaded.environment ? ", the .vxa's environment"
                  : recorded         ? ", its run's simulation settings"
                                     : "");
    } else if (format == "png") {
      const fs::path path = with_suffix(".png");
      geometry::write_layout_png(layout, library, path);
      std::printf("%s: picture\n", path.c_str());
    } else if (format == "slices") {
      const geometry::SliceSummary sliced = geometry::write_printer_slices(
          layout, library, grading ? &*grading : nullptr, palette, printer_grid, slices_dir, s.printer);
      std::printf("%s: %ld slices of %ld x %ld printer voxels (%g x %g dpi, %g um layers), %.1f x %.1f x %.1f mm, "
                  "%zu graded voxels dithered, %.1f MB, %.1f s; manifest.json beside them\n",
                  slices_dir.c_str(), sliced.printer_voxels[2], sliced.printer_voxels[0], sliced.printer_voxels[1],
                  printer_grid.dpi_x, printer_grid.dpi_y, printer_grid.layer_m * 1e6, sliced.printed_size_m[0] * 1e3,
                  sliced.printed_size_m[1] * 1e3, sliced.printed_size_m[2] * 1e3, sliced.graded_voxels,
                  static_cast<double>(sliced.bytes_written) / 1e6, sliced.seconds);
    } else if (format == "vtu") {
      fem::ModalOptions options;
      options.mode_count = s.modes;
      const fem::BoundaryConditions conditions = runs::parse_clamps(s.clamp, {0.0, 0.0, 0.0}, "--clamp");
      options.skip_rigid_body_modes = !runs::clamps_anything(conditions);
      fem::ModalModel model(layout, library, {}, conditions, options);
      // A graded layout vibrates as graded (modes solves it the same way).
      const fem::ModalResult modes =
          grading ? model.solve(fem::MaterialBlend::graded(layout, *grading)) : model.solve(layout);
      if (!modes.ok()) {
        std::fprintf(stderr, "evovox: the modal solve failed (%s); no VTU written\n", modes.message.c_str());
        return kExitComputationFailed;
      }
      const fs::path path = with_suffix(".vtu");
      geometry::write_modes_vtu(model.mesh(), layout.materials(), library, modes, model.clamped_node_flags(), path);
      const fs::path pictures = with_suffix("_modes");
      create_output_directory(pictures);
      geometry::write_mode_shape_pngs(model.mesh(), layout.materials(), library, modes, pictures);
      std::printf("%s: mesh, materials and %zu mode shapes%s; pictures in %s\n", path.c_str(),
                  modes.frequencies_hz.size(),
                  grading ? " of the graded part (cells coloured by their own material)" : "", pictures.c_str());
    }
  }
  if (s.check && !all_valid) {
    std::fprintf(stderr, "evovox: an exported body failed the check\n");
    return kExitComputationFailed;
  }
  return kExitSuccess;
}

}  // namespace

Action register_export_command(CLI::App& app) {
  auto settings = std::make_shared<ExportSettings>();
  CLI::App* cmd = app.add_subcommand("export", "Write a layout for printers (STL, 3MF, PolyJet slices), ParaView (VTU), VoxCad (VXA), JSON or people (PNG)");
  cmd->add_option("layout", settings->layout_file, "Layout JSON file (e.g. a run's best_layout.json) or VoxCad .vxa")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--format", settings->formats,
                  "One or more of stl (one file per material), 3mf, vtu (with mode shapes and their pictures), png, json, vxa, "
                  "slices (a PolyJet printer's PNG slice stack)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--out", settings->out,
                  "Output stem: STEM_<material>.stl, STEM.3mf, STEM.vtu, STEM.png, STEM_slices/ (default: the layout's "
                  "name); with --format slices alone, the slice directory");
  cmd->add_option("--materials", settings->materials, "Material library: built-in name or JSON file (default: the file's own, else this)")->capture_default_str();
  cmd->add_option("--unit", settings->unit, "Length unit of STL and 3MF coordinates")
      ->check(CLI::IsMember({"mm", "m"}))
      ->capture_default_str();
  cmd->add_flag("--no-merge", settings->no_merge, "Keep two triangles per voxel face instead of merging coplanar faces");
  cmd->add_flag("--ascii", settings->ascii, "ASCII STL instead of binary");
  cmd->add_flag("--force", settings->force, "Replace files of an earlier export (without it, an existing file is an error)");
  cmd->add_flag("--check", settings->check,
                "Check every body with CGAL: closed, manifold, no self-intersections, volume = voxels x voxel volume");
  cmd->add_option("--printer", settings->printer, "Slices: the printer (its default grid: 600 x 600 dpi, 27 um layers)")
      ->check(CLI::IsMember({"polyjet"}))
      ->capture_default_str();
  cmd->add_option("--dpi-x", settings->dpi_x, "Slices: printer resolution along x, dots per inch")->capture_default_str();
  cmd->add_option("--dpi-y", settings->dpi_y, "Slices: printer resolution along y, dots per inch")->capture_default_str();
  cmd->add_option("--layer", settings->layer, "Slices: layer height (27um, 0.016mm, ...)")->capture_default_str();
  cmd->add_option("--palette", settings->palette,
                  "Slices: JSON file mapping materials to resins and colours (docs/exports.md; default: each material "
                  "as itself, in its display colour, on white)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--compression", settings->compression, "Slices: zlib level of the PNG files (0-9)")
      ->capture_default_str();
  cmd->add_option("--mix-levels", settings->mix_levels,
                  "Graded layouts in STL and 3MF: fractions rounded to 1/N steps, one body per material and step")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_option("--modes", settings->modes, "Mode shapes in the VTU")->check(CLI::Range(1, 100))->capture_default_str();
  cmd->add_option("--clamp", settings->clamp, "Clamped region(s) for the VTU's modal solve (as in modes)")
      ->capture_default_str();
  return [settings, cmd]() { return run_export(*settings, *cmd); };
}

}  // namespace evovox::cli
