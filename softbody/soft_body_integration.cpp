// Time integration of the soft body: symplectic Euler on momenta and positions, with the
// damping treated implicitly on each voxel's own velocity.

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>

#include "evovox/materials/input_error.h"
#include "evovox/softbody/rotation.h"
#include "evovox/softbody/soft_body.h"

namespace evovox::softbody {

using namespace rotation;

void SoftBody::integrate() {
  const std::size_t n = mass_.size();
  const double dt = dt_;
  for (std::size_t i = 0; i < n; ++i) {
    if (fixed_[i]) continue;
    mx_[i] += fx_[i] * dt;
    my_[i] += fy_[i] * dt;
    mz_[i] += fz_[i] * dt;
    lx_[i] += tx_[i] * dt;
    ly_[i] += ty_[i] * dt;
    lz_[i] += tz_[i] * dt;
  }
  for (std::size_t i = 0; i < n; ++i) {  // velocities for the damping sub-step
    vx_[i] = mx_[i] * inv_mass_[i];
    vy_[i] = my_[i] * inv_mass_[i];
    vz_[i] = mz_[i] * inv_mass_[i];
    wx_[i] = lx_[i] * inv_inertia_[i];
    wy_[i] = ly_[i] * inv_inertia_[i];
    wz_[i] = lz_[i] * inv_inertia_[i];
    fx_[i] = fy_[i] = fz_[i] = 0.0;  // reused: neighbour shares of the damping
    tx_[i] = ty_[i] = tz_[i] = 0.0;
  }
  apply_damping();
  double check = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (fixed_[i]) continue;
    const double step_m = inv_mass_[i] * dt;
    px_[i] += mx_[i] * step_m;
    py_[i] += my_[i] * step_m;
    pz_[i] += mz_[i] * step_m;
    const double hw = 0.5 * dt * inv_inertia_[i];
    rotation::advance_orientation(qw_[i], qx_[i], qy_[i], qz_[i], lx_[i] * hw, ly_[i] * hw, lz_[i] * hw);
    check += px_[i] + py_[i] + pz_[i] + lx_[i] + ly_[i] + lz_[i];
  }
  if (!std::isfinite(check)) diverge("a position or angular momentum became non-finite");
}

}  // namespace evovox::softbody
