#pragma once
// A regular grid of cubic voxels, each holding a material index (0 = empty).

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "evovox/materials/closed_loop_control.h"

namespace evovox {

class MaterialLibrary;

using MaterialIndex = std::uint8_t;
// Index 0 in a layout means "no material here"; materials are numbered from 1.
inline constexpr MaterialIndex kEmptyVoxel = 0;

struct GridSize {
  int nx = 0;
  int ny = 0;
  int nz = 0;
  std::size_t count() const {
    return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
  }
  bool operator==(const GridSize&) const = default;
};

// An open-loop controller a robot's layout may carry (chapters 5 and 6: the control network's
// output): a global actuation frequency and, per grid voxel, a phase offset added to its
// material's actuation phase. A layout file stores it as the optional field "control":
// {"frequency_hz": f > 0, "phase_offsets_rad": [one finite number per grid voxel]}.
struct ActuationControl {
  double frequency_hz = 0.0;
  std::vector<double> phase_offsets_rad;  // per grid voxel, VoxelLayout order
  bool operator==(const ActuationControl&) const = default;
};

class VoxelLayout {
 public:
  VoxelLayout() = default;
  // Every voxel of the grid set to `fill`. Throws InputError on non-positive sizes.
  VoxelLayout(GridSize size, double voxel_size_m, MaterialIndex fill = kEmptyVoxel);
  // Throws InputError when `materials.size()` does not match the grid.
  VoxelLayout(GridSize size, double voxel_size_m, std::vector<MaterialIndex> materials);

  const GridSize& size() const { return size_; }
  double voxel_size_m() const { return voxel_size_m_; }
  bool is_2d() const { return size_.nz == 1; }

  // Voxel (x, y, z) lives at x + nx * (y + ny * z).
  std::size_t linear_index(int x, int y, int z) const {
    return static_cast<std::size_t>(x) +
           static_cast<std::size_t>(size_.nx) *
               (static_cast<std::size_t>(y) + static_cast<std::size_t>(size_.ny) * static_cast<std::size_t>(z));
  }
  MaterialIndex at(int x, int y, int z) const { return materials_[linear_index(x, y, z)]; }
  void set(int x, int y, int z, MaterialIndex m) { materials_[linear_index(x, y, z)] = m; }
  bool contains(int x, int y, int z) const {
    return x >= 0 && y >= 0 && z >= 0 && x < size_.nx && y < size_.ny && z < size_.nz;
  }

  const std::vector<MaterialIndex>& materials() const { return materials_; }
  std::vector<MaterialIndex>& materials() { return materials_; }
  std::size_t occupied_count() const;
  MaterialIndex max_material_index() const;

  // Number of pieces of face-connected occupied voxels (0 for an empty layout).
  int face_connected_components() const;

  // The material library the indices refer to, when the layout says (a layout file records it:
  // a built-in library by name, any other in full). Null when unknown: the reader decides.
  const std::shared_ptr<const MaterialLibrary>& library() const { return library_; }
  void set_library(std::shared_ptr<const MaterialLibrary> library) { library_ = std::move(library); }

  // The robot's own controller, if it carries one (see ActuationControl). Throws InputError when
  // the offsets do not match the grid or a value is not finite, or the frequency is not > 0.
  const std::optional<ActuationControl>& control() const { return control_; }
  void set_control(std::optional<ActuationControl> control);
  // Or its closed-loop controller (chapter 6.2.5, see ClosedLoopControl); a robot has at most one
  // controller. Throws InputError when the control is not valid for this grid or the layout
  // already carries the other kind.
  const std::optional<ClosedLoopControl>& closed_loop() const { return closed_loop_; }
  void set_closed_loop(std::optional<ClosedLoopControl> control);
  bool has_controller() const { return control_.has_value() || closed_loop_.has_value(); }

  // JSON layout format, see docs/file-formats.md. `origin` names the source in errors.
  static VoxelLayout from_json_text(const std::string& text, const std::string& origin);
  static VoxelLayout load_file(const std::filesystem::path& path);
  std::string to_json_text() const;
  // The same document with more top-level fields, each a key and its value as JSON text, after
  // the rows (the layout reader ignores fields it does not know: a grading, a run's simulation).
  std::string to_json_text_with(const std::vector<std::pair<std::string, std::string>>& fields) const;
  void save_file(const std::filesystem::path& path) const;

 private:
  GridSize size_;
  double voxel_size_m_ = 0.0;
  std::vector<MaterialIndex> materials_;
  std::shared_ptr<const MaterialLibrary> library_;
  std::optional<ActuationControl> control_;
  std::optional<ClosedLoopControl> closed_loop_;
};

// The library a command uses for `layout`: `option` (a built-in name or a JSON file) when the
// user gave it explicitly or the layout records none, otherwise the layout's own.
MaterialLibrary library_for(const VoxelLayout& layout, const std::string& option, bool option_given);

// Parses "40x10" or "40x10x4" into a grid size; throws InputError naming `field` otherwise.
GridSize parse_grid_size(const std::string& text, const std::string& field);

}  // namespace evovox
