#include "evovox/softbody/soft_body.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "evovox/materials/input_error.h"

namespace evovox::softbody {

bool PhysicsOptions::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  const auto finite_nonnegative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!finite_nonnegative(gravity_m_per_s2)) return fail("gravity_m_per_s2 must be >= 0");
  if (!finite_nonnegative(bond_damping_ratio) || !finite_nonnegative(global_damping_ratio) ||
      !finite_nonnegative(collision_damping_ratio)) {
    return fail("damping ratios must be >= 0");
  }
  if (!(time_step_safety > 0.0 && time_step_safety <= 1.0)) return fail("time_step_safety must lie in (0, 1]");
  if (!finite_nonnegative(fixed_time_step_s)) return fail("fixed_time_step_s must be >= 0 (0: automatic)");
  if (!(actuation_frequency_hz > 0.0) || !std::isfinite(actuation_frequency_hz)) {
    return fail("actuation_frequency_hz must be > 0");
  }
  if (!finite_nonnegative(temperature_amplitude_k)) return fail("temperature_amplitude_k must be >= 0");
  if (!(min_rest_scale > 0.0 && min_rest_scale < 1.0)) return fail("min_rest_scale must lie in (0, 1)");
  if (!(divergence_strain > 0.0) || !std::isfinite(divergence_strain)) return fail("divergence_strain must be > 0");
  return true;
}

std::string_view to_string(SimulationStatus status) {
  switch (status) {
    case SimulationStatus::kRunning: return "running";
    case SimulationStatus::kCompleted: return "completed";
    case SimulationStatus::kDiverged: return "diverged";
  }
  return "unknown";
}

namespace {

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

// Springs in series: the stiffness of a link between two materials.
double series(double e1, double e2) { return 2.0 * e1 * e2 / (e1 + e2); }

// The constrained (Poisson-stiffened) modulus, which bounds the stiffest wave in a voxel.
double poisson_stiffened(double e, double nu) { return e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu)); }

}  // namespace

