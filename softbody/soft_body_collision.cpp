// Contact between voxels and with obstacle spheres: a broad phase on a grid of cells, then
// penalty springs with collision damping.

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>

#include "evovox/materials/input_error.h"
#include "evovox/softbody/rotation.h"
#include "evovox/softbody/soft_body.h"
#include "moduli.h"

namespace evovox::softbody {

using namespace rotation;

void SoftBody::add_obstacle(const Obstacle& obstacle) {
  if (!(obstacle.youngs_modulus_pa > 0.0) || !std::isfinite(obstacle.youngs_modulus_pa)) {
    throw InputError("obstacle: youngs_modulus_pa must be > 0");
  }
  const GridSize g = obstacle.layout.size();
  const double h = obstacle.layout.voxel_size_m();
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        if (obstacle.layout.at(x, y, z) == kEmptyVoxel) continue;
        obstacle_x_.push_back(obstacle.origin_m[0] + (x + 0.5) * h);
        obstacle_y_.push_back(obstacle.origin_m[1] + (y + 0.5) * h);
        obstacle_z_.push_back(obstacle.origin_m[2] + (z + 0.5) * h);
        obstacle_e_.push_back(obstacle.youngs_modulus_pa);
      }
}

// One overlapping pair: voxel i against a sphere at (ox, oy, oz) moving at (ovx, ovy, ovz); when
// j_is_voxel the equal and opposite force goes to voxel j.
void SoftBody::add_contact(std::size_t i, double ox, double oy, double oz, double ovx, double ovy, double ovz,
                           double e_other, double m_other, std::size_t j, bool j_is_voxel) {
  const double L = voxel_size_m_;
  const double dx = px_[i] - ox, dy = py_[i] - oy, dz = pz_[i] - oz;
  const double d2 = dx * dx + dy * dy + dz * dz;
  if (d2 >= L * L || d2 == 0.0) return;
  const double d = std::sqrt(d2);
  const double nx = dx / d, ny = dy / d, nz = dz / d;
  const double k = series(material_[i].youngs_modulus_pa, e_other) * L;
  const double m = m_other > 0.0 ? mass_[i] * m_other / (mass_[i] + m_other) : mass_[i];
  const double c = 2.0 * options_.collision_damping_ratio * std::sqrt(m * k);
  const double vn = (mx_[i] * inv_mass_[i] - ovx) * nx + (my_[i] * inv_mass_[i] - ovy) * ny + (mz_[i] * inv_mass_[i] - ovz) * nz;
  const double push = std::max(0.0, k * (L - d) - c * vn);  // spheres only push
  fx_[i] += push * nx;
  fy_[i] += push * ny;
  fz_[i] += push * nz;
  if (j_is_voxel) {
    fx_[j] -= push * nx;
    fy_[j] -= push * ny;
    fz_[j] -= push * nz;
  }
  max_strain_seen_ = std::max(max_strain_seen_, (L - d) / L);
}

void SoftBody::add_collision_forces() {
  // Broad phase: entries sorted by the cell of side L they fall in; a sphere can only touch
  // spheres in its own or the 26 surrounding cells.
  const double L = voxel_size_m_;
  const auto cell_of = [L](double x) { return static_cast<std::int64_t>(std::floor(x / L)); };
  const auto key = [](std::int64_t cx, std::int64_t cy, std::int64_t cz) {
    constexpr std::int64_t kSpan = 1 << 20;  // cells per axis before keys wrap: far beyond any robot
    return ((cz + kSpan / 2) * kSpan + (cy + kSpan / 2)) * kSpan + (cx + kSpan / 2);
  };
  const std::size_t voxels = options_.self_collision ? surface_.size() : 0;
  cells_.clear();
  for (std::size_t e = 0; e < voxels; ++e) {
    const std::uint32_t i = surface_[e];
    cells_.push_back({key(cell_of(px_[i]), cell_of(py_[i]), cell_of(pz_[i])), static_cast<std::uint32_t>(e)});
  }
  for (std::size_t o = 0; o < obstacle_x_.size(); ++o) {
    cells_.push_back({key(cell_of(obstacle_x_[o]), cell_of(obstacle_y_[o]), cell_of(obstacle_z_[o])),
                      static_cast<std::uint32_t>(voxels + o)});
  }
  std::sort(cells_.begin(), cells_.end());
  // Every robot voxel that can collide: the surface voxels with self-collision on, otherwise all
  // voxels against obstacles only.
  const std::size_t candidates = options_.self_collision ? surface_.size() : mass_.size();
  for (std::size_t e = 0; e < candidates; ++e) {
    const std::size_t i = options_.self_collision ? surface_[e] : e;
    const std::int64_t cx = cell_of(px_[i]), cy = cell_of(py_[i]), cz = cell_of(pz_[i]);
    for (std::int64_t oz = -1; oz <= 1; ++oz)
      for (std::int64_t oy = -1; oy <= 1; ++oy)
        for (std::int64_t ox = -1; ox <= 1; ++ox) {
          const std::int64_t k = key(cx + ox, cy + oy, cz + oz);
          auto it = std::lower_bound(cells_.begin(), cells_.end(), std::pair<std::int64_t, std::uint32_t>{k, 0});
          for (; it != cells_.end() && it->first == k; ++it) {
            const std::size_t entry = it->second;
            if (entry < voxels) {
              const std::size_t j = surface_[entry];
              if (j <= i) continue;  // each pair once
              const auto& gi = grid_[i];
              const auto& gj = grid_[j];
              if (std::abs(gi[0] - gj[0]) <= 1 && std::abs(gi[1] - gj[1]) <= 1 && std::abs(gi[2] - gj[2]) <= 1) continue;
              add_contact(i, px_[j], py_[j], pz_[j], mx_[j] * inv_mass_[j], my_[j] * inv_mass_[j], mz_[j] * inv_mass_[j],
                          material_[j].youngs_modulus_pa, mass_[j], j, true);
            } else {
              const std::size_t o = entry - voxels;
              add_contact(i, obstacle_x_[o], obstacle_y_[o], obstacle_z_[o], 0.0, 0.0, 0.0, obstacle_e_[o], 0.0, 0, false);
            }
          }
        }
  }
}

}  // namespace evovox::softbody
