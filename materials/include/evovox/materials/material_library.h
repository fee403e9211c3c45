#pragma once
// A named, ordered set of materials, loaded from JSON (data/materials/*.json).
//
// Layouts refer to materials by 1-based index into the library: index 0 is an empty voxel.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "evovox/materials/material.h"

namespace evovox {

class MaterialLibrary {
 public:
  MaterialLibrary() = default;
  // Validates every material (see validate_material) and the uniqueness of names;
  // throws InputError naming `origin` (a file name or "<built-in NAME>").
  MaterialLibrary(std::string name, std::string description, std::vector<Material> materials,
                  const std::string& origin = "<in memory>");

  const std::string& name() const { return name_; }
  const std::string& description() const { return description_; }
  std::size_t size() const { return materials_.size(); }
  const std::vector<Material>& materials() const { return materials_; }

  // `index` is 1-based, as in layouts.
  const Material& at(std::size_t index) const;
  // 1-based index of the material called `material_name`, if present.
  std::optional<std::size_t> find(std::string_view material_name) const;
  // 1-based indices ordered from the most compliant to the stiffest material.
  std::vector<std::size_t> indices_by_stiffness() const;

  // Parses a library from JSON text. `origin` names the source in error messages.
  static MaterialLibrary from_json_text(const std::string& text, const std::string& origin);
  static MaterialLibrary load_file(const std::filesystem::path& path);
  // The libraries shipped in data/materials/, compiled into the program.
  static std::vector<std::string> builtin_names();
  static MaterialLibrary builtin(std::string_view name);
  // NAME of a built-in library, or a path to a JSON file.
  static MaterialLibrary load(const std::string& name_or_path);

  std::string to_json_text() const;
  // Whether this is one of the built-in libraries, unchanged (then its name says it all).
  bool is_builtin() const;

 private:
  std::string name_;
  std::string description_;
  std::vector<Material> materials_;
};

// Throws InputError naming origin, material and field unless E > 0, -1 < nu < 0.5, rho > 0,
// friction coefficients >= 0 and the name is non-empty.
void validate_material(const Material& material, const std::string& origin);

}  // namespace evovox