SoftBody::SoftBody(const VoxelLayout& layout, const MaterialLibrary& library, const PhysicsOptions& options,
                   std::vector<double> voxel_phase_rad)
    : options_(options), voxel_size_m_(layout.voxel_size_m()) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("physics options: " + error);
  if (layout.occupied_count() == 0) throw InputError("the robot has no voxel");
  if (layout.max_material_index() > library.size()) {
    throw InputError("the robot uses material " + std::to_string(layout.max_material_index()) + " but library '" +
                     library.name() + "' has " + std::to_string(library.size()));
  }
  if (!voxel_phase_rad.empty() && voxel_phase_rad.size() != layout.size().count()) {
    throw InputError("voxel phases: " + std::to_string(voxel_phase_rad.size()) + " values for " +
                     std::to_string(layout.size().count()) + " voxels");
  }
  const double L = voxel_size_m_;
  const GridSize g = layout.size();
  std::vector<int> index_of(g.count(), -1);
  int lowest_z = g.nz;
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        if (layout.at(x, y, z) != kEmptyVoxel) lowest_z = std::min(lowest_z, z);
      }
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        const MaterialIndex m = layout.at(x, y, z);
        if (m == kEmptyVoxel) continue;
        index_of[layout.linear_index(x, y, z)] = static_cast<int>(grid_.size());
        grid_.push_back({x, y, z});
        const Material& mat = library.at(m);
        VoxelMaterial vm{mat.youngs_modulus_pa, mat.poisson_ratio,   mat.density_kg_per_m3, mat.thermal_expansion_per_k,
                         mat.actuation_phase_rad, mat.static_friction, mat.kinetic_friction};
        material_.push_back(vm);
        phase_.push_back(vm.actuation_phase_rad +
                         (voxel_phase_rad.empty() ? 0.0 : voxel_phase_rad[layout.linear_index(x, y, z)]));
        px_.push_back((x + 0.5) * L);
        py_.push_back((y + 0.5) * L);
        pz_.push_back((z - lowest_z + 0.5) * L);
      }
  const std::size_t n = grid_.size();
  for (auto* v : {&mx_, &my_, &mz_, &qx_, &qy_, &qz_, &lx_, &ly_, &lz_, &fx_, &fy_, &fz_, &tx_, &ty_, &tz_, &ex_, &ey_,
                  &ez_, &mass_, &inertia_, &floor_stiffness_, &floor_damping_, &global_damping_, &global_rot_damping_}) {
    v->assign(n, 0.0);
  }
  qw_.assign(n, 1.0);
  scale_.assign(n, 1.0);
  in_contact_.assign(n, 0);
  sliding_.assign(n, 0);
  fixed_.assign(n, 0);
  stuck_.assign(n, 0);

  double k_max = 0.0;
  double m_min = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const VoxelMaterial& vm = material_[i];
    mass_[i] = vm.density_kg_per_m3 * L * L * L;
    inertia_[i] = mass_[i] * L * L / 6.0;
    total_mass_ += mass_[i];
    const double k = vm.youngs_modulus_pa * L;
    floor_stiffness_[i] = k;
    floor_damping_[i] = 2.0 * options_.collision_damping_ratio * std::sqrt(mass_[i] * k);
    global_damping_[i] = 2.0 * options_.global_damping_ratio * std::sqrt(mass_[i] * k);
    global_rot_damping_[i] = 2.0 * options_.global_damping_ratio * std::sqrt(inertia_[i] * k * L * L / 6.0);
    m_min = std::min(m_min, mass_[i]);
    k_max = std::max(k_max, poisson_stiffened(vm.youngs_modulus_pa, vm.poisson_ratio) * L);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const auto [x, y, z] = grid_[i];
    for (int axis = 0; axis < 3; ++axis) {
      std::array<int, 3> c{x, y, z};
      c[static_cast<std::size_t>(axis)] += 1;
      if (!layout.contains(c[0], c[1], c[2])) continue;
      const int j = index_of[layout.linear_index(c[0], c[1], c[2])];
      if (j < 0) continue;
      const VoxelMaterial& ma = material_[i];
      const VoxelMaterial& mb = material_[static_cast<std::size_t>(j)];
      const double e = series(ma.youngs_modulus_pa, mb.youngs_modulus_pa);
      const double nu = 0.5 * (ma.poisson_ratio + mb.poisson_ratio);
      Link link;
      link.a = static_cast<std::uint32_t>(i);
      link.b = static_cast<std::uint32_t>(j);
      link.axis = static_cast<std::uint8_t>(axis);
      link.axial = e * L;
      link.torsion = e / (2.0 * (1.0 + nu)) * L * L * L / 6.0;
      // The link damps the relative motion of its two voxels, whose oscillator has the reduced
      // mass: zeta = 1 is then critical damping of that motion.
      const double m = mass_[i] * mass_[static_cast<std::size_t>(j)] / (mass_[i] + mass_[static_cast<std::size_t>(j)]);
      link.damping = 2.0 * options_.bond_damping_ratio * std::sqrt(m * link.axial);
      link.rot_damping = 2.0 * options_.bond_damping_ratio * std::sqrt(m * L * L / 6.0 * (e * L * L * L / 6.0));
      links_.push_back(link);
    }
  }
  std::vector<int> link_count(n, 0);
  for (const Link& link : links_) {
    ++link_count[link.a];
    ++link_count[link.b];
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (link_count[i] < 6) surface_.push_back(static_cast<std::uint32_t>(i));
  }
  std::stable_sort(links_.begin(), links_.end(), [](const Link& l, const Link& r) { return l.axis < r.axis; });
  for (int axis = 0; axis <= 3; ++axis) {
    axis_begin_[static_cast<std::size_t>(axis)] = static_cast<std::size_t>(
        std::count_if(links_.begin(), links_.end(), [axis](const Link& l) { return l.axis < axis; }));
  }
  damping_diagonal_ = global_damping_;
  rot_damping_diagonal_ = global_rot_damping_;
  for (const Link& link : links_) {
    damping_diagonal_[link.a] += link.damping;
    damping_diagonal_[link.b] += link.damping;
    rot_damping_diagonal_[link.a] += link.rot_damping;
    rot_damping_diagonal_[link.b] += link.rot_damping;
  }
  // Very compliant or heavy materials would allow steps longer than the actuation itself; the
  // step also resolves each actuation period with at least kStepsPerActuationPeriod steps.
  constexpr double kStepsPerActuationPeriod = 50.0;
  dt_ = options_.fixed_time_step_s > 0.0
            ? options_.fixed_time_step_s
            : std::min(options_.time_step_safety / (2.0 * std::numbers::pi * std::sqrt(k_max / m_min)),
                       1.0 / (kStepsPerActuationPeriod * options_.actuation_frequency_hz));
  inv_mass_.resize(n);
  inv_inertia_.resize(n);
  damping_relax_.resize(n);
  rot_damping_relax_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    inv_mass_[i] = 1.0 / mass_[i];
    inv_inertia_[i] = 1.0 / inertia_[i];
    damping_relax_[i] = 1.0 / (1.0 + dt_ * damping_diagonal_[i] * inv_mass_[i]);
    rot_damping_relax_[i] = 1.0 / (1.0 + dt_ * rot_damping_diagonal_[i] * inv_inertia_[i]);
  }
  for (auto* v : {&vx_, &vy_, &vz_, &wx_, &wy_, &wz_}) v->assign(n, 0.0);
  phase_index_.resize(n);
  actuation_amplitude_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    actuation_amplitude_[i] = material_[i].thermal_expansion_per_k * options_.temperature_amplitude_k;
    const auto found = std::find(phases_.begin(), phases_.end(), phase_[i]);
    phase_index_[i] = static_cast<std::uint32_t>(found - phases_.begin());
    if (found == phases_.end()) phases_.push_back(phase_[i]);
  }
  phase_sine_.assign(phases_.size(), 0.0);
}

