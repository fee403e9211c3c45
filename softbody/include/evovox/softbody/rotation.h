#pragma once
// Rotations of the soft-body simulator, in one place: unit quaternions for voxel orientations,
// rotation vectors for the bending and twisting of links, and the cyclic frames that put a
// link's axis along local x. Written out rather than through Eigen::Quaterniond because they
// run in the innermost loop on structure-of-arrays state (one call per link and step); the
// tests check each against Eigen.

#include <cmath>

#include "evovox/softbody/soft_body.h"

namespace evovox::softbody::rotation {

struct Quat {
  double w = 1, x = 0, y = 0, z = 0;
};

inline Quat mul(const Quat& a, const Quat& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}
inline Quat conj(const Quat& q) { return {q.w, -q.x, -q.y, -q.z}; }

// R(q) v.
inline Vec3 rotate(const Quat& q, const Vec3& v) {
  // t = 2 u x v; v' = v + w t + u x t
  const double tx = 2.0 * (q.y * v[2] - q.z * v[1]);
  const double ty = 2.0 * (q.z * v[0] - q.x * v[2]);
  const double tz = 2.0 * (q.x * v[1] - q.y * v[0]);
  return {v[0] + q.w * tx + (q.y * tz - q.z * ty), v[1] + q.w * ty + (q.z * tx - q.x * tz),
          v[2] + q.w * tz + (q.x * ty - q.y * tx)};
}

// The rotation vector (axis times angle, rad) of a unit quaternion, angle in [0, pi].
inline Vec3 rotation_vector(Quat q) {
  if (q.w < 0.0) q = {-q.w, -q.x, -q.y, -q.z};
  const double s2 = q.x * q.x + q.y * q.y + q.z * q.z;
  double k;
  if (s2 < 2.5e-3) {
    // angle / s = 2 asin(s) / s, by its series (error below 1e-12 for s < 0.05).
    k = 2.0 * (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0 + s2 * (5.0 / 112.0))));
  } else {
    const double s = std::sqrt(s2);
    k = 2.0 * std::atan2(s, q.w) / s;
  }
  return {k * q.x, k * q.y, k * q.z};
}

// One step of an orientation: q <- normalise(q + (0, h) q) with h = dt/2 omega (world frame),
// the first-order update both integrators use.
inline void advance_orientation(double& qw, double& qx, double& qy, double& qz, double hx, double hy, double hz) {
  const double nw = qw - hx * qx - hy * qy - hz * qz;
  const double nx = qx + hx * qw + hy * qz - hz * qy;
  const double ny = qy - hx * qz + hy * qw + hz * qx;
  const double nz = qz + hx * qy - hy * qx + hz * qw;
  const double inv = 1.0 / std::sqrt(nw * nw + nx * nx + ny * ny + nz * nz);
  qw = nw * inv;
  qx = nx * inv;
  qy = ny * inv;
  qz = nz * inv;
}

inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// World vector -> link-local coordinates with the link axis as local x (a cyclic permutation,
// so the frame stays right-handed), and back.
template <int Axis>
inline Vec3 to_local(const Vec3& v) {
  return {v[Axis], v[(Axis + 1) % 3], v[(Axis + 2) % 3]};
}
template <int Axis>
inline Vec3 to_world(const Vec3& v) {
  Vec3 w{};
  w[Axis] = v[0];
  w[(Axis + 1) % 3] = v[1];
  w[(Axis + 2) % 3] = v[2];
  return w;
}
inline Vec3 to_local(const Vec3& v, int axis) {
  return axis == 0 ? to_local<0>(v) : axis == 1 ? to_local<1>(v) : to_local<2>(v);
}

}  // namespace evovox::softbody::rotation
