#include "evovox/softbody/robot.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "evovox/materials/input_error.h"

namespace evovox::softbody {

bool RobotRules::IsValid(std::string* error) const {
  if (!(min_fill_fraction >= 0.0 && min_fill_fraction <= 1.0) ||
      !(min_muscle_fraction >= 0.0 && min_muscle_fraction <= 1.0) ||
      !(min_muscle_grid_fraction >= 0.0 && min_muscle_grid_fraction <= 1.0)) {
    if (error) *error = "min_fill_fraction, min_muscle_fraction and min_muscle_grid_fraction must lie in [0, 1]";
    return false;
  }
  return true;
}

bool is_actuated(const Material& material) { return material.thermal_expansion_per_k != 0.0; }

MaterialRoles material_roles(const MaterialLibrary& library) {
  MaterialRoles roles;
  for (std::size_t m = 1; m <= library.size(); ++m) {
    (is_actuated(library.at(m)) ? roles.actuated : roles.passive).push_back(static_cast<MaterialIndex>(m));
  }
  return roles;
}

RobotBody build_robot(const VoxelLayout& phenotype, const MaterialLibrary& library, const RobotRules& rules) {
  std::string error;
  if (!rules.IsValid(&error)) throw InputError("robot rules: " + error);
  if (phenotype.max_material_index() > library.size()) {
    throw InputError("the robot uses material " + std::to_string(phenotype.max_material_index()) + " but library '" +
                     library.name() + "' has " + std::to_string(library.size()));
  }
  const GridSize g = phenotype.size();
  // Label face-connected patches; keep the largest, breaking ties by the distance of the
  // patch's centroid from the grid centre, then by the lowest voxel index (deterministic).
  std::vector<int> label(g.count(), -1);
  std::vector<std::size_t> stack;
  int best = -1;
  std::size_t best_size = 0;
  double best_distance = std::numeric_limits<double>::infinity();
  int patches = 0;
  const double cx = 0.5 * g.nx, cy = 0.5 * g.ny, cz = 0.5 * g.nz;
  for (std::size_t start = 0; start < g.count(); ++start) {
    if (phenotype.materials()[start] == kEmptyVoxel || label[start] >= 0) continue;
    const int id = patches++;
    std::size_t size = 0;
    double sx = 0, sy = 0, sz = 0;
    label[start] = id;
    stack.assign(1, start);
    while (!stack.empty()) {
      const std::size_t v = stack.back();
      stack.pop_back();
      const int x = static_cast<int>(v % static_cast<std::size_t>(g.nx));
      const int y = static_cast<int>((v / static_cast<std::size_t>(g.nx)) % static_cast<std::size_t>(g.ny));
      const int z = static_cast<int>(v / (static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny)));
      ++size;
      sx += x + 0.5;
      sy += y + 0.5;
      sz += z + 0.5;
      const int neighbours[6][3] = {{x - 1, y, z}, {x + 1, y, z}, {x, y - 1, z}, {x, y + 1, z}, {x, y, z - 1}, {x, y, z + 1}};
      for (const auto& n : neighbours) {
        if (!phenotype.contains(n[0], n[1], n[2])) continue;
        const std::size_t w = phenotype.linear_index(n[0], n[1], n[2]);
        if (phenotype.materials()[w] == kEmptyVoxel || label[w] >= 0) continue;
        label[w] = id;
        stack.push_back(w);
      }
    }
    const double distance = std::hypot(sx / size - cx, sy / size - cy, sz / size - cz);
    if (size > best_size || (size == best_size && distance < best_distance - 1e-12)) {
      best = id;
      best_size = size;
      best_distance = distance;
    }
  }

  if (rules.keep_patch_of) {
    const auto& [kx, ky, kz] = *rules.keep_patch_of;
    if (!phenotype.contains(kx, ky, kz)) {
      throw InputError("robot rules: the kept cell (" + std::to_string(kx) + ", " + std::to_string(ky) + ", " +
                       std::to_string(kz) + ") is outside the " + std::to_string(g.nx) + "x" + std::to_string(g.ny) + "x" +
                       std::to_string(g.nz) + " grid");
    }
    best = label[phenotype.linear_index(kx, ky, kz)];
    best_size = static_cast<std::size_t>(std::count(label.begin(), label.end(), best));
    if (best < 0) best_size = 0;
  }
  RobotBody robot;
  robot.body = VoxelLayout(g, phenotype.voxel_size_m());
  for (std::size_t v = 0; v < g.count(); ++v) {
    if (best >= 0 && label[v] == best) robot.body.materials()[v] = phenotype.materials()[v];
  }
  robot.voxels = best_size;
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        const MaterialIndex m = robot.body.at(x, y, z);
        if (m == kEmptyVoxel) continue;
        if (is_actuated(library.at(m))) ++robot.actuated_voxels;
        if (x + 1 < g.nx && robot.body.at(x + 1, y, z) != kEmptyVoxel) ++robot.links;
        if (y + 1 < g.ny && robot.body.at(x, y + 1, z) != kEmptyVoxel) ++robot.links;
        if (z + 1 < g.nz && robot.body.at(x, y, z + 1) != kEmptyVoxel) ++robot.links;
      }
  if (robot.voxels == 0) {
    robot.reason = "no voxel";
  } else if (static_cast<double>(robot.voxels) < rules.min_fill_fraction * static_cast<double>(g.count())) {
    robot.reason = "fills " + std::to_string(robot.voxels) + " of " + std::to_string(g.count()) +
                   " voxels, below the minimum fill fraction";
  } else if (static_cast<double>(robot.actuated_voxels) < rules.min_muscle_fraction * static_cast<double>(robot.voxels)) {
    robot.reason = "has " + std::to_string(robot.actuated_voxels) + " actuated voxels, below the minimum muscle fraction";
  } else if (static_cast<double>(robot.actuated_voxels) < rules.min_muscle_grid_fraction * static_cast<double>(g.count())) {
    robot.reason = "has " + std::to_string(robot.actuated_voxels) + " actuated voxels of a grid of " +
                   std::to_string(g.count()) + ", below the minimum muscle fraction of the grid";
  } else {
    robot.valid = true;
    robot.reason = "ok";
  }
  return robot;
}

double relative_simulation_cost(const VoxelLayout& phenotype, const MaterialLibrary& library) {
  double stiffest = 0.0;  // largest E / rho among the materials used: 1 / step^2
  std::size_t voxels = 0;
  std::vector<char> used(library.size() + 1, 0);
  for (const MaterialIndex m : phenotype.materials()) {
    if (m == kEmptyVoxel || m > library.size()) continue;
    ++voxels;
    used[m] = 1;
  }
  for (std::size_t m = 1; m <= library.size(); ++m) {
    if (!used[m]) continue;
    const Material& material = library.at(m);
    stiffest = std::max(stiffest, material.youngs_modulus_pa / material.density_kg_per_m3);
  }
  return static_cast<double>(voxels) * std::sqrt(stiffest);
}

}  // namespace evovox::softbody