Vec3 SoftBody::velocity(std::size_t i) const { return {mx_[i] / mass_[i], my_[i] / mass_[i], mz_[i] / mass_[i]}; }

void SoftBody::set_external_force(std::size_t i, const Vec3& f) {
  ex_[i] = f[0];
  ey_[i] = f[1];
  ez_[i] = f[2];
}

void SoftBody::set_velocity(std::size_t i, const Vec3& v) {
  mx_[i] = v[0] * mass_[i];
  my_[i] = v[1] * mass_[i];
  mz_[i] = v[2] * mass_[i];
}

void SoftBody::set_fixed(std::size_t i) {
  fixed_[i] = 1;
  mx_[i] = my_[i] = mz_[i] = 0.0;
  lx_[i] = ly_[i] = lz_[i] = 0.0;
}

void SoftBody::set_angular_velocity(std::size_t i, const Vec3& w) {
  lx_[i] = w[0] * inertia_[i];
  ly_[i] = w[1] * inertia_[i];
  lz_[i] = w[2] * inertia_[i];
}

Vec3 SoftBody::centre_of_mass() const {
  Vec3 c{0, 0, 0};
  for (std::size_t i = 0; i < mass_.size(); ++i) {
    c[0] += mass_[i] * px_[i];
    c[1] += mass_[i] * py_[i];
    c[2] += mass_[i] * pz_[i];
  }
  for (double& v : c) v /= total_mass_;
  return c;
}

Vec3 SoftBody::linear_momentum() const {
  Vec3 p{0, 0, 0};
  for (std::size_t i = 0; i < mass_.size(); ++i) {
    p[0] += mx_[i];
    p[1] += my_[i];
    p[2] += mz_[i];
  }
  return p;
}

Vec3 SoftBody::angular_momentum() const {
  Vec3 h{0, 0, 0};
  for (std::size_t i = 0; i < mass_.size(); ++i) {
    const Vec3 r = cross({px_[i], py_[i], pz_[i]}, {mx_[i], my_[i], mz_[i]});
    h[0] += r[0] + lx_[i];
    h[1] += r[1] + ly_[i];
    h[2] += r[2] + lz_[i];
  }
  return h;
}

double SoftBody::kinetic_energy_j() const {
  double e = 0.0;
  for (std::size_t i = 0; i < mass_.size(); ++i) {
    e += 0.5 * (mx_[i] * mx_[i] + my_[i] * my_[i] + mz_[i] * mz_[i]) / mass_[i];
    e += 0.5 * (lx_[i] * lx_[i] + ly_[i] * ly_[i] + lz_[i] * lz_[i]) / inertia_[i];
  }
  return e;
}


