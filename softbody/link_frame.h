#pragma once
// The deformation of one link, measured in the frame halfway between its two voxels'
// orientations (normalise(q_a + q_b) = q_a sqrt(q_a^-1 q_b)): the frame keeps the link symmetric
// in a and b, rigid motions of the pair give no deformation, and in it the two ends are rotated
// by exactly opposite amounts (theta_a = -theta_b). Shared by every physics model's link forces.

#include <cmath>

#include "evovox/softbody/rotation.h"

namespace evovox::softbody {

template <int Axis>
struct LinkFrame {
  // Rotation matrix of the mid frame (world = R local).
  double r00, r01, r02, r10, r11, r12, r20, r21, r22;
  Vec3 d;  // b - a in link-local coordinates (x along the link axis), m
  Vec3 t;  // rotation of b in the mid frame (theta_b; theta_a = -t), link-local, rad

  LinkFrame(rotation::Quat qa, rotation::Quat qb, const Vec3& b_minus_a) {
    using namespace rotation;
    if (qa.w * qb.w + qa.x * qb.x + qa.y * qb.y + qa.z * qb.z < 0.0) qb = {-qb.w, -qb.x, -qb.y, -qb.z};
    Quat mid{qa.w + qb.w, qa.x + qb.x, qa.y + qb.y, qa.z + qb.z};
    const double inv_norm = 1.0 / std::sqrt(mid.w * mid.w + mid.x * mid.x + mid.y * mid.y + mid.z * mid.z);
    mid = {mid.w * inv_norm, mid.x * inv_norm, mid.y * inv_norm, mid.z * inv_norm};
    // The matrix is used several times per link: cheaper than repeated quaternion rotations.
    const double xx = mid.x * mid.x, yy = mid.y * mid.y, zz = mid.z * mid.z;
    const double xy = mid.x * mid.y, xz = mid.x * mid.z, yz = mid.y * mid.z;
    const double wx = mid.w * mid.x, wy = mid.w * mid.y, wz = mid.w * mid.z;
    r00 = 1.0 - 2.0 * (yy + zz), r01 = 2.0 * (xy - wz), r02 = 2.0 * (xz + wy);
    r10 = 2.0 * (xy + wz), r11 = 1.0 - 2.0 * (xx + zz), r12 = 2.0 * (yz - wx);
    r20 = 2.0 * (xz - wy), r21 = 2.0 * (yz + wx), r22 = 1.0 - 2.0 * (xx + yy);
    d = to_local<Axis>(to_frame(b_minus_a));
    t = to_local<Axis>(rotation_vector(mul(conj(mid), qb)));
  }
  Vec3 to_frame(const Vec3& v) const {  // R^T v
    return {r00 * v[0] + r10 * v[1] + r20 * v[2], r01 * v[0] + r11 * v[1] + r21 * v[2],
            r02 * v[0] + r12 * v[1] + r22 * v[2]};
  }
  Vec3 from_frame(const Vec3& v) const {  // R v
    return {r00 * v[0] + r01 * v[1] + r02 * v[2], r10 * v[0] + r11 * v[1] + r12 * v[2],
            r20 * v[0] + r21 * v[1] + r22 * v[2]};
  }
  // A link-local vector in world coordinates.
  Vec3 to_world_vector(const Vec3& local) const { return from_frame(rotation::to_world<Axis>(local)); }
};

}  // namespace evovox::softbody
