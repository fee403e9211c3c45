#include "evovox/materials/grading.h"

#include <nlohmann/json.hpp>

#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"

namespace evovox {

std::size_t Grading::mixed_count(const VoxelLayout& layout) const {
  std::size_t mixed = 0;
  for (std::size_t v = 0; v < fractions.size(); ++v) {
    const MaterialIndex m = layout.materials()[v];
    if (m != kEmptyVoxel && m != to && fractions[v] > 0.0 && fractions[v] < 1.0) ++mixed;
  }
  return mixed;
}

std::size_t Grading::graded_count(const VoxelLayout& layout) const {
  std::size_t graded = 0;
  for (std::size_t v = 0; v < fractions.size(); ++v) {
    const MaterialIndex m = layout.materials()[v];
    if (m != kEmptyVoxel && m != to && fractions[v] > 0.0) ++graded;
  }
  return graded;
}

std::string Grading::to_json_text() const { return nlohmann::json{{"to", to}, {"fractions", fractions}}.dump(); }

std::optional<Grading> load_part_grading(const std::filesystem::path& path, const VoxelLayout& layout,
                                         std::size_t library_size) {
  if (path.extension() != ".json") return std::nullopt;
  std::optional<Grading> grading = load_grading(path, layout, library_size);
  if (grading && grading->graded_count(layout) == 0) grading.reset();  // every fraction 0: the layout itself
  return grading;
}

void refuse_graded_layout(const std::filesystem::path& path, const VoxelLayout& layout, std::size_t library_size,
                          const std::string& why) {
  const std::optional<Grading> grading = load_part_grading(path, layout, library_size);
  if (!grading) return;
  throw InputError(path.string() + ": field 'grading' grades " + std::to_string(grading->graded_count(layout)) +
                   " voxels, and " + why + " (read as its voxels' own materials it would be another part)");
}

std::optional<Grading> grading_from_json_text(const std::string& text, const std::string& origin,
                                              const VoxelLayout& layout, std::size_t library_size) {
  const nlohmann::json doc = parse_json_text(text, origin);
  if (!doc.is_object() || !doc.contains("grading")) return std::nullopt;
  const nlohmann::json& g = doc["grading"];
  if (!g.is_object() || !g.contains("to") || !g.contains("fractions")) {
    throw InputError(origin + ": field 'grading' must be an object with 'to' (a material index) and 'fractions'");
  }
  Grading grading;
  grading.to = static_cast<MaterialIndex>(
      json_int(g["to"], origin + ": field 'grading/to'", 1, static_cast<int>(library_size)));
  const nlohmann::json& f = g["fractions"];
  const std::size_t n = layout.size().count();
  if (!f.is_array() || f.size() != n) {
    throw InputError(origin + ": field 'grading/fractions' must be an array of " + std::to_string(n) +
                     " numbers (one per grid voxel, x fastest, then y, then z)");
  }
  grading.fractions.resize(n);
  for (std::size_t v = 0; v < n; ++v) {
    const std::string where = origin + ": field 'grading/fractions/" + std::to_string(v) + "'";
    grading.fractions[v] = json_number(f[v], where, 0.0, 1.0);
    if (layout.materials()[v] == kEmptyVoxel && grading.fractions[v] != 0.0) {
      throw InputError(where + " = " + std::to_string(grading.fractions[v]) +
                       " belongs to an empty voxel (allowed: 0; an empty voxel holds no material to mix)");
    }
  }
  return grading;
}

std::optional<Grading> load_grading(const std::filesystem::path& path, const VoxelLayout& layout,
                                    std::size_t library_size) {
  return grading_from_json_text(read_text_file(path), path.string(), layout, library_size);
}

std::string graded_layout_json_text(const VoxelLayout& layout, const Grading& grading) {
  // The layout's own text (rows that look like the part), then the grading on one line.
  return layout.to_json_text_with({{"grading", grading.to_json_text()}});
}

}  // namespace evovox