double SoftBody::potential_energy_j() const {
  double e = 0.0;
  for (std::size_t i = 0; i < mass_.size(); ++i) {
    e += mass_[i] * options_.gravity_m_per_s2 * pz_[i];
    if (options_.floor) {
      const double penetration = 0.5 * scale_[i] * voxel_size_m_ - pz_[i];
      if (penetration > 0.0) e += 0.5 * floor_stiffness_[i] * penetration * penetration;
    }
  }
  for (const Link& link : links_) {
    Quat qa{qw_[link.a], qx_[link.a], qy_[link.a], qz_[link.a]};
    Quat qb{qw_[link.b], qx_[link.b], qy_[link.b], qz_[link.b]};
    if (qa.w * qb.w + qa.x * qb.x + qa.y * qb.y + qa.z * qb.z < 0.0) qb = {-qb.w, -qb.x, -qb.y, -qb.z};
    Quat mid{qa.w + qb.w, qa.x + qb.x, qa.y + qb.y, qa.z + qb.z};
    const double norm = std::sqrt(mid.w * mid.w + mid.x * mid.x + mid.y * mid.y + mid.z * mid.z);
    mid = {mid.w / norm, mid.x / norm, mid.y / norm, mid.z / norm};
    const Quat inv = conj(mid);
    const Vec3 d = to_local(rotate(inv, {px_[link.b] - px_[link.a], py_[link.b] - py_[link.a], pz_[link.b] - pz_[link.a]}),
                            link.axis);
    const Vec3 ta = to_local(rotation_vector(mul(inv, qa)), link.axis);
    const Vec3 tb = to_local(rotation_vector(mul(inv, qb)), link.axis);
    const double rest = 0.5 * (scale_[link.a] + scale_[link.b]) * voxel_size_m_;
    const double stretch = d[0] - rest;
    e += 0.5 * link.axial * stretch * stretch;
    e += 0.5 * link.torsion * (tb[0] - ta[0]) * (tb[0] - ta[0]);
    // Bending in each plane: 1/2 u^T K u with u = (transverse offset, theta_a, theta_b).
    const auto plane = [&](double v, double t1, double t2) {
      const double shear = link.axial, coupling = link.axial * voxel_size_m_ / 2.0;
      const double bending = link.axial * voxel_size_m_ * voxel_size_m_ / 6.0;
      return 0.5 * (shear * v * v - 2.0 * coupling * v * (t1 + t2) + bending * (2.0 * t1 * t1 + 2.0 * t1 * t2 + 2.0 * t2 * t2));
    };
    e += plane(d[1], ta[2], tb[2]);
    e += plane(d[2], -ta[1], -tb[1]);
  }
  return e;
}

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
    const Quat qa{qw[a], qx[a], qy[a], qz[a]};
    Quat qb{qw[b], qx[b], qy[b], qz[b]};
    if (qa.w * qb.w + qa.x * qb.x + qa.y * qb.y + qa.z * qb.z < 0.0) qb = {-qb.w, -qb.x, -qb.y, -qb.z};
    // The frame halfway between the two orientations, normalise(qa + qb) = qa sqrt(qa^-1 qb),
    // keeps the link symmetric in a and b, and rigid motions of the pair produce no force. In it
    // the two ends are rotated by exactly opposite amounts: theta_a = -theta_b.
    Quat mid{qa.w + qb.w, qa.x + qb.x, qa.y + qb.y, qa.z + qb.z};
    const double inv_norm = 1.0 / std::sqrt(mid.w * mid.w + mid.x * mid.x + mid.y * mid.y + mid.z * mid.z);
    mid = {mid.w * inv_norm, mid.x * inv_norm, mid.y * inv_norm, mid.z * inv_norm};
    const Quat inv = conj(mid);
    const Vec3 dw{px[b] - px[a], py[b] - py[a], pz[b] - pz[a]};
    // The frame's rotation matrix, used three times below (cheaper than three quaternion rotations).
    const double xx = mid.x * mid.x, yy = mid.y * mid.y, zz = mid.z * mid.z;
    const double xy = mid.x * mid.y, xz = mid.x * mid.z, yz = mid.y * mid.z;
    const double wx = mid.w * mid.x, wy = mid.w * mid.y, wz = mid.w * mid.z;
    const double r00 = 1.0 - 2.0 * (yy + zz), r01 = 2.0 * (xy - wz), r02 = 2.0 * (xz + wy);
    const double r10 = 2.0 * (xy + wz), r11 = 1.0 - 2.0 * (xx + zz), r12 = 2.0 * (yz - wx);
    const double r20 = 2.0 * (xz - wy), r21 = 2.0 * (yz + wx), r22 = 1.0 - 2.0 * (xx + yy);
    const auto to_frame = [&](const Vec3& v) {  // R^T v
      return Vec3{r00 * v[0] + r10 * v[1] + r20 * v[2], r01 * v[0] + r11 * v[1] + r21 * v[2],
                  r02 * v[0] + r12 * v[1] + r22 * v[2]};
    };
    const auto from_frame = [&](const Vec3& v) {  // R v
      return Vec3{r00 * v[0] + r01 * v[1] + r02 * v[2], r10 * v[0] + r11 * v[1] + r12 * v[2],
                  r20 * v[0] + r21 * v[1] + r22 * v[2]};
    };
    const Vec3 d = to_local<Axis>(to_frame(dw));
    const Vec3 t = to_local<Axis>(rotation_vector(mul(inv, qb)));  // theta_b; theta_a = -t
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

    const Vec3 fb = from_frame(to_world<Axis>(force_b));
    const Vec3 ma = from_frame(to_world<Axis>(moment_a));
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
  if (actuate) {
    // One sine per distinct phase (a handful of materials, unless voxels carry their own).
    const double omega_t = 2.0 * std::numbers::pi * options_.actuation_frequency_hz * actuation_time_s_;
    for (std::size_t k = 0; k < phases_.size(); ++k) phase_sine_[k] = std::sin(omega_t + phases_[k]);
    for (std::size_t i = 0; i < n; ++i) {
      const double strain = actuation_amplitude_[i] * phase_sine_[phase_index_[i]];
      scale_[i] = std::max(options_.min_rest_scale, 1.0 + strain);
    }
  }
  // Links are sorted by axis, so each block runs with its local frame fixed at compile time.
  max_strain_seen_ = std::max({add_link_forces<0>(axis_begin_[0], axis_begin_[1]),
                               add_link_forces<1>(axis_begin_[1], axis_begin_[2]),
                               add_link_forces<2>(axis_begin_[2], axis_begin_[3])});
  if (options_.self_collision || !obstacle_x_.empty()) add_collision_forces();
  if (options_.floor) {
    for (std::size_t i = 0; i < n; ++i) add_floor_forces(i);
  }
}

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

