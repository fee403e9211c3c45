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
  // The obstacles' cells, sorted once: they never move.
  obstacle_cells_.clear();
  for (std::size_t o = 0; o < obstacle_x_.size(); ++o) {
    obstacle_cells_.push_back({cell_key(obstacle_x_[o], obstacle_y_[o], obstacle_z_[o]), static_cast<std::uint32_t>(o)});
  }
  std::sort(obstacle_cells_.begin(), obstacle_cells_.end());
}

std::int64_t SoftBody::cell_key(double x, double y, double z) const {
  // Cells of side L: a sphere can only touch spheres in its own or the 26 surrounding cells.
  const double L = voxel_size_m_;
  return cell_key_of(static_cast<std::int64_t>(std::floor(x / L)), static_cast<std::int64_t>(std::floor(y / L)),
                     static_cast<std::int64_t>(std::floor(z / L)));
}

std::int64_t SoftBody::cell_key_of(std::int64_t cx, std::int64_t cy, std::int64_t cz) {
  constexpr std::int64_t kSpan = 1 << 20;  // cells per axis before keys wrap: far beyond any robot
  return ((cz + kSpan / 2) * kSpan + (cy + kSpan / 2)) * kSpan + (cx + kSpan / 2);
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
  if (!j_is_voxel && push > 0.0) {
    // Kinetic Coulomb friction against an obstacle (chapter 3's cage walls), mu_k of the robot's
    // voxel times the normal force, opposing the sliding velocity; never more than stops the
    // sliding within the step, so it cannot reverse it.
    const double vx = mx_[i] * inv_mass_[i] - ovx - vn * nx, vy = my_[i] * inv_mass_[i] - ovy - vn * ny,
                 vz = mz_[i] * inv_mass_[i] - ovz - vn * nz;
    const double slide = std::sqrt(vx * vx + vy * vy + vz * vz);
    if (slide > 0.0) {
      const double f = std::min(material_[i].kinetic_friction * push, mass_[i] * slide / dt_);
      fx_[i] -= f * vx / slide;
      fy_[i] -= f * vy / slide;
      fz_[i] -= f * vz / slide;
    }
  }
  if (j_is_voxel) {
    fx_[j] -= push * nx;
    fy_[j] -= push * ny;
    fz_[j] -= push * nz;
  }
  max_strain_seen_ = std::max(max_strain_seen_, (L - d) / L);
}

void SoftBody::add_collision_forces() {
  // Self-collision: the surface voxels, sorted by cell every step, each pair once; voxels that
  // are grid neighbours (face, edge or corner) never collide (their links hold them).
  if (options_.self_collision) {
    cells_.clear();
    for (std::size_t e = 0; e < surface_.size(); ++e) {
      const std::uint32_t i = surface_[e];
      cells_.push_back({cell_key(px_[i], py_[i], pz_[i]), static_cast<std::uint32_t>(e)});
    }
    std::sort(cells_.begin(), cells_.end());
    const double L = voxel_size_m_;
    for (std::size_t e = 0; e < surface_.size(); ++e) {
      const std::size_t i = surface_[e];
      const auto cx = static_cast<std::int64_t>(std::floor(px_[i] / L)), cy = static_cast<std::int64_t>(std::floor(py_[i] / L)),
                 cz = static_cast<std::int64_t>(std::floor(pz_[i] / L));
      for (std::int64_t oz = -1; oz <= 1; ++oz)
        for (std::int64_t oy = -1; oy <= 1; ++oy)
          for (std::int64_t ox = -1; ox <= 1; ++ox) {
            const std::int64_t k = cell_key_of(cx + ox, cy + oy, cz + oz);
            auto it = std::lower_bound(cells_.begin(), cells_.end(), std::pair<std::int64_t, std::uint32_t>{k, 0});
            for (; it != cells_.end() && it->first == k; ++it) {
              const std::size_t j = surface_[it->second];
              if (j <= i) continue;  // each pair once
              const auto& gi = grid_[i];
              const auto& gj = grid_[j];
              if (std::abs(gi[0] - gj[0]) <= 1 && std::abs(gi[1] - gj[1]) <= 1 && std::abs(gi[2] - gj[2]) <= 1) continue;
              add_contact(i, px_[j], py_[j], pz_[j], mx_[j] * inv_mass_[j], my_[j] * inv_mass_[j], mz_[j] * inv_mass_[j],
                          material_[j].youngs_modulus_pa, mass_[j], j, true);
            }
          }
    }
  }
  // Obstacles: every robot voxel, not only the surface (chapter 3: a voxel must never pass
  // through a wall), against the obstacle spheres in the 27 cells around it.
  if (obstacle_cells_.empty()) return;
  const double L = voxel_size_m_;
  for (std::size_t i = 0; i < mass_.size(); ++i) {
    const auto cx = static_cast<std::int64_t>(std::floor(px_[i] / L)), cy = static_cast<std::int64_t>(std::floor(py_[i] / L)),
               cz = static_cast<std::int64_t>(std::floor(pz_[i] / L));
    for (std::int64_t oz = -1; oz <= 1; ++oz)
      for (std::int64_t oy = -1; oy <= 1; ++oy) {
        // The three cells along x are consecutive keys: one search finds the first of them.
        const std::int64_t first = cell_key_of(cx - 1, cy + oy, cz + oz);
        auto it = std::lower_bound(obstacle_cells_.begin(), obstacle_cells_.end(),
                                   std::pair<std::int64_t, std::uint32_t>{first, 0});
        for (; it != obstacle_cells_.end() && it->first <= first + 2; ++it) {
          const std::size_t o = it->second;
          add_contact(i, obstacle_x_[o], obstacle_y_[o], obstacle_z_[o], 0.0, 0.0, 0.0, obstacle_e_[o], 0.0, 0, false);
        }
      }
  }
}

}  // namespace evovox::softbody
