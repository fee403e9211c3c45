// The links of the `voxelyze` model in Voxelyze's own frames (CVX_Link::orientLink and
// updateForces, jonhiller/Voxelyze): a link's deformation is measured in the negative voxel's
// frame while the link is "small angle", and in the frame of the line between the voxels beyond
// Voxelyze's hysteresis switch (the turn (|y| + |z|) / x above 0.06 or the extension
// |1 - x / rest| above 0.6 switches to the centre line; both under 0.05 and 0.5 switch back; a
// switch restarts the damping's history). The frame matters for evolved gaits: in the mid frame
// (the corrected model's, soft_body_voxelyze.cpp) best-seed-4.vxa walks 7.7 % shorter than in
// Voxelyze, in these frames 0.7 % (docs/soft-robots.md). Voxelyze's beam terms in these frames
// leave out the second-order parts of the moment balance, so angular momentum is not conserved
// exactly (it is in the corrected model); kept, deliberately, as Voxelyze's behaviour.

#include <algorithm>
#include <cmath>
#include <numbers>

#include "evovox/softbody/rotation.h"
#include "evovox/softbody/soft_body.h"

namespace evovox::softbody {

using namespace rotation;

namespace {

// Voxelyze's switch: its single-precision thresholds. Voxelyze rounds the ratios to float before
// comparing; here they are compared in double (a float in the loop would double the links GCC
// takes per vector step, and spill):
// the two differ only for a ratio within 3e-9 of a threshold.
constexpr float kTurnInF = 0.05f, kExtendInF = 0.50f, kHysteresisF = 1.2f;
constexpr double kTurnIn = kTurnInF, kExtendIn = kExtendInF;
constexpr double kTurnOut = kHysteresisF * kTurnInF, kExtendOut = kHysteresisF * kExtendInF;
// Quat3D::FromAngleToPosX's small-angle intercept (SMALL_ANGLE_RAD): below it in y/x and z/x
// the rotation is taken to first order.
constexpr double kInterceptRatio = 1.732e-2;
// The vector loop's rotation vector: 2 asin(s) / s by its series through s^22, exact to 5e-16
// below s = 0.25 (a 29 degree rotation); a link beyond it is redone by the exact path.
constexpr double kSeriesLimitS2 = 0.0625;
inline double angle_over_sine(double s2) {
  // Horner's rule written out: an inner loop would keep GCC from vectorising the link loop.
  double k = 88179.0 / 12058624.0;
  k = 46189.0 / 5505024.0 + s2 * k;
  k = 12155.0 / 1245184.0 + s2 * k;
  k = 6435.0 / 557056.0 + s2 * k;
  k = 143.0 / 10240.0 + s2 * k;
  k = 231.0 / 13312.0 + s2 * k;
  k = 63.0 / 2816.0 + s2 * k;
  k = 35.0 / 1152.0 + s2 * k;
  k = 5.0 / 112.0 + s2 * k;
  k = 3.0 / 40.0 + s2 * k;
  k = 1.0 / 6.0 + s2 * k;
  return 2.0 * (1.0 + s2 * k);
}

// Voxelyze's axial force sigma A: the stress with Poisson's ratio on the current cross section,
// from the two voxels' strains across the link (ea1, ea2 at a; eb1, eb2 at b).
inline double axial_force(double e_hat, double nu, double strain, double ea1, double ea2, double eb1, double eb2,
                          double area0) {
  const double area = 0.5 * area0 * ((1.0 + ea1) * (1.0 + ea2) + (1.0 + eb1) * (1.0 + eb2));
  return e_hat * ((1.0 - nu) * strain + nu * 0.5 * (ea1 + ea2 + eb1 + eb2)) * area;
}

// The rotation taking direction p onto +x (Quat3D::FromAngleToPosX, its x component zero).
Quat to_positive_x(const Vec3& p) {
  if (p[0] == 0.0 && p[1] == 0.0 && p[2] == 0.0) return {};
  const double yox = p[1] / p[0], zox = p[2] / p[0];
  if (std::abs(yox) < kInterceptRatio && std::abs(zox) < kInterceptRatio) {
    const double y = 0.5 * zox, z = -0.5 * yox;
    return {1.0 - 0.5 * (y * y + z * z), 0.0, y, z};
  }
  const double len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
  const double n0 = p[0] / len, n1 = p[1] / len, n2 = p[2] / len;
  const double theta = std::acos(std::clamp(n0, -1.0, 1.0));
  if (theta > std::numbers::pi - 1e-7) return {0.0, 0.0, 1.0, 0.0};  // pointing along -x: half a turn about y
  const double axis_inv = 1.0 / std::sqrt(n1 * n1 + n2 * n2);
  const double s = std::sin(0.5 * theta);
  return {std::cos(0.5 * theta), 0.0, n2 * axis_inv * s, -n1 * axis_inv * s};
}

}  // namespace

// One link exactly (the links the vector loop flags): the same terms with the exact rotation
// vector and rotation to the centre line. The loop has already taken the link's switch decision
// (link_small_angle_) and whether it is damped this step (link_damped_).
template <int Axis>
double SoftBody::voxelyze_frame_link_exact(std::size_t l) {
  const Link& link = links_[l];
  const std::size_t n = links_.size();
  const std::uint32_t a = link.a, b = link.b;
  const double L = voxel_size_m_;
  const Quat qa{qw_[a], qx_[a], qy_[a], qz_[a]};
  Quat rel = mul(conj(qa), Quat{qw_[b], qx_[b], qy_[b], qz_[b]});
  if (rel.w < 0.0) rel = {-rel.w, -rel.x, -rel.y, -rel.z};
  {
    const Vec3 v = to_local<Axis>(Vec3{rel.x, rel.y, rel.z});
    rel = {rel.w, v[0], v[1], v[2]};
  }
  const Vec3 p = to_local<Axis>(rotate(conj(qa), Vec3{px_[b] - px_[a], py_[b] - py_[a], pz_[b] - pz_[a]}));
  const double rest = 0.5 * (scale_[a] + scale_[b]) * L;
  Quat angle1{};
  Vec3 d{p[0] - rest, p[1], p[2]};
  if (link_small_angle_[l] == 0.0) {
    angle1 = to_positive_x(p);
    d = {std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) - rest, 0.0, 0.0};
  }
  const Vec3 a1 = rotation_vector(angle1), a2 = rotation_vector(mul(angle1, rel));
  const double strain = d[0] / rest;
  link_end_strain_[2 * l] = strain * link.end_share_a;
  link_end_strain_[2 * l + 1] = strain * link.end_share_b;
  constexpr int o1 = (Axis + 1) % 3, o2 = (Axis + 2) % 3;
  const double* ea = &poisson_strain_[3 * a];
  const double* eb = &poisson_strain_[3 * b];
  const double axial =
      axial_force(link.e_hat_pa, link.poisson_ratio, strain, ea[o1], ea[o2], eb[o1], eb[o2], L * L);
  const double b1 = link.axial, b2 = link.axial * 0.5 * L, b3 = link.axial * L * L / 6.0, a2t = link.torsion;
  Vec3 fa{axial, b1 * d[1] - b2 * (a1[2] + a2[2]), b1 * d[2] + b2 * (a1[1] + a2[1])};
  Vec3 fb{-fa[0], -fa[1], -fa[2]};
  Vec3 ma{a2t * (a2[0] - a1[0]), -b2 * d[2] - b3 * (2.0 * a1[1] + a2[1]), b2 * d[1] - b3 * (2.0 * a1[2] + a2[2])};
  Vec3 mb{a2t * (a1[0] - a2[0]), -b2 * d[2] - b3 * (a1[1] + 2.0 * a2[1]), b2 * d[1] - b3 * (a1[2] + 2.0 * a2[2])};
  double* prev = link_previous_.data();
  // The eight deformations the damping follows (angle1's x component is always zero).
  const double now[8] = {d[0], d[1], d[2], a1[1], a1[2], a2[0], a2[1], a2[2]};
  const double rate = link_damped_[l] > 0.0 && damping_rates_valid_ && options_.bond_damping_ratio > 0.0 ? 1.0 / previous_dt_ : 0.0;
  if (rate > 0.0) {
    double r[8];
    for (std::size_t k = 0; k < 8; ++k) r[k] = (now[k] - prev[k * n + l]) * rate;
    const double rk = link.root_axial, rt = link.root_torsion, hl = 0.5 * L, sl = L * L / 6.0;
    const Vec3 pc{rk * r[0], rk * (r[1] - hl * (r[4] + r[7])), rk * (r[2] + hl * (r[3] + r[6]))};
    const Vec3 qn{-rt * r[5], rk * (hl * r[2] + sl * (2.0 * r[3] + r[6])), rk * (-hl * r[1] + sl * (2.0 * r[4] + r[7]))};
    const Vec3 qp{rt * r[5], rk * (hl * r[2] + sl * (r[3] + 2.0 * r[6])), rk * (-hl * r[1] + sl * (r[4] + 2.0 * r[7]))};
    for (std::size_t k = 0; k < 3; ++k) {
      fa[k] += link.damping_a * pc[k];
      fb[k] -= link.damping_b * pc[k];
      ma[k] -= 0.5 * link.damping_a * qn[k];
      mb[k] -= 0.5 * link.damping_b * qp[k];
    }
  }
  for (std::size_t k = 0; k < 8; ++k) prev[k * n + l] = now[k];
  // Link frame -> a's frame (undo angle1) -> world.
  const Quat back = conj(angle1);
  const auto world = [&](const Vec3& v) { return rotate(qa, to_world<Axis>(rotate(back, v))); };
  const Vec3 out[4] = {world(fa), world(fb), world(ma), world(mb)};
  for (std::size_t v = 0; v < 4; ++v)
    for (std::size_t c = 0; c < 3; ++c) link_force_[(3 * v + c) * n + l] = out[v][c];
  return std::abs(strain);
}

