#include "evovox/geometry/layout_export.h"

#include <cctype>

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
