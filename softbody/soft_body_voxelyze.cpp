// One step of the Voxelyze models (PhysicsModel::kVoxelyze and kVoxelyzeCorrected): Voxelyze's
// terms, read in its source and written here in evovox's own data layout and link frame. Where
// the two differ in form (evovox measures a link in the frame halfway between its voxels,
// Voxelyze in the negative voxel's frame), the forces are the same to first order in the link's
// rotation: the damping terms below are Voxelyze's, transformed to the mid frame.

#include <algorithm>
#include <cassert>
#include <cmath>

#include "evovox/softbody/rotation.h"
#include "evovox/softbody/soft_body.h"
#include "link_frame.h"

namespace evovox::softbody {

using namespace rotation;

// Each voxel's strain along x, y and z from its links' strains of the last step (Voxelyze's
// CVX_Voxel::strain with the Poisson option): the mean of the two links on an axis, or the one
// link's strain; an axis without two links (and not held by a clamp or an external force) is
// free, and takes the strain (1 + sum of the constrained axes' strains)^-nu - 1. A link's strain
// is shared between its ends by the ratio of their moduli, as Voxelyze does. Voxels with nu = 0
// keep zero strains, so their links' areas stay L^2.
void SoftBody::update_poisson_strains() {
  const std::size_t n = mass_.size();
  for (std::size_t i = 0; i < n; ++i) {
    double* eps = &poisson_strain_[3 * i];
    const double nu = material_[i].poisson_ratio;
    if (nu == 0.0) {
      eps[0] = eps[1] = eps[2] = 0.0;
      continue;
    }
    const std::array<std::int32_t, 6>& slots = voxel_links_[i];
    const double external[3] = {ex_[i], ey_[i], ez_[i]};
    bool tension[3];
    for (int axis = 0; axis < 3; ++axis) {
      double sum = 0.0;
      int count = 0;
      // link_end_strain_: 2 per link, the negative end's share then the positive end's.
      if (const std::int32_t l = slots[2 * axis]; l >= 0) {  // this voxel is the link's negative end
        sum += link_end_strain_[2 * static_cast<std::size_t>(l)];
        ++count;
      }
      if (const std::int32_t l = slots[2 * axis + 1]; l >= 0) {  // the positive end
        sum += link_end_strain_[2 * static_cast<std::size_t>(l) + 1];
        ++count;
      }
      eps[axis] = count == 2 ? 0.5 * sum : sum;
      tension[axis] = count == 2 || (count == 1 && (fixed_[i] || external[axis] != 0.0));
    }
    if (tension[0] && tension[1] && tension[2]) continue;
    double constrained = 0.0;
    for (int axis = 0; axis < 3; ++axis) {
      if (tension[axis]) constrained += eps[axis];
    }
    // In single precision, as Voxelyze computes it: a third of the double's cost.
    const double free_strain =
        static_cast<double>(std::pow(static_cast<float>(1.0 + constrained), static_cast<float>(-nu))) - 1.0;
    for (int axis = 0; axis < 3; ++axis) {
      if (!tension[axis]) eps[axis] = free_strain;
    }
  }
}

template <int Axis>
double SoftBody::add_voxelyze_link_forces(std::size_t begin, std::size_t end) {
  const double* __restrict px = px_.data();
  const double* __restrict py = py_.data();
  const double* __restrict pz = pz_.data();
  const double* __restrict qw = qw_.data();
  const double* __restrict qx = qx_.data();
  const double* __restrict qy = qy_.data();
  const double* __restrict qz = qz_.data();
  const double* __restrict scale = scale_.data();
  const double* __restrict eps = poisson_strain_.data();
  double* __restrict fx = fx_.data();
  double* __restrict fy = fy_.data();
  double* __restrict fz = fz_.data();
  double* __restrict tx = tx_.data();
  double* __restrict ty = ty_.data();
  double* __restrict tz = tz_.data();
  double* __restrict end_strain = link_end_strain_.data();
  LinkDeformation* __restrict previous = link_previous_.data();
  const Link* __restrict links = links_.data();
  const double L = voxel_size_m_;
  const double area0 = L * L;
  const double half_l = 0.5 * L;
  const double sixth_l2 = L * L / 6.0;
  const double zeta = options_.bond_damping_ratio;
  // Voxelyze damps with the deformation's change since the last step over that step's length.
  const double rate = damping_rates_valid_ && zeta > 0.0 ? 1.0 / previous_dt_ : 0.0;
  constexpr int o1 = (Axis + 1) % 3, o2 = (Axis + 2) % 3;
  double max_strain = 0.0;
  for (std::size_t l = begin; l < end; ++l) {
    const Link& link = links[l];
    const std::uint32_t a = link.a;
    const std::uint32_t b = link.b;
    const LinkFrame<Axis> frame({qw[a], qx[a], qy[a], qz[a]}, {qw[b], qx[b], qy[b], qz[b]},
                                {px[b] - px[a], py[b] - py[a], pz[b] - pz[a]});
    const Vec3& d = frame.d;
    const Vec3& t = frame.t;
    const double rest = 0.5 * (scale[a] + scale[b]) * L;
    const double stretch = d[0] - rest;
    const double strain = stretch / rest;
    // Shared between the ends by the moduli's ratio r = E_b / E_a, as Voxelyze does:
    // 2 eps / (1 + r) at a, 2 eps r / (1 + r) at b.
    end_strain[2 * l] = strain * link.end_share_a;
    end_strain[2 * l + 1] = strain * link.end_share_b;
    max_strain = std::max(max_strain, std::abs(strain));

    // Axial force sigma A: the stress with Poisson's ratio (E_hat ((1 - nu) eps + nu (eps_t1 +
    // eps_t2)), the transverse strains the mean of the two voxels') on the current cross section
    // (nominal L^2 times (1 + eps_t1) (1 + eps_t2), the mean of the two voxels'). At nu = 0 this
    // is E eps L^2: with the rest length in the strain, an expanded voxel is softer.
    double axial_force;
    if (link.poisson_ratio == 0.0) {
      axial_force = link.youngs_modulus_pa * strain * area0;
    } else {
      const double* ea = eps + 3 * a;
      const double* eb = eps + 3 * b;
      const double transverse = 0.5 * (ea[o1] + ea[o2] + eb[o1] + eb[o2]);
      const double area = 0.5 * area0 * ((1.0 + ea[o1]) * (1.0 + ea[o2]) + (1.0 + eb[o1]) * (1.0 + eb[o2]));
      const double nu = link.poisson_ratio;
      axial_force = link.e_hat_pa * ((1.0 - nu) * strain + nu * transverse) * area;
    }
    // The beam terms as in the classic model (soft_body_forces.cpp), the axial one replaced.
    const double coupling = link.axial * half_l;
    const double bending = link.axial * sixth_l2;
    const Vec3 force_b{-axial_force, -link.axial * d[1], -link.axial * d[2]};
    Vec3 moment_a{2.0 * link.torsion * t[0], -coupling * d[2] + bending * t[1], coupling * d[1] + bending * t[2]};
    const Vec3 dxf = cross(d, force_b);
    moment_a[0] += -0.5 * dxf[0];
    moment_a[1] += -0.5 * (-2.0 * coupling * d[2] + dxf[1]);
    moment_a[2] += -0.5 * (2.0 * coupling * d[1] + dxf[2]);
    Vec3 fa{-force_b[0], -force_b[1], -force_b[2]};
    Vec3 fb = force_b;
    Vec3 ma = moment_a;
    Vec3 mb{-moment_a[0] - dxf[0], -moment_a[1] - dxf[1], -moment_a[2] - dxf[2]};

    // Bond damping: zeta sqrt(m) sqrt(k) times the rate of each deformation (the stretch beyond
    // the rest length, so actuation itself is not damped), each end with its own voxel's sqrt(m)
    // as in Voxelyze (one mean value when corrected). Moments carry Voxelyze's factor 1/2.
    const LinkDeformation now{stretch, d[1], d[2], t[0], t[1], t[2]};
    if (rate > 0.0) {
      const LinkDeformation& before = previous[l];
      const double rx = (now.x - before.x) * rate, ry = (now.y - before.y) * rate, rz = (now.z - before.z) * rate;
      const double rtx = (now.tx - before.tx) * rate, rty = (now.ty - before.ty) * rate,
                   rtz = (now.tz - before.tz) * rate;
      const double root_k = link.root_axial;    // sqrt(E L): axial and shear
      const double root_kt = link.root_torsion;  // sqrt(G J / L x I / m)
      const double sa = link.damping_a, sb = link.damping_b;
      const Vec3 translation{root_k * rx, root_k * ry, root_k * rz};
      for (int k = 0; k < 3; ++k) {
        fa[static_cast<std::size_t>(k)] += sa * translation[static_cast<std::size_t>(k)];
        fb[static_cast<std::size_t>(k)] -= sb * translation[static_cast<std::size_t>(k)];
      }
      const double bend_y = 0.5 * root_k * (-half_l * rz), bend_z = 0.5 * root_k * (half_l * ry);
      const double turn_y = 0.5 * root_k * sixth_l2 * rty, turn_z = 0.5 * root_k * sixth_l2 * rtz;
      ma[0] += sa * root_kt * rtx;
      ma[1] += sa * (bend_y + turn_y);
      ma[2] += sa * (bend_z + turn_z);
      mb[0] -= sb * root_kt * rtx;
      mb[1] += sb * (bend_y - turn_y);
      mb[2] += sb * (bend_z - turn_z);
    }
    previous[l] = now;

    const Vec3 wfb = frame.to_world_vector(fb);
    // Equal and opposite unless the two ends' damping differs (different densities, kVoxelyze).
    const Vec3 wfa = link.damping_a == link.damping_b ? Vec3{-wfb[0], -wfb[1], -wfb[2]} : frame.to_world_vector(fa);
    const Vec3 wma = frame.to_world_vector(ma);
    const Vec3 wmb = frame.to_world_vector(mb);
    fx[a] += wfa[0];
    fy[a] += wfa[1];
    fz[a] += wfa[2];
    fx[b] += wfb[0];
    fy[b] += wfb[1];
    fz[b] += wfb[2];
    tx[a] += wma[0];
    ty[a] += wma[1];
    tz[a] += wma[2];
    tx[b] += wmb[0];
    ty[b] += wmb[1];
    tz[b] += wmb[2];
  }
  return max_strain;
}

// Voxelyze's floor: a spring 2 E L on the penetration of the voxel's half size below z = 0 with
// collision damping, k x - c v (not clamped at zero, so it pulls a voxel that rises quickly out of
// contact, unless corrected); friction from the spring part alone. A voxel in static friction
// starts sliding when the tangential force exceeds mu_s N (its forces this step are left as they
// are); a sliding voxel feels mu_k N against its velocity, and sticks again when friction would
// reverse it within the step (integrate_voxelyze). Corrected, kinetic friction is limited to
// what stops the voxel within the step.
void SoftBody::add_voxelyze_floor_forces(std::size_t i) {
  const double penetration = 0.5 * scale_[i] * voxel_size_m_ - pz_[i];
  floor_fx_[i] = floor_fy_[i] = 0.0;
  if (penetration < 0.0) {
    in_contact_[i] = 0;
    stuck_[i] = 0;
    return;
  }
  in_contact_[i] = 1;
  max_strain_seen_ = std::max(max_strain_seen_, penetration / voxel_size_m_);
  const double normal = floor_stiffness_[i] * penetration;
  const double vertical = normal - floor_damping_[i] * mz_[i] * inv_mass_[i];
  fz_[i] += floor_pulls_ ? vertical : std::max(0.0, vertical);
  if (stuck_[i]) {
    const double holding = material_[i].static_friction * normal;
    if (fx_[i] * fx_[i] + fy_[i] * fy_[i] > holding * holding) stuck_[i] = 0;
    return;
  }
  const double vx = mx_[i] * inv_mass_[i], vy = my_[i] * inv_mass_[i];
  const double speed = std::sqrt(vx * vx + vy * vy);
  if (speed > 0.0) {
    double kinetic = material_[i].kinetic_friction * normal;
    // Corrected: friction can stop a voxel within a step but never reverse it. Voxelyze applies
    // mu_k N whatever the speed, so a voxel sliding at a rounding-level 1e-17 m/s is kicked to
    // mu_k g dt (mm/s) in a direction set by rounding noise.
    if (!floor_pulls_) kinetic = std::min(kinetic, speed * mass_[i] / dt_);
    floor_fx_[i] = -kinetic * vx / speed;
    floor_fy_[i] = -kinetic * vy / speed;
    fx_[i] += floor_fx_[i];
    fy_[i] += floor_fy_[i];
  }
}

void SoftBody::step_voxelyze(bool actuate) {
  const std::size_t n = mass_.size();
  const double g = options_.gravity_m_per_s2;
  update_rest_sizes(actuate);
  for (std::size_t i = 0; i < n; ++i) {
    // Global damping, explicit on the current velocity (Voxelyze: f -= c v).
    fx_[i] = ex_[i] - global_damping_[i] * mx_[i] * inv_mass_[i];
    fy_[i] = ey_[i] - global_damping_[i] * my_[i] * inv_mass_[i];
    fz_[i] = ez_[i] - global_damping_[i] * mz_[i] * inv_mass_[i] - mass_[i] * g;
    tx_[i] = -global_rot_damping_[i] * lx_[i] * inv_inertia_[i];
    ty_[i] = -global_rot_damping_[i] * ly_[i] * inv_inertia_[i];
    tz_[i] = -global_rot_damping_[i] * lz_[i] * inv_inertia_[i];
  }
  if (any_poisson_) update_poisson_strains();
  max_strain_seen_ = std::max({add_voxelyze_link_forces<0>(axis_begin_[0], axis_begin_[1]),
                               add_voxelyze_link_forces<1>(axis_begin_[1], axis_begin_[2]),
                               add_voxelyze_link_forces<2>(axis_begin_[2], axis_begin_[3])});
  damping_rates_valid_ = true;
  previous_dt_ = dt_;
  if (options_.self_collision || !obstacle_x_.empty()) add_collision_forces();
  if (options_.floor) {
    for (std::size_t i = 0; i < n; ++i) add_voxelyze_floor_forces(i);
  }
}

// Symplectic Euler as Voxelyze: momentum from the force, then the position from the new
// momentum; a voxel on the floor whose horizontal kinetic energy the friction's work this step
// would exhaust is stopped and held by static friction.
void SoftBody::integrate_voxelyze() {
  const std::size_t n = mass_.size();
  const double dt = dt_;
  double check = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (fixed_[i]) continue;
    mx_[i] += fx_[i] * dt;
    my_[i] += fy_[i] * dt;
    mz_[i] += fz_[i] * dt;
    const double step_m = inv_mass_[i] * dt;
    double dx = mx_[i] * step_m, dy = my_[i] * step_m;
    if (in_contact_[i]) {
      const double work = floor_fx_[i] * dx + floor_fy_[i] * dy;
      const double kinetic = 0.5 * inv_mass_[i] * (mx_[i] * mx_[i] + my_[i] * my_[i]);
      if (kinetic + work <= 0.0) stuck_[i] = 1;
      if (stuck_[i]) {
        mx_[i] = my_[i] = 0.0;
        dx = dy = 0.0;
      }
    }
    px_[i] += dx;
    py_[i] += dy;
    pz_[i] += mz_[i] * step_m;
    lx_[i] += tx_[i] * dt;
    ly_[i] += ty_[i] * dt;
    lz_[i] += tz_[i] * dt;
    // q <- normalise(q + dt/2 (0, omega) q), omega in the world frame.
    const double hw = 0.5 * dt * inv_inertia_[i];
    const double wx = lx_[i] * hw, wy = ly_[i] * hw, wz = lz_[i] * hw;
    const double qw = qw_[i], qx = qx_[i], qy = qy_[i], qz = qz_[i];
    const double nw = qw - wx * qx - wy * qy - wz * qz;
    const double nx = qx + wx * qw + wy * qz - wz * qy;
    const double ny = qy - wx * qz + wy * qw + wz * qx;
    const double nz = qz + wx * qy - wy * qx + wz * qw;
    const double inv = 1.0 / std::sqrt(nw * nw + nx * nx + ny * ny + nz * nz);
    qw_[i] = nw * inv;
    qx_[i] = nx * inv;
    qy_[i] = ny * inv;
    qz_[i] = nz * inv;
    check += px_[i] + py_[i] + pz_[i] + lx_[i] + ly_[i] + lz_[i];
  }
  if (!std::isfinite(check)) diverge("a position or angular momentum became non-finite");
}

// Elastic energy of a link's axial term at stretch x = length - rest: 1/2 k x^2 with the
// stiffness at the nominal area, k = E A / rest, or E_hat (1 - nu) A / rest with Poisson's ratio
// (its coupling to the transverse strains left out: with nu > 0 this is an estimate).
double SoftBody::voxelyze_axial_energy(const Link& link, double stretch, double rest) const {
  const double modulus =
      link.poisson_ratio == 0.0 ? link.youngs_modulus_pa : link.e_hat_pa * (1.0 - link.poisson_ratio);
  return 0.5 * modulus * voxel_size_m_ * voxel_size_m_ / rest * stretch * stretch;
}

}  // namespace evovox::softbody