// The links of one axis in Voxelyze's frames, in two passes as add_voxelyze_link_forces: the
// first without branches over columns (GCC runs it four links at a time), a link whose rotations
// leave the series' range (or whose centre line points backwards) redone by
// voxelyze_frame_link_exact; the second adds the results to the voxels in link order.
template <int Axis>
double SoftBody::add_voxelyze_frame_link_forces(std::size_t begin, std::size_t end) {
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
  double* __restrict small = link_small_angle_.data();
  double* __restrict damped = link_damped_.data();
  double* __restrict history = link_history_.data();
  const double L = voxel_size_m_;
  const double area0 = L * L;
  const double half_l = 0.5 * L;
  const double sixth_l2 = L * L / 6.0;
  const double rate = damping_rates_valid_ && options_.bond_damping_ratio > 0.0 ? 1.0 / previous_dt_ : 0.0;
  constexpr int o1 = (Axis + 1) % 3, o2 = (Axis + 2) % 3;
  const auto world_index = [](int local) { return (Axis + local) % 3; };
  double max_strain = 0.0;
  double any_beyond = 0.0;
#pragma omp simd reduction(max : max_strain) reduction(max : any_beyond)
  for (std::size_t l = begin; l < end; ++l) {
    const std::uint32_t a = ia[l], b = ib[l];
    const double aw = qw[a], ax = qx[a], ay = qy[a], az = qz[a];
    const double bw = qw[b], bx = qx[b], by = qy[b], bz = qz[b];
    // a's frame: world = R local.
    const double xx = ax * ax, yy = ay * ay, zz = az * az;
    const double xy = ax * ay, xz = ax * az, yz = ay * az;
    const double wx = aw * ax, wy = aw * ay, wz = aw * az;
    const double r00 = 1.0 - 2.0 * (yy + zz), r01 = 2.0 * (xy - wz), r02 = 2.0 * (xz + wy);
    const double r10 = 2.0 * (xy + wz), r11 = 1.0 - 2.0 * (xx + zz), r12 = 2.0 * (yz - wx);
    const double r20 = 2.0 * (xz - wy), r21 = 2.0 * (yz + wx), r22 = 1.0 - 2.0 * (xx + yy);
    const double dwx = px[b] - px[a], dwy = py[b] - py[a], dwz = pz[b] - pz[a];
    const double f[3] = {r00 * dwx + r10 * dwy + r20 * dwz, r01 * dwx + r11 * dwy + r21 * dwz,
                         r02 * dwx + r12 * dwy + r22 * dwz};
    const double p0 = f[world_index(0)], p1 = f[world_index(1)], p2 = f[world_index(2)];
    // b's rotation in a's frame, conj(qa) qb, on the positive-w side, link-local.
    double rw = aw * bw + ax * bx + ay * by + az * bz;
    const double rg[3] = {aw * bx - ax * bw - ay * bz + az * by, aw * by + ax * bz - ay * bw - az * bx,
                          aw * bz - ax * by + ay * bx - az * bw};
    const double rsign = rw < 0.0 ? -1.0 : 1.0;
    rw *= rsign;
    const double ux = rsign * rg[world_index(0)], uy = rsign * rg[world_index(1)], uz = rsign * rg[world_index(2)];
    const double rest = 0.5 * (scale[a] + scale[b]) * L;

    // Voxelyze's switch between its two frames.
    const double inv_x = 1.0 / p0, inv_rest = 1.0 / rest;
    const double turn = (std::abs(p2) + std::abs(p1)) * inv_x;
    const double extend = std::abs(1.0 - p0 * inv_rest);
    // Branch-free, the flags doubles of 0 and 1 like the rest of the loop, and each pair of
    // tests one comparison of a maximum (a > b exactly when a - b > 0): the loop must if-convert
    // to vectorise, and a narrower type (the bool of a && b, a byte) would make GCC take 32 links
    // per vector step and spill.
    const double was_small = small[l];
    const double leaves = std::max(turn - kTurnOut, extend - kExtendOut) > 0.0 ? 1.0 : 0.0;
    const double enters = std::max(turn - kTurnIn, extend - kExtendIn) < 0.0 ? 1.0 : 0.0;
    const double small_w = was_small * (1.0 - leaves) + (1.0 - was_small) * enters, large_w = 1.0 - small_w;
    small[l] = small_w;
    const double damp_now = small_w == was_small ? history[l] : 0.0;
    damped[l] = damp_now;
    history[l] = 1.0;

    // Large angle: angle1 = (w1, 0, y1, z1) turns the centre line n onto +x: half the angle
    // between them about n x (1, 0, 0), w1 = cos(a / 2) = sqrt((1 + n0) / 2) and (y1, z1) =
    // sin(a / 2) (n2, -n1) / |(n1, n2)| = (n2, -n1) / (2 w1).
    const double len = std::sqrt(p0 * p0 + p1 * p1 + p2 * p2);
    const double yox = p1 * inv_x, zox = p2 * inv_x;
    const double intercept = std::max(std::abs(yox), std::abs(zox)) < kInterceptRatio ? 1.0 : 0.0;
    const double iy = 0.5 * zox, iz = -0.5 * yox;
    const double n0 = p0 / len;
    const double half_cos = std::sqrt(std::max(0.0, 0.5 * (1.0 + n0)));
    const double axis_scale = 0.5 / (half_cos * len);
    const double w1 = small_w + large_w * (intercept > 0.0 ? 1.0 - 0.5 * (iy * iy + iz * iz) : half_cos);
    const double y1 = large_w * (intercept > 0.0 ? iy : p2 * axis_scale);
    const double z1 = large_w * (intercept > 0.0 ? iz : -p1 * axis_scale);
    // angle2 = angle1 * rel.
    const double w2 = w1 * rw - y1 * uy - z1 * uz;  // only its sign matters
    const double x2 = w1 * ux + y1 * uz - z1 * uy, y2 = w1 * uy + y1 * rw + z1 * ux, z2 = w1 * uz - y1 * ux + z1 * rw;
    const double sign2 = w2 < 0.0 ? -1.0 : 1.0;
    const double s2a = y1 * y1 + z1 * z1, s2b = x2 * x2 + y2 * y2 + z2 * z2;
    // Outside the series (NaN included), or a centre line pointing backwards in the large frame.
    const double outside = (s2a < kSeriesLimitS2 ? 0.0 : 1.0) + (s2b < kSeriesLimitS2 ? 0.0 : 1.0) +
                           large_w * (n0 > 0.0 ? 0.0 : 1.0);
    beyond[l] = outside;
    any_beyond = std::max(any_beyond, outside);
    const double k1 = angle_over_sine(s2a), k2 = sign2 * angle_over_sine(s2b);
    const double a1y = k1 * y1, a1z = k1 * z1;
    const double a2x = k2 * x2, a2y = k2 * y2, a2z = k2 * z2;

    const double d0 = small_w * p0 + large_w * len - rest, d1 = small_w * p1, d2 = small_w * p2;
    const double strain = d0 * inv_rest;
    end_strain[2 * l] = strain * share_a[l];
    end_strain[2 * l + 1] = strain * share_b[l];
    max_strain = std::max(max_strain, std::abs(strain));
    const double ea1 = eps[3 * a + o1], ea2 = eps[3 * a + o2], eb1 = eps[3 * b + o1], eb2 = eps[3 * b + o2];
    const double axial = axial_force(k_ehat[l], k_nu[l], strain, ea1, ea2, eb1, eb2, area0);

    // Voxelyze's beam equations (b1 = E L, b2 = b1 L / 2, b3 = b1 L^2 / 6, a2 = G J / L).
    const double b1 = k_axial[l], b2 = b1 * half_l, b3 = b1 * sixth_l2, tk = k_torsion[l];
    double fa0 = axial, fa1 = b1 * d1 - b2 * (a1z + a2z), fa2 = b1 * d2 + b2 * (a1y + a2y);
    double fb0 = -fa0, fb1 = -fa1, fb2 = -fa2;
    double ma0 = tk * a2x, ma1 = -b2 * d2 - b3 * (2.0 * a1y + a2y), ma2 = b2 * d1 - b3 * (2.0 * a1z + a2z);
    double mb0 = -tk * a2x, mb1 = -b2 * d2 - b3 * (a1y + 2.0 * a2y), mb2 = b2 * d1 - b3 * (a1z + 2.0 * a2z);

    // Bond damping on the change of the eight deformations since the last step (angle1 turns
    // about y and z only, so its x component is always zero).
    const double dr = damp_now * rate;
    const double r0 = (d0 - prev[l]) * dr, r1 = (d1 - prev[n + l]) * dr, r2 = (d2 - prev[2 * n + l]) * dr;
    const double r3 = (a1y - prev[3 * n + l]) * dr, r4 = (a1z - prev[4 * n + l]) * dr;
    const double r5 = (a2x - prev[5 * n + l]) * dr, r6 = (a2y - prev[6 * n + l]) * dr, r7 = (a2z - prev[7 * n + l]) * dr;
    // A flagged link keeps its history for the exact path.
    prev[l] = outside ? prev[l] : d0;
    prev[n + l] = outside ? prev[n + l] : d1;
    prev[2 * n + l] = outside ? prev[2 * n + l] : d2;
    prev[3 * n + l] = outside ? prev[3 * n + l] : a1y;
    prev[4 * n + l] = outside ? prev[4 * n + l] : a1z;
    prev[5 * n + l] = outside ? prev[5 * n + l] : a2x;
    prev[6 * n + l] = outside ? prev[6 * n + l] : a2y;
    prev[7 * n + l] = outside ? prev[7 * n + l] : a2z;
    const double rk = root_axial[l], sa = damp_a[l], sb = damp_b[l];
    const double pc0 = rk * r0, pc1 = rk * (r1 - half_l * (r4 + r7)), pc2 = rk * (r2 + half_l * (r3 + r6));
    fa0 += sa * pc0;
    fa1 += sa * pc1;
    fa2 += sa * pc2;
    fb0 -= sb * pc0;
    fb1 -= sb * pc1;
    fb2 -= sb * pc2;
    // Moments carry Voxelyze's factor 1/2.
    const double twist = root_torsion[l] * r5;
    const double bn1 = rk * (half_l * r2 + sixth_l2 * (2.0 * r3 + r6)), bn2 = rk * (-half_l * r1 + sixth_l2 * (2.0 * r4 + r7));
    const double bp1 = rk * (half_l * r2 + sixth_l2 * (r3 + 2.0 * r6)), bp2 = rk * (-half_l * r1 + sixth_l2 * (r4 + 2.0 * r7));
    ma0 += 0.5 * sa * twist;
    ma1 -= 0.5 * sa * bn1;
    ma2 -= 0.5 * sa * bn2;
    mb0 -= 0.5 * sb * twist;
    mb1 -= 0.5 * sb * bp1;
    mb2 -= 0.5 * sb * bp2;

    // Link frame -> a's frame: R1^T v with R1 the rotation of (w1, 0, y1, z1); then world R v.
    const double s00 = 1.0 - 2.0 * (y1 * y1 + z1 * z1), s01 = -2.0 * w1 * z1, s02 = 2.0 * w1 * y1;
    const double s10 = 2.0 * w1 * z1, s11 = 1.0 - 2.0 * z1 * z1, s12 = 2.0 * y1 * z1;
    const double s20 = -2.0 * w1 * y1, s21 = 2.0 * y1 * z1, s22 = 1.0 - 2.0 * y1 * y1;
    const auto to_world = [&](double l0, double l1, double l2, std::size_t slot) {
      double v[3];
      v[world_index(0)] = s00 * l0 + s10 * l1 + s20 * l2;
      v[world_index(1)] = s01 * l0 + s11 * l1 + s21 * l2;
      v[world_index(2)] = s02 * l0 + s12 * l1 + s22 * l2;
      out[(slot + 0) * n + l] = r00 * v[0] + r01 * v[1] + r02 * v[2];
      out[(slot + 1) * n + l] = r10 * v[0] + r11 * v[1] + r12 * v[2];
      out[(slot + 2) * n + l] = r20 * v[0] + r21 * v[1] + r22 * v[2];
    };
    to_world(fa0, fa1, fa2, 0);
    to_world(fb0, fb1, fb2, 3);
    to_world(ma0, ma1, ma2, 6);
    to_world(mb0, mb1, mb2, 9);
  }
  if (any_beyond > 0.0) {
    for (std::size_t l = begin; l < end; ++l) {
      if (beyond[l] > 0.0) max_strain = std::max(max_strain, voxelyze_frame_link_exact<Axis>(l));
    }
  }
  add_link_results(begin, end);
  return max_strain;
}

template double SoftBody::add_voxelyze_frame_link_forces<0>(std::size_t, std::size_t);
template double SoftBody::add_voxelyze_frame_link_forces<1>(std::size_t, std::size_t);
template double SoftBody::add_voxelyze_frame_link_forces<2>(std::size_t, std::size_t);

}  // namespace evovox::softbody
