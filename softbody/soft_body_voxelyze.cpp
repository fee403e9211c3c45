// One step of the Voxelyze models (kVoxelyze, kVoxelyzeMidFrame, kVoxelyzeCorrected): Voxelyze's
// terms, read in its source and written here in evovox's own data layout. The link loops of this
// file measure a link in the frame halfway between its voxels (kVoxelyzeMidFrame and
// kVoxelyzeCorrected), where the forces are Voxelyze's to first order in the link's rotation and
// the damping terms are Voxelyze's transformed to the mid frame; kVoxelyze's links, in
// Voxelyze's own frames, are in soft_body_voxelyze_frames.cpp. Floor, Poisson strains and
// integration are shared.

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

// One link exactly, for the links the vector loop flags (a relative rotation beyond the series'
// range): the same terms, with the rotation vector through atan2. Writes the link's outputs.
template <int Axis>
double SoftBody::voxelyze_link_exact(std::size_t l) {
  const double* __restrict px = px_.data();
  const double* __restrict py = py_.data();
  const double* __restrict pz = pz_.data();
  const double* __restrict qw = qw_.data();
  const double* __restrict qx = qx_.data();
  const double* __restrict qy = qy_.data();
  const double* __restrict qz = qz_.data();
  const double* __restrict scale = scale_.data();
  const double* __restrict eps = poisson_strain_.data();
  double* __restrict end_strain = link_end_strain_.data();
  const std::size_t n = links_.size();
  double* __restrict previous = link_previous_.data();
  double* __restrict out = link_force_.data();
  const Link* __restrict links = links_.data();
  const double L = voxel_size_m_;
  const double area0 = L * L;
  const double half_l = 0.5 * L;
  const double sixth_l2 = L * L / 6.0;
  const double zeta = options_.bond_damping_ratio;
  // Voxelyze damps with the deformation's change since the last step over that step's length.
  const double rate = damping_rates_valid_ && zeta > 0.0 ? 1.0 / previous_dt_ : 0.0;
  constexpr int o1 = (Axis + 1) % 3, o2 = (Axis + 2) % 3;
  {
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
    const double now[6] = {stretch, d[1], d[2], t[0], t[1], t[2]};
    if (rate > 0.0) {
      const double rx = (now[0] - previous[l]) * rate, ry = (now[1] - previous[n + l]) * rate,
                   rz = (now[2] - previous[2 * n + l]) * rate;
      const double rtx = (now[3] - previous[3 * n + l]) * rate, rty = (now[4] - previous[4 * n + l]) * rate,
                   rtz = (now[5] - previous[5 * n + l]) * rate;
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
    for (std::size_t k = 0; k < 6; ++k) previous[k * n + l] = now[k];

    const Vec3 world[4] = {frame.to_world_vector(fa), frame.to_world_vector(fb), frame.to_world_vector(ma),
                           frame.to_world_vector(mb)};
    for (std::size_t v = 0; v < 4; ++v)
      for (std::size_t c = 0; c < 3; ++c) out[(3 * v + c) * n + l] = world[v][c];
    return std::abs(strain);
  }
}



// The links of one axis in two passes. The first computes every link's forces and moments on
// both voxels (world frame) into link_force_, written without branches on plain doubles so that
// the compiler runs it four links at a time (AVX2 gathers); its rotation vector uses the series
// of 2 asin(s) / s, exact to 1e-12 below s = 0.05, and a link beyond that is redone by
// voxelyze_link_exact. The second adds the results to the voxels. Same terms as
// voxelyze_link_exact; returns the largest |strain|.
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
  const LinkColumns& c = link_columns_;
  const std::uint32_t* __restrict ia = c.a.data();
  const std::uint32_t* __restrict ib = c.b.data();
  const double* __restrict k_axial = c.axial.data();
  const double* __restrict k_torsion = c.torsion.data();
  const double* __restrict k_nu = c.poisson_ratio.data();
  const double* __restrict k_ehat = c.e_hat_pa.data();
  const double* __restrict share_a = c.end_share_a.data();
  const double* __restrict share_b = c.end_share_b.data();
  const double* __restrict root_axial = c.root_axial.data();
  const double* __restrict root_torsion = c.root_torsion.data();
  const double* __restrict damp_a = c.damping_a.data();
  const double* __restrict damp_b = c.damping_b.data();
  const std::size_t n = links_.size();
  double* __restrict prev = link_previous_.data();
  double* __restrict out = link_force_.data();
  double* __restrict end_strain = link_end_strain_.data();
  double* __restrict beyond = link_beyond_series_.data();
  const double L = voxel_size_m_;
  const double area0 = L * L;
  const double half_l = 0.5 * L;
  const double sixth_l2 = L * L / 6.0;
  const double rate = damping_rates_valid_ && options_.bond_damping_ratio > 0.0 ? 1.0 / previous_dt_ : 0.0;
  constexpr int o1 = (Axis + 1) % 3, o2 = (Axis + 2) % 3;
  // World component k of a link-local vector: local x is world Axis.
  const auto world_index = [](int local) { return (Axis + local) % 3; };
  double max_strain = 0.0;
  int any_beyond = 0;
#pragma omp simd reduction(max : max_strain) reduction(| : any_beyond)
  for (std::size_t l = begin; l < end; ++l) {
    const std::uint32_t a = ia[l], b = ib[l];
    const double aw = qw[a], ax = qx[a], ay = qy[a], az = qz[a];
    // q and -q are the same rotation: take b's on a's side.
    const double sign = aw * qw[b] + ax * qx[b] + ay * qy[b] + az * qz[b] < 0.0 ? -1.0 : 1.0;
    const double bw = sign * qw[b], bx = sign * qx[b], by = sign * qy[b], bz = sign * qz[b];
    double mw = aw + bw, mx = ax + bx, my = ay + by, mz = az + bz;
    const double inv_norm = 1.0 / std::sqrt(mw * mw + mx * mx + my * my + mz * mz);
    mw *= inv_norm;
    mx *= inv_norm;
    my *= inv_norm;
    mz *= inv_norm;
    const double xx = mx * mx, yy = my * my, zz = mz * mz;
    const double xy = mx * my, xz = mx * mz, yz = my * mz;
    const double wx = mw * mx, wy = mw * my, wz = mw * mz;
    const double r00 = 1.0 - 2.0 * (yy + zz), r01 = 2.0 * (xy - wz), r02 = 2.0 * (xz + wy);
    const double r10 = 2.0 * (xy + wz), r11 = 1.0 - 2.0 * (xx + zz), r12 = 2.0 * (yz - wx);
    const double r20 = 2.0 * (xz - wy), r21 = 2.0 * (yz + wx), r22 = 1.0 - 2.0 * (xx + yy);
    const double dwx = px[b] - px[a], dwy = py[b] - py[a], dwz = pz[b] - pz[a];
    const double f[3] = {r00 * dwx + r10 * dwy + r20 * dwz, r01 * dwx + r11 * dwy + r21 * dwz,
                         r02 * dwx + r12 * dwy + r22 * dwz};
    const double d0 = f[world_index(0)], d1 = f[world_index(1)], d2 = f[world_index(2)];
    // Rotation of b in the mid frame: conj(mid) qb, on the positive-w side.
    double rw = mw * bw + mx * bx + my * by + mz * bz;
    double rv[3] = {mw * bx - mx * bw - my * bz + mz * by, mw * by + mx * bz - my * bw - mz * bx,
                    mw * bz - mx * by + my * bx - mz * bw};
    const double rsign = rw < 0.0 ? -1.0 : 1.0;
    rw *= rsign;
    const double s2 = rv[0] * rv[0] + rv[1] * rv[1] + rv[2] * rv[2];
    const int outside = s2 >= 2.5e-3 ? 1 : 0;
    beyond[l] = outside ? 1.0 : 0.0;
    any_beyond |= outside;
    const double kseries = rsign * 2.0 * (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0 + s2 * (5.0 / 112.0))));
    const double t0 = kseries * rv[world_index(0)], t1 = kseries * rv[world_index(1)], t2 = kseries * rv[world_index(2)];

    const double rest = 0.5 * (scale[a] + scale[b]) * L;
    const double stretch = d0 - rest;
    const double strain = stretch / rest;
    end_strain[2 * l] = strain * share_a[l];
    end_strain[2 * l + 1] = strain * share_b[l];
    max_strain = std::max(max_strain, std::abs(strain));
    // Poisson (at nu = 0 the voxels' strains are zero and this is E eps L^2).
    const double ea1 = eps[3 * a + o1], ea2 = eps[3 * a + o2], eb1 = eps[3 * b + o1], eb2 = eps[3 * b + o2];
    const double nu = k_nu[l];
    const double area = 0.5 * area0 * ((1.0 + ea1) * (1.0 + ea2) + (1.0 + eb1) * (1.0 + eb2));
    const double axial_force = k_ehat[l] * ((1.0 - nu) * strain + nu * 0.5 * (ea1 + ea2 + eb1 + eb2)) * area;

    const double k = k_axial[l];
    const double coupling = k * half_l;
    const double bending = k * sixth_l2;
    const double fb0 = -axial_force, fb1 = -k * d1, fb2 = -k * d2;
    // d x F_b
    const double c0 = d1 * fb2 - d2 * fb1, c1 = d2 * fb0 - d0 * fb2, c2 = d0 * fb1 - d1 * fb0;
    double ma0 = 2.0 * k_torsion[l] * t0 - 0.5 * c0;
    double ma1 = -coupling * d2 + bending * t1 - 0.5 * (-2.0 * coupling * d2 + c1);
    double ma2 = coupling * d1 + bending * t2 - 0.5 * (2.0 * coupling * d1 + c2);
    double mb0 = -ma0 - c0, mb1 = -ma1 - c1, mb2 = -ma2 - c2;
    double fa0 = -fb0, fa1 = -fb1, fa2 = -fb2;
    double gb0 = fb0, gb1 = fb1, gb2 = fb2;

    // Bond damping (rate 0 on the first step).
    const double rx = (stretch - prev[l]) * rate, ry = (d1 - prev[n + l]) * rate, rz = (d2 - prev[2 * n + l]) * rate;
    const double rtx = (t0 - prev[3 * n + l]) * rate, rty = (t1 - prev[4 * n + l]) * rate,
                 rtz = (t2 - prev[5 * n + l]) * rate;
    // A flagged link keeps its previous deformation for voxelyze_link_exact.
    prev[l] = outside ? prev[l] : stretch;
    prev[n + l] = outside ? prev[n + l] : d1;
    prev[2 * n + l] = outside ? prev[2 * n + l] : d2;
    prev[3 * n + l] = outside ? prev[3 * n + l] : t0;
    prev[4 * n + l] = outside ? prev[4 * n + l] : t1;
    prev[5 * n + l] = outside ? prev[5 * n + l] : t2;
    const double rk = root_axial[l], sa = damp_a[l], sb = damp_b[l];
    const double tr0 = rk * rx, tr1 = rk * ry, tr2 = rk * rz;
    fa0 += sa * tr0;
    fa1 += sa * tr1;
    fa2 += sa * tr2;
    gb0 -= sb * tr0;
    gb1 -= sb * tr1;
    gb2 -= sb * tr2;
    const double bend_y = 0.5 * rk * (-half_l * rz), bend_z = 0.5 * rk * (half_l * ry);
    const double turn_y = 0.5 * rk * sixth_l2 * rty, turn_z = 0.5 * rk * sixth_l2 * rtz;
    const double twist = root_torsion[l] * rtx;
    ma0 += sa * twist;
    ma1 += sa * (bend_y + turn_y);
    ma2 += sa * (bend_z + turn_z);
    mb0 -= sb * twist;
    mb1 += sb * (bend_y - turn_y);
    mb2 += sb * (bend_z - turn_z);

    // Link-local (x along the axis) -> mid frame (world axis order) -> world: R v.
    const auto to_world = [&](double l0, double l1, double l2, std::size_t slot) {
      double v[3];
      v[world_index(0)] = l0;
      v[world_index(1)] = l1;
      v[world_index(2)] = l2;
      out[(slot + 0) * n + l] = r00 * v[0] + r01 * v[1] + r02 * v[2];
      out[(slot + 1) * n + l] = r10 * v[0] + r11 * v[1] + r12 * v[2];
      out[(slot + 2) * n + l] = r20 * v[0] + r21 * v[1] + r22 * v[2];
    };
    to_world(fa0, fa1, fa2, 0);
    to_world(gb0, gb1, gb2, 3);
    to_world(ma0, ma1, ma2, 6);
    to_world(mb0, mb1, mb2, 9);
  }
  if (any_beyond) {
    for (std::size_t l = begin; l < end; ++l) {
      if (beyond[l] > 0.0) max_strain = std::max(max_strain, voxelyze_link_exact<Axis>(l));
    }
  }
  add_link_results(begin, end);
  return max_strain;
}

