#pragma once
// From an evolved phenotype to a robot: only the largest face-connected patch of voxels becomes
// the body (the most central one where sizes tie, as in chapter 2), checked against validity
// rules.

#include <array>
#include <optional>
#include <string>

#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::softbody {

struct RobotRules {
  // Fraction of the design grid the body must fill (0: any body with a voxel).
  double min_fill_fraction = 0.0;
  // Fraction of the body's voxels that must be actuated (materials with a non-zero CTE); a body
  // without muscle cannot move by itself, so by default one muscle voxel is required.
  double min_muscle_fraction = 1e-9;
  // Fraction of the design grid that must be actuated: chapters 5-6 refuse robots that employ
  // "less than 5% of the available voxels as actuated muscle cells" (5.3.3), a count of the grid,
  // not of the body (0: no such rule).
  double min_muscle_grid_fraction = 0.0;
  // Keep the patch holding this grid cell (x, y, z) instead of the largest: chapter 4's pacemaker
  // is part of every robot. A phenotype with the cell empty has no body. Unset: the largest.
  std::optional<std::array<int, 3>> keep_patch_of;

  bool IsValid(std::string* error) const;
};

struct RobotBody {
  VoxelLayout body;        // the phenotype's grid, holding only the kept patch
  bool valid = false;
  std::string reason;      // why not valid, or "ok"
  std::size_t voxels = 0;
  std::size_t actuated_voxels = 0;
  std::size_t links = 0;   // adjoining faces between body voxels
};

// A material actuates when it has a thermal expansion: the actuation signal drives its rest size.
bool is_actuated(const Material& material);

// The library's materials by role, each in library order (1-based indices).
struct MaterialRoles {
  std::vector<MaterialIndex> passive;   // tissue, bone
  std::vector<MaterialIndex> actuated;  // muscle
};
MaterialRoles material_roles(const MaterialLibrary& library);

// What simulating `phenotype` for a given time costs, relatively: its voxels times the inverse
// time step of its stiffest, lightest material (sqrt of the largest E / density); a stiff voxel
// makes a robot about ten times as costly. For Task::relative_cost.
double relative_simulation_cost(const VoxelLayout& phenotype, const MaterialLibrary& library);

// Throws InputError when the phenotype uses materials the library lacks.
RobotBody build_robot(const VoxelLayout& phenotype, const MaterialLibrary& library, const RobotRules& rules = {});

}  // namespace evovox::softbody
