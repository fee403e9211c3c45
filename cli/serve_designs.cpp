#include "serve_designs.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "evovox/fem/modal_model.h"
#include "evovox/geometry/layout_export.h"
#include "evovox/geometry/mesh_io.h"
#include "evovox/geometry/three_mf.h"
#include "evovox/geometry/voxel_surface.h"
#include "evovox/locomotion/locomotion_task.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/vxa.h"
#include "evovox/runs/clamp_spec.h"
#include "evovox/runs/robot_settings.h"
#include "evovox/softbody/vxa_physics.h"

namespace evovox::cli {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json voxel_list(const VoxelLayout& layout) {
  json voxels = json::array();
  const GridSize g = layout.size();
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x)
        if (const MaterialIndex m = layout.at(x, y, z); m != 0) voxels.push_back({x, y, z, m});
  return voxels;
}

// 10 um, or a thousandth of a mode's largest displacement, is plenty on screen.
double rounded(double v, double step) { return std::round(v / step) * step; }

}  // namespace

json robot_gait(const VoxelLayout& layout, const MaterialLibrary& library, double settle_time_s, int cycles,
                double frame_interval_s) {
  locomotion::LocomotionOptions options;
  options.settle_time_s = settle_time_s;
  options.actuation_cycles = cycles;
  locomotion::Recording rec;
  rec.frame_interval_s = frame_interval_s;
  const locomotion::LocomotionResult result = locomotion::simulate_locomotion(layout, library, options, &rec);
  json voxels = json::array(), frames = json::array();
  for (const auto& g : rec.voxel_grid_coordinates) voxels.push_back({g[0], g[1], g[2], layout.at(g[0], g[1], g[2])});
  for (const auto& frame : rec.frames) {
    json flat = json::array();
    for (const auto& p : frame)
      for (double v : p) flat.push_back(rounded(v, 1e-5));
    frames.push_back(std::move(flat));
  }
  return {{"status", result.message}, {"displacement_voxels", result.displacement_voxels}, {"voxel_size_m", layout.voxel_size_m()},
          {"voxels", voxels}, {"frame_interval_s", rec.frame_interval_s}, {"frames", frames}};
}

json beam_modes(const VoxelLayout& layout, const MaterialLibrary& library, int modes) {
  fem::ModalOptions options;
  options.mode_count = modes;
  const fem::BoundaryConditions clamp = runs::parse_clamps({"x-min"}, {0.0, 0.0, 0.0}, "clamp");
  fem::ModalModel model(layout, library, {}, clamp, options);
  const fem::ModalResult result = model.solve(layout);
  json out = {{"status", result.message}, {"voxel_size_m", layout.voxel_size_m()}, {"voxels", voxel_list(layout)}};
  if (!result.ok()) return out;
  const fem::Mesh& mesh = model.mesh();
  const std::size_t nv = layout.materials().size();
  // Voxel of each occupied linear index, in voxel_list's order.
  std::vector<long> slot(nv, -1);
  long count = 0;
  const GridSize g = layout.size();
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x)
        if (layout.at(x, y, z) != 0) slot[layout.linear_index(x, y, z)] = count++;
  const int dim = mesh.dimension;
  json mode_list = json::array();
  for (int i = 0; i < static_cast<int>(result.frequencies_hz.size()); ++i) {
    std::vector<double> u(3 * static_cast<std::size_t>(count), 0.0);
    std::vector<int> hits(static_cast<std::size_t>(count), 0);
    for (std::size_t e = 0; e < mesh.element_count(); ++e) {
      const long s = slot[mesh.element_voxel[e]];
      const int* nodes = mesh.element_nodes(e);
      for (int k = 0; k < mesh.nodes_per_element(); ++k) {
        for (int c = 0; c < dim; ++c) u[3 * s + c] += result.mode_shapes(static_cast<Eigen::Index>(nodes[k]) * dim + c, i);
      }
      hits[s] += mesh.nodes_per_element();
    }
    double largest = 0.0;
    for (long s = 0; s < count; ++s) {
      const double norm = std::hypot(u[3 * s], u[3 * s + 1], u[3 * s + 2]) / std::max(1, hits[s]);
      largest = std::max(largest, norm);
    }
    if (largest == 0.0) largest = 1.0;  // a mode that moves no voxel centre (never for a converged one): drawn still
    json shape = json::array();
    for (long s = 0; s < count; ++s)
      for (int c = 0; c < 3; ++c) shape.push_back(rounded(u[3 * s + c] / std::max(1, hits[s]) / largest, 1e-3));
    mode_list.push_back({{"mode", i + 1}, {"frequency_hz", result.frequencies_hz[i]}, {"shape", shape}});
  }
  out["modes"] = mode_list;
  return out;
}

serve::DesignFile export_design(const VoxelLayout& layout, const std::string& format, int material) {
  static std::atomic<long> counter{0};
  const MaterialLibrary& library = *layout.library();
  // The exporters write files (atomically): a private directory, read back and removed.
  const fs::path dir = fs::temp_directory_path() /
                       ("evovox-design-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  fs::create_directories(dir);
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  } cleanup{dir};
  serve::DesignFile file;
  const fs::path path = dir / ("design." + format);
  if (format == "3mf") {
    geometry::write_3mf(geometry::material_bodies(layout, library), path);
    file = {"3mf", "model/3mf", ""};
  } else if (format == "stl") {
    const geometry::TriangleSurface surface = geometry::material_surface(layout, static_cast<MaterialIndex>(material));
    if (surface.triangle_count() == 0) {
      throw InputError("the design has no voxel of material " + std::to_string(material) + " (" +
                       library.at(static_cast<MaterialIndex>(material)).name + ")");
    }
    geometry::write_stl(surface, path, true);
    file = {"stl", "model/stl", ""};
  } else if (format == "vxa") {
    save_vxa_file(path, layout, library,
                  softbody::vxa_from_physics(softbody::PhysicsOptions{}, 0.0, runs::RobotSettings{}.settle_time()));
    file = {"vxa", "application/xml; charset=utf-8", ""};
  } else {
    throw InputError("format = '" + format + "' (allowed: 3mf, stl, vxa)");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  file.bytes = bytes.str();
  return file;
}

}  // namespace evovox::cli
