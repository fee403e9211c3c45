#include "evovox/geometry/layout_export.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>

#include "evovox/materials/input_error.h"

namespace evovox::geometry {

std::vector<MaterialBody> material_bodies(const VoxelLayout& layout, const MaterialLibrary& library,
                                          const SurfaceOptions& options) {
  if (layout.max_material_index() > library.size()) {
    throw InputError("layout uses material index " + std::to_string(layout.max_material_index()) + " but library '" +
                     library.name() + "' has only " + std::to_string(library.size()) + " materials");
  }
  if (layout.occupied_count() == 0) throw InputError("layout has no occupied voxel: nothing to export");
  std::vector<bool> present(library.size() + 1, false);
  for (MaterialIndex m : layout.materials()) present[m] = true;
  std::vector<MaterialBody> bodies;
  for (std::size_t m = 1; m <= library.size(); ++m) {
    if (!present[m]) continue;
    MaterialBody body;
    body.name = library.at(m).name;
    body.color = library.at(m).color;
    body.surface = material_surface(layout, static_cast<MaterialIndex>(m), options);
    body.voxels = static_cast<std::size_t>(std::count(layout.materials().begin(), layout.materials().end(), m));
    bodies.push_back(std::move(body));
  }
  return bodies;
}

std::vector<MaterialBody> graded_bodies(const VoxelLayout& layout, const MaterialLibrary& library, const Grading& grading,
                                        int levels, const SurfaceOptions& options) {
  if (levels < 1 || levels > 100) throw InputError("mixture levels = " + std::to_string(levels) + " is outside 1..100");
  if (layout.max_material_index() > library.size() || grading.to < 1 || grading.to > library.size()) {
    throw InputError("graded layout uses a material index outside the library '" + library.name() + "'");
  }
  if (grading.fractions.size() != layout.size().count()) throw std::logic_error("grading of another grid");
  if (layout.occupied_count() == 0) throw InputError("layout has no occupied voxel: nothing to export");
  // Each voxel's (material, level), level 0 meaning the material itself.
  std::map<std::pair<MaterialIndex, int>, MaterialIndex> kinds;
  std::vector<std::pair<MaterialIndex, int>> of_voxel(layout.materials().size(), {kEmptyVoxel, 0});
  for (std::size_t v = 0; v < of_voxel.size(); ++v) {
    const MaterialIndex m = layout.materials()[v];
    if (m == kEmptyVoxel) continue;
    const int level = static_cast<int>(std::lround(grading.fractions[v] * levels));
    of_voxel[v] = level == 0 ? std::make_pair(m, 0) : level == levels || m == grading.to ? std::make_pair(grading.to, 0)
                                                                                        : std::make_pair(m, level);
    kinds.emplace(of_voxel[v], 0);
  }
  if (kinds.size() > 255) throw InputError("graded layout: more than 255 material mixtures; use fewer mixture levels");
  MaterialIndex next = 1;
  for (auto& [kind, index] : kinds) index = next++;
  VoxelLayout mixtures(layout.size(), layout.voxel_size_m());
  for (std::size_t v = 0; v < of_voxel.size(); ++v) {
    if (of_voxel[v].first != kEmptyVoxel) mixtures.materials()[v] = kinds.at(of_voxel[v]);
  }
  const Material& second = library.at(grading.to);
  std::vector<MaterialBody> bodies;
  for (const auto& [kind, index] : kinds) {
    const Material& own = library.at(kind.first);
    MaterialBody body;
    if (kind.second == 0) {
      body.name = own.name;
      body.color = own.color;
    } else {
      const int percent = static_cast<int>(std::lround(100.0 * kind.second / levels));
      body.name = own.name + " " + std::to_string(100 - percent) + "% + " + second.name + " " + std::to_string(percent) + "%";
      const double f = static_cast<double>(kind.second) / levels;
      const auto mix = [f](std::uint8_t a, std::uint8_t b) {
        return static_cast<std::uint8_t>(std::lround((1.0 - f) * a + f * b));
      };
      body.color = Rgb{mix(own.color.r, second.color.r), mix(own.color.g, second.color.g), mix(own.color.b, second.color.b)};
    }
    body.surface = material_surface(mixtures, index, options);
    body.voxels = static_cast<std::size_t>(std::count(mixtures.materials().begin(), mixtures.materials().end(), index));
    bodies.push_back(std::move(body));
  }
  return bodies;
}

std::string file_safe(const std::string& name) {
  std::string out;
  for (unsigned char c : name) out += (std::isalnum(c) || c == '-' || c == '.') ? static_cast<char>(c) : '_';
  return out.empty() ? std::string("material") : out;
}

}  // namespace evovox::geometry
