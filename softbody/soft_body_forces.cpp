// Internal forces of the soft body each step: gravity and actuation, the links (axial,
// shear, bending, torsion, with bond damping) and the floor (penalty contact, Coulomb friction).

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>

#include "evovox/materials/input_error.h"
#include "evovox/softbody/rotation.h"
#include "evovox/softbody/soft_body.h"
#include "link_frame.h"

namespace evovox::softbody {

using namespace rotation;

template <int Axis>
double SoftBody::add_link_forces(std::size_t begin, std::size_t end) {
  // Raw, non-aliasing views of the state: lets the compiler keep addresses in registers.
  const double* __restrict px = px_.data();
  const double* __restrict py = py_.data();
  const double* __restrict pz = pz_.data();
  const double* __restrict qw = qw_.data();
  const double* __restrict qx = qx_.data();
  const double* __restrict qy = qy_.data();
  const double* __restrict qz = qz_.data();
  const double* __restrict scale = scale_.data();
  double* __restrict fx = fx_.data();
  double* __restrict fy = fy_.data();
  double* __restrict fz = fz_.data();
  double* __restrict tx = tx_.data();
  double* __restrict ty = ty_.data();
  double* __restrict tz = tz_.data();
  const Link* __restrict links = links_.data();
  double max_strain = 0.0;
  const double half_l = 0.5 * voxel_size_m_;
  const double sixth_l2 = voxel_size_m_ * voxel_size_m_ / 6.0;
  for (std::size_t l = begin; l < end; ++l) {
    const Link& link = links[l];
    const std::uint32_t a = link.a;
    const std::uint32_t b = link.b;
    const LinkFrame<Axis> frame({qw[a], qx[a], qy[a], qz[a]}, {qw[b], qx[b], qy[b], qz[b]},
                                {px[b] - px[a], py[b] - py[a], pz[b] - pz[a]});
    const Vec3& d = frame.d;
    const Vec3& t = frame.t;
    const Vec3 dw{px[b] - px[a], py[b] - py[a], pz[b] - pz[a]};
    const double rest = 0.5 * (scale[a] + scale[b]) * voxel_size_m_;
    // |stretch - 1| = |x - rest| / rest; the division waits until the largest is known.
    const double excess = std::abs(d[0] - rest);
    if (excess > max_strain * rest) max_strain = excess / rest;

    // Euler-Bernoulli beam, node a at the origin, end rotations -t and t: the force on b and the
    // moment on a (local frame). The coupling terms 6EI/L^2 (theta_a + theta_b) vanish.
    // With I = L^4 / 12: 12 E I / L^3 = E L (the axial stiffness), 6 E I / L^2 = E L^2 / 2,
    // 2 E I / L = E L^3 / 6.
    const double coupling = link.axial * half_l;
    const double bending = link.axial * sixth_l2;
    const Vec3 force_b{-link.axial * (d[0] - rest), -link.axial * d[1], -link.axial * d[2]};
    Vec3 moment_a{2.0 * link.torsion * t[0], -coupling * d[2] + bending * t[1], coupling * d[1] + bending * t[2]};
    // b's moment from the same formulas would be (-2 G t_x, -c z - B t_y, c y - B t_z); they
    // balance only while b sits on the axis. The remainder of M_a + M_b + d x F_b = 0 (the moment
    // of the axial force about a deflected link) is shared equally, so the link conserves angular
    // momentum exactly and treats a and b alike.
    const Vec3 dxf = cross(d, force_b);
    const double rest_y = -0.5 * (-2.0 * coupling * d[2] + dxf[1]);
    const double rest_z = -0.5 * (2.0 * coupling * d[1] + dxf[2]);
    moment_a[0] += -0.5 * dxf[0];
    moment_a[1] += rest_y;
    moment_a[2] += rest_z;

    const Vec3 fb = frame.to_world_vector(force_b);
    const Vec3 ma = frame.to_world_vector(moment_a);
    // M_b = -M_a - d x F_b, in world coordinates.
    const Vec3 dxf_world = cross(dw, fb);

    fx[b] += fb[0];
    fy[b] += fb[1];
    fz[b] += fb[2];
    fx[a] -= fb[0];
    fy[a] -= fb[1];
    fz[a] -= fb[2];
    tx[a] += ma[0];
    ty[a] += ma[1];
    tz[a] += ma[2];
    tx[b] -= ma[0] + dxf_world[0];
    ty[b] -= ma[1] + dxf_world[1];
    tz[b] -= ma[2] + dxf_world[2];
  }
  return max_strain;
}

// Damping as its own implicit sub-step after the other forces (operator splitting): on the
// velocities the other forces produced, each link damps the relative motion of its voxels, less
// their common rotation (no deformation), with the voxel's own velocity taken at the new value
// (one Jacobi sweep). A rigid motion is left alone, and no pattern of motion can be amplified,
// so damping never limits the time step. (Balancing moments for the damping forces, which would
// keep angular momentum exactly, made this sub-step unstable and are left out: damping forces
// act only while the body deforms.)
// Expects vx_ ... wz_ to hold the velocities after the other forces and fx_ ... tz_ zeroed.
void SoftBody::apply_damping() {
  const double* __restrict px = px_.data();
  const double* __restrict py = py_.data();
  const double* __restrict pz = pz_.data();
  const double* __restrict vx = vx_.data();
  const double* __restrict vy = vy_.data();
  const double* __restrict vz = vz_.data();
  const double* __restrict wx = wx_.data();
  const double* __restrict wy = wy_.data();
  const double* __restrict wz = wz_.data();
  double* __restrict fx = fx_.data();
  double* __restrict fy = fy_.data();
  double* __restrict fz = fz_.data();
  double* __restrict tx = tx_.data();
  double* __restrict ty = ty_.data();
  double* __restrict tz = tz_.data();
  const std::size_t n = mass_.size();
  for (const Link& link : links_) {
    const std::uint32_t a = link.a;
    const std::uint32_t b = link.b;
    const Vec3 dw{px[b] - px[a], py[b] - py[a], pz[b] - pz[a]};
    const Vec3 wmid{0.5 * (wx[a] + wx[b]), 0.5 * (wy[a] + wy[b]), 0.5 * (wz[a] + wz[b])};
    const Vec3 spin = cross(wmid, dw);
    const double c = link.damping;
    const double cr = link.rot_damping;
    // Neighbour shares: b sees c (v_a + spin), a sees c (v_b - spin); -c v_self is implicit.
    fx[b] += c * (vx[a] + spin[0]);
    fy[b] += c * (vy[a] + spin[1]);
    fz[b] += c * (vz[a] + spin[2]);
    fx[a] += c * (vx[b] - spin[0]);
    fy[a] += c * (vy[b] - spin[1]);
    fz[a] += c * (vz[b] - spin[2]);
    tx[a] += cr * wx[b];
    ty[a] += cr * wy[b];
    tz[a] += cr * wz[b];
    tx[b] += cr * wx[a];
    ty[b] += cr * wy[a];
    tz[b] += cr * wz[a];
  }
  const double dt = dt_;
  for (std::size_t i = 0; i < n; ++i) {
    if (fixed_[i]) continue;
    const double relax = damping_relax_[i];
    mx_[i] = (mx_[i] + dt * fx_[i]) * relax;
    my_[i] = (my_[i] + dt * fy_[i]) * relax;
    mz_[i] = (mz_[i] + dt * fz_[i]) * relax;
    if (stuck_[i]) mx_[i] = my_[i] = 0.0;  // static friction holds it
    const double rot_relax = rot_damping_relax_[i];
    lx_[i] = (lx_[i] + dt * tx_[i]) * rot_relax;
    ly_[i] = (ly_[i] + dt * ty_[i]) * rot_relax;
    lz_[i] = (lz_[i] + dt * tz_[i]) * rot_relax;
  }
}

void SoftBody::add_floor_forces(std::size_t i) {
  const double penetration = 0.5 * scale_[i] * voxel_size_m_ - pz_[i];
  stuck_[i] = 0;
  if (penetration <= 0.0) {
    in_contact_[i] = 0;
    sliding_[i] = 0;
    return;
  }
  max_strain_seen_ = std::max(max_strain_seen_, penetration / voxel_size_m_);
  const double vz = mz_[i] / mass_[i];
  const double normal = std::max(0.0, floor_stiffness_[i] * penetration - floor_damping_[i] * vz);
  fz_[i] += normal;
  const double vx = mx_[i] / mass_[i];
  const double vy = my_[i] / mass_[i];
  const double speed = std::sqrt(vx * vx + vy * vy);
  if (!in_contact_[i]) {
    in_contact_[i] = 1;
    sliding_[i] = speed > 0.0 ? 1 : 0;  // arriving with a tangential speed: it slides first
  }
  const double ft = std::sqrt(fx_[i] * fx_[i] + fy_[i] * fy_[i]);
  const double holding = material_[i].static_friction * normal;
  const double kinetic = material_[i].kinetic_friction * normal;
  if (!sliding_[i]) {
    if (ft <= holding) {  // static friction holds: no tangential motion
      fx_[i] = fy_[i] = 0.0;
      mx_[i] = my_[i] = 0.0;
      stuck_[i] = 1;
      return;
    }
    sliding_[i] = 1;
  }
  if (speed > 0.0) {
    // Kinetic friction opposes the sliding; if it would reverse the motion within this step
    // and the other forces cannot overcome static friction, the voxel sticks.
    if (speed * mass_[i] <= kinetic * dt_ && ft <= holding) {
      fx_[i] = fy_[i] = 0.0;
      mx_[i] = my_[i] = 0.0;
      sliding_[i] = 0;
      stuck_[i] = 1;
      return;
    }
    fx_[i] -= kinetic * vx / speed;
    fy_[i] -= kinetic * vy / speed;
  } else if (ft > 0.0) {
    fx_[i] -= kinetic * fx_[i] / ft;
    fy_[i] -= kinetic * fy_[i] / ft;
  }
}

void SoftBody::set_actuation_strains(const std::vector<double>& strains) {
  if (!options_.driven_strain_amplitude) {
    throw InputError("set_actuation_strains: the body's muscles follow the temperature (set driven_strain_amplitude)");
  }
  if (strains.size() != driven_strain_.size()) {
    throw InputError("set_actuation_strains: " + std::to_string(strains.size()) + " strains for " +
                     std::to_string(driven_strain_.size()) + " voxels");
  }
  for (std::size_t i = 0; i < strains.size(); ++i) {
    driven_strain_[i] = std::clamp(strains[i], -actuation_amplitude_[i], actuation_amplitude_[i]);
  }
}

void SoftBody::update_rest_sizes(bool actuate) {
  if (!actuate) return;  // rest sizes stay where the last actuated step left them
  const std::size_t n = mass_.size();
  if (options_.driven_strain_amplitude) {
    for (std::size_t i = 0; i < n; ++i) scale_[i] = std::max(options_.min_rest_scale, 1.0 + driven_strain_[i]);
    return;
  }
  if (!options_.temperature_varies) {  // VoxCad with VaryTempEnabled off: T held at T_base + A
    for (std::size_t i = 0; i < n; ++i) scale_[i] = std::max(options_.min_rest_scale, 1.0 + actuation_amplitude_[i]);
    return;
  }
  // One sine per distinct phase (a handful of materials, unless voxels carry their own).
  const double clock = options_.clock_from_zero ? time_s_ : actuation_time_s_;
  const double omega_t = 2.0 * std::numbers::pi * options_.actuation_frequency_hz * clock;
  for (std::size_t k = 0; k < phases_.size(); ++k) phase_sine_[k] = std::sin(omega_t + phases_[k]);
  for (std::size_t i = 0; i < n; ++i) {
    const double strain = actuation_amplitude_[i] * phase_sine_[phase_index_[i]];
    scale_[i] = std::max(options_.min_rest_scale, 1.0 + strain);
  }
}

void SoftBody::compute_forces(bool actuate) {
  const std::size_t n = mass_.size();
  const double g = options_.gravity_m_per_s2;
  for (std::size_t i = 0; i < n; ++i) {
    // Global damping is part of the implicit diagonal (integrate()).
    fx_[i] = ex_[i];
    fy_[i] = ey_[i];
    fz_[i] = ez_[i] - mass_[i] * g;
    tx_[i] = ty_[i] = tz_[i] = 0.0;
  }
  update_rest_sizes(actuate);
  // Links are sorted by axis, so each block runs with its local frame fixed at compile time.
  max_strain_seen_ = std::max({add_link_forces<0>(axis_begin_[0], axis_begin_[1]),
                               add_link_forces<1>(axis_begin_[1], axis_begin_[2]),
                               add_link_forces<2>(axis_begin_[2], axis_begin_[3])});
  if (options_.self_collision || !obstacle_x_.empty()) add_collision_forces();
  if (options_.floor) {
    for (std::size_t i = 0; i < n; ++i) add_floor_forces(i);
  }
}

}  // namespace evovox::softbody
