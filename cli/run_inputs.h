#pragma once
// Inputs several commands read the same way: a run's checkpoint, and a voxel layout that may
// come as a layout JSON or as a VoxCad file with its own palette and environment.

#include <filesystem>
#include <optional>
#include <string>

#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"
#include "evovox/materials/vxa.h"
#include "evovox/core/evolution.h"

namespace evovox::cli {

// Restores `evolution` from `checkpoint` if it exists. Throws InputError naming the file when it
// is not valid JSON (the engine's restore() names fields it rejects).
void restore_checkpoint(core::Evolution& evolution, const std::filesystem::path& checkpoint, bool quiet);

struct LoadedLayout {
  VoxelLayout layout;
  MaterialLibrary library;
  std::optional<VxaEnvironment> environment;  // from a .vxa file
};

// A layout JSON or a .vxa/.vxc file. The library the file records (a layout's "materials", a
// VoxCad palette) is used unless `override_materials` is set; then, or when a layout records
// none, `materials` (a built-in name or file).
LoadedLayout load_layout_or_vxa(const std::string& path, const std::string& materials, bool override_materials);

}  // namespace evovox::cli