void SoftBody::diverge(const std::string& reason) {
  if (status_ == SimulationStatus::kDiverged) return;
  status_ = SimulationStatus::kDiverged;
  divergence_reason_ = reason;
  divergence_time_s_ = time_s_;
}

void SoftBody::step(bool actuate) {
  if (status_ == SimulationStatus::kDiverged) return;
  compute_forces(actuate);
  if (!(max_strain_seen_ <= options_.divergence_strain)) {  // also catches NaN
    char buffer[160];
    std::snprintf(buffer, sizeof buffer, "a link strain or floor penetration (in voxel sizes) of %.3g exceeds the divergence bound %.3g", max_strain_seen_,
                  options_.divergence_strain);
    diverge(buffer);
    return;
  }
  integrate();
  time_s_ += dt_;
  if (actuate) actuation_time_s_ += dt_;
  ++steps_;
}

SimulationStatus SoftBody::check_divergence() {
  if (status_ == SimulationStatus::kDiverged) return status_;
  double check = 0.0;
  for (std::size_t i = 0; i < mass_.size(); ++i) check += px_[i] + py_[i] + pz_[i] + lx_[i] + ly_[i] + lz_[i];
  if (!std::isfinite(check)) {
    diverge("a position or angular momentum became non-finite");
    return status_;
  }
  // The forces of the current state, for their strains only: the accumulators are rebuilt by
  // the next step anyway.
  compute_forces(false);
  if (!(max_strain_seen_ <= options_.divergence_strain)) {
    char buffer[160];
    std::snprintf(buffer, sizeof buffer, "a link strain or floor penetration (in voxel sizes) of %.3g exceeds the divergence bound %.3g", max_strain_seen_,
                  options_.divergence_strain);
    diverge(buffer);
  }
  return status_;
}

SimulationStatus SoftBody::run_until(double time_s, bool actuate) {
  while (status_ != SimulationStatus::kDiverged && time_s_ + 0.5 * dt_ < time_s) step(actuate);
  return status_ == SimulationStatus::kDiverged ? status_ : SimulationStatus::kRunning;
}

}  // namespace evovox::softbody