void SoftBody::add_link_results(std::size_t begin, std::size_t end) {
  const std::uint32_t* __restrict ia = link_columns_.a.data();
  const std::uint32_t* __restrict ib = link_columns_.b.data();
  const double* __restrict out = link_force_.data();
  const std::size_t n = links_.size();
  double* __restrict fx = fx_.data();
  double* __restrict fy = fy_.data();
  double* __restrict fz = fz_.data();
  double* __restrict tx = tx_.data();
  double* __restrict ty = ty_.data();
  double* __restrict tz = tz_.data();
  for (std::size_t l = begin; l < end; ++l) {
    const std::uint32_t a = ia[l], b = ib[l];
    fx[a] += out[l];
    fy[a] += out[n + l];
    fz[a] += out[2 * n + l];
    fx[b] += out[3 * n + l];
    fy[b] += out[4 * n + l];
    fz[b] += out[5 * n + l];
    tx[a] += out[6 * n + l];
    ty[a] += out[7 * n + l];
    tz[a] += out[8 * n + l];
    tx[b] += out[9 * n + l];
    ty[b] += out[10 * n + l];
    tz[b] += out[11 * n + l];
  }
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
  if (voxelyze_frames_) {
    max_strain_seen_ = std::max({add_voxelyze_frame_link_forces<0>(axis_begin_[0], axis_begin_[1]),
                                 add_voxelyze_frame_link_forces<1>(axis_begin_[1], axis_begin_[2]),
                                 add_voxelyze_frame_link_forces<2>(axis_begin_[2], axis_begin_[3])});
  } else {
    max_strain_seen_ = std::max({add_voxelyze_link_forces<0>(axis_begin_[0], axis_begin_[1]),
                                 add_voxelyze_link_forces<1>(axis_begin_[1], axis_begin_[2]),
                                 add_voxelyze_link_forces<2>(axis_begin_[2], axis_begin_[3])});
  }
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
    const double hw = 0.5 * dt * inv_inertia_[i];
    rotation::advance_orientation(qw_[i], qx_[i], qy_[i], qz_[i], lx_[i] * hw, ly_[i] * hw, lz_[i] * hw);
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
