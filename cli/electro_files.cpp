#include "electro_files.h"

#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "evovox/geometry/picture.h"
#include "evovox/materials/atomic_file.h"

namespace evovox::cli {

namespace {

using softbody::MembranePhase;

const char* phase_name(MembranePhase phase) {
  switch (phase) {
    case MembranePhase::kResting: return "resting";
    case MembranePhase::kDepolarizing: return "depolarizing";
    case MembranePhase::kRepolarizing: return "repolarizing";
    case MembranePhase::kHyperpolarized: return "hyperpolarized";
  }
  return "resting";
}

}  // namespace

void write_electro_frames_csv(const std::filesystem::path& path, const electro::ElectroRecording& rec) {
  std::ostringstream csv;
  csv << "frame,time_s,voxel,grid_x,grid_y,grid_z,x_m,y_m,z_m,phase\n";
  csv.precision(10);
  for (std::size_t f = 0; f < rec.frames.size(); ++f)
    for (std::size_t v = 0; v < rec.frames[f].size(); ++v) {
      const auto& g = rec.voxel_grid_coordinates[v];
      const auto& p = rec.frames[f][v];
      csv << f << "," << rec.frame_times_s[f] << "," << v << "," << g[0] << "," << g[1] << "," << g[2] << "," << p[0]
          << "," << p[1] << "," << p[2] << "," << phase_name(rec.phases[f][v]) << "\n";
    }
  write_file_atomically(path, csv.str());
}

electro::ElectroResult write_electro_files(const std::filesystem::path& dir, const VoxelLayout& phenotype,
                                           const MaterialLibrary& library, const electro::ElectroOptions& options) {
  // A frame every conduction delay: a wave moves one cell from frame to frame.
  electro::ElectroRecording rec;
  rec.frame_interval_s = options.membrane.conduction_delay_s();
  const electro::ElectroResult r = electro::simulate_electro(phenotype, library, options, &rec);
  const softbody::RobotBody robot = electro::build_electro_robot(phenotype, library, options);

  write_electro_frames_csv(dir / "best_frames.csv", rec);

  // Figure 4.4's colours: a resting cell in its own colour; light blue while it depolarizes,
  // then yellow and red through its refractory period.
  std::vector<Material> palette = library.materials();
  const auto add_phase = [&](const char* name, Rgb color) {
    Material m;
    m.name = name;
    m.youngs_modulus_pa = 1.0;
    m.density_kg_per_m3 = 1.0;
    m.color = color;
    m.source = "figure 4.3's colour for the membrane phase (pictures only)";
    palette.push_back(m);
    return static_cast<MaterialIndex>(palette.size());
  };
  const MaterialIndex depolarizing = add_phase("depolarizing", Rgb{205, 245, 255});
  const MaterialIndex repolarizing = add_phase("repolarizing", Rgb{255, 215, 40});
  const MaterialIndex hyperpolarized = add_phase("hyperpolarized", Rgb{215, 40, 40});
  const MaterialLibrary picture_library(library.name() + " and membrane phases", "pictures of chapter 4's waves", palette);
  constexpr std::size_t kFrames = 12;  // figure 4.4's 3 x 4
  std::vector<VoxelLayout> frames;
  std::vector<std::string> captions;
  for (std::size_t f = 0; f < rec.frames.size() && frames.size() < kFrames; ++f) {
    VoxelLayout frame = robot.body;
    for (std::size_t v = 0; v < rec.phases[f].size(); ++v) {
      const auto& g = rec.voxel_grid_coordinates[v];
      MaterialIndex& m = frame.materials()[frame.linear_index(g[0], g[1], g[2])];
      switch (rec.phases[f][v]) {
        case MembranePhase::kResting: break;
        case MembranePhase::kDepolarizing: m = depolarizing; break;
        case MembranePhase::kRepolarizing: m = repolarizing; break;
        case MembranePhase::kHyperpolarized: m = hyperpolarized; break;
      }
    }
    char caption[64];
    std::snprintf(caption, sizeof caption, "t = %.2f ms", 1e3 * rec.frame_times_s[f]);
    frames.push_back(std::move(frame));
    captions.emplace_back(caption);
  }
  if (!frames.empty()) geometry::write_layout_frames_png(frames, captions, picture_library, 4, dir / "best_membrane.png");

  const nlohmann::json doc{
      {"task", "electro"},
      {"status", std::string(softbody::to_string(r.status))},
      {"message", r.message},
      {"displacement_voxels", r.displacement_voxels},
      {"fitness", r.fitness},
      {"conductive_cells", r.conductive_cells},
      {"voxels", r.voxels},
      {"actuated_voxels", r.actuated_voxels},
      {"firings", r.firings},
      {"pacemaker_beats", r.beats},
      {"drive", std::string(softbody::to_string(options.membrane.drive))},
      {"pacemaker_cell", options.pacemaker},
      {"pacemaker_rate_hz", options.membrane.pacemaker_rate_hz},
      {"first_stroke", std::string(softbody::to_string(options.membrane.first_stroke))},
      {"depolarization_period_s", options.membrane.depolarization_period_s},
      {"refractory_period_s", options.membrane.refractory_period_s()},
      {"conduction_delay_s", options.membrane.conduction_delay_s()},
      {"strain_amplitude", options.membrane.strain_amplitude},
      {"evaluation_time_s", options.evaluation_time_s},
      {"time_step_s", r.time_step_s},
      {"steps", r.steps},
      {"start_m", r.start_m},
      {"end_m", r.end_m}};
  write_file_atomically(dir / "best_electro.json", doc.dump(2) + "\n");
  return r;
}

}  // namespace evovox::cli
