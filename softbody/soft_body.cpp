#include "evovox/softbody/soft_body.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "evovox/materials/input_error.h"
#include "evovox/softbody/rotation.h"
#include "moduli.h"

namespace evovox::softbody {

using namespace rotation;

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
  if (time_step_safety && !(*time_step_safety > 0.0 && *time_step_safety <= 1.0)) {
    return fail("time_step_safety must lie in (0, 1]");
  }
  if (!finite_nonnegative(fixed_time_step_s)) return fail("fixed_time_step_s must be >= 0 (0: automatic)");
  if (!(actuation_frequency_hz > 0.0) || !std::isfinite(actuation_frequency_hz)) {
    return fail("actuation_frequency_hz must be > 0");
  }
  if (!finite_nonnegative(temperature_amplitude_k)) return fail("temperature_amplitude_k must be >= 0");
  if (driven_strain_amplitude && !(*driven_strain_amplitude > 0.0 && *driven_strain_amplitude < 1.0)) {
    return fail("driven_strain_amplitude must lie in (0, 1)");
  }
  if (!(min_rest_scale > 0.0 && min_rest_scale < 1.0)) return fail("min_rest_scale must lie in (0, 1)");
  if (!(divergence_strain > 0.0) || !std::isfinite(divergence_strain)) return fail("divergence_strain must be > 0");
  return true;
}

std::string_view to_string(PhysicsModel model) {
  switch (model) {
    case PhysicsModel::kVoxelyze: return "voxelyze";
    case PhysicsModel::kVoxelyzeMidFrame: return "voxelyze-mid-frame";
    case PhysicsModel::kVoxelyzeCorrected: return "voxelyze-corrected";
    case PhysicsModel::kClassic: return "classic";
  }
  return "unknown";
}

PhysicsModel parse_physics_model(std::string_view text, const std::string& field) {
  for (PhysicsModel m : {PhysicsModel::kVoxelyze, PhysicsModel::kVoxelyzeMidFrame, PhysicsModel::kVoxelyzeCorrected,
                         PhysicsModel::kClassic}) {
    if (text == to_string(m)) return m;
  }
  throw InputError(field + ": unknown physics model '" + std::string(text) +
                   "' (allowed: voxelyze, voxelyze-mid-frame, voxelyze-corrected, classic)");
}

std::string recorded_physics_name(const std::string& name, bool has_revision) {
  return name == "voxelyze" && !has_revision ? std::string(to_string(PhysicsModel::kVoxelyzeMidFrame)) : name;
}

double PhysicsOptions::time_step_fraction() const {
  if (time_step_safety) return *time_step_safety;
  switch (model) {
    case PhysicsModel::kVoxelyze:
    case PhysicsModel::kVoxelyzeMidFrame: return kVoxelyzeTimeStepSafety;
    case PhysicsModel::kVoxelyzeCorrected: return kVoxelyzeCorrectedTimeStepSafety;
    case PhysicsModel::kClassic: return kClassicTimeStepSafety;
  }
  return kVoxelyzeTimeStepSafety;
}

void SoftBody::require_step_budget(double simulated_time_s) const {
  const double steps = simulated_time_s / dt_;
  if (steps <= kMaxSimulationSteps) return;
  char text[240];
  std::snprintf(text, sizeof text,
                "the simulation would take %.3g steps (%.6g s at a time step of %.3g s set by the stiffest material and "
                "the voxel size), more than the %.0e allowed; shorten it or use softer materials",
                steps, simulated_time_s, dt_, kMaxSimulationSteps);
  throw InputError(text);
}

std::string_view to_string(SimulationStatus status) {
  switch (status) {
    case SimulationStatus::kRunning: return "running";
    case SimulationStatus::kCompleted: return "completed";
    case SimulationStatus::kDiverged: return "diverged";
  }
  return "unknown";
}


SoftBody::SoftBody(const VoxelLayout& layout, const MaterialLibrary& library, const PhysicsOptions& options,
                   std::vector<double> voxel_phase_rad)
    : options_(options),
      voxel_size_m_(layout.voxel_size_m()),
      voxelyze_(options.model != PhysicsModel::kClassic),
      floor_pulls_(options.model == PhysicsModel::kVoxelyze || options.model == PhysicsModel::kVoxelyzeMidFrame),
      voxelyze_frames_(options.model == PhysicsModel::kVoxelyze),
      equal_damping_ends_(options.model == PhysicsModel::kVoxelyzeCorrected) {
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
    floor_damping_[i] = 2.0 * options_.collision_damping_ratio * std::sqrt(mass_[i] * k);
    global_damping_[i] = 2.0 * options_.global_damping_ratio * std::sqrt(mass_[i] * k);
    if (voxelyze_) {
      // Voxelyze: the floor spring is E A / (L / 2) = 2 E L; rotational damping 2 zeta sqrt(I E L^3).
      floor_stiffness_[i] = 2.0 * k;
      global_rot_damping_[i] = 2.0 * options_.global_damping_ratio * std::sqrt(inertia_[i] * k * L * L);
      if (vm.poisson_ratio != 0.0) any_poisson_ = true;
    } else {
      floor_stiffness_[i] = k;
      global_rot_damping_[i] = 2.0 * options_.global_damping_ratio * std::sqrt(inertia_[i] * k * L * L / 6.0);
      k_max = std::max(k_max, poisson_stiffened(vm.youngs_modulus_pa, vm.poisson_ratio) * L);
    }
    m_min = std::min(m_min, mass_[i]);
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
      // Voxelyze's link material: E in series, and nu chosen so that E_hat is in series too
      // (E / E_hat = (1 + nu) (1 - 2 nu) solved for nu).
      link.youngs_modulus_pa = e;
      if (ma.poisson_ratio != 0.0 || mb.poisson_ratio != 0.0) {
        const double eh = series(e_hat(ma.youngs_modulus_pa, ma.poisson_ratio), e_hat(mb.youngs_modulus_pa, mb.poisson_ratio));
        link.poisson_ratio = std::sqrt((eh - e) / (2.0 * eh) + 0.0625) - 0.25;
      }
      link.e_hat_pa = e_hat(e, link.poisson_ratio);
      const double ratio = mb.youngs_modulus_pa / ma.youngs_modulus_pa;
      link.end_share_a = 2.0 / (1.0 + ratio);
      link.end_share_b = 2.0 * ratio / (1.0 + ratio);
      if (voxelyze_) link.torsion = e / (2.0 * (1.0 + link.poisson_ratio)) * L * L * L / 6.0;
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
  actuation_amplitude_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double cte = material_[i].thermal_expansion_per_k;
    actuation_amplitude_[i] = !options_.driven_strain_amplitude ? cte * options_.temperature_amplitude_k
                              : cte != 0.0                     ? *options_.driven_strain_amplitude
                                                                : 0.0;
  }
  if (options_.driven_strain_amplitude) driven_strain_.assign(n, 0.0);
  double omega2_max = k_max / m_min;  // classic: the stiffest material on the lightest voxel
  if (voxelyze_) {
    // Voxelyze's recommendedTimeStep: the largest k / m over the links, k the link's axial
    // stiffness E_hat A / rest, m the lighter voxel; at the most contracted rest length
    // actuation reaches. A voxel without links: E L / m.
    omega2_max = 0.0;
    for (const Link& link : links_) {
      const double contraction =
          0.5 * (std::abs(actuation_amplitude_[link.a]) + std::abs(actuation_amplitude_[link.b]));
      const double rest = std::max(options_.min_rest_scale, 1.0 - contraction) * L;
      const double k = link.e_hat_pa * L * L / rest;
      omega2_max = std::max(omega2_max, k / std::min(mass_[link.a], mass_[link.b]));
    }
    if (links_.empty()) {
      for (std::size_t i = 0; i < n; ++i) omega2_max = std::max(omega2_max, material_[i].youngs_modulus_pa * L / mass_[i]);
    }
  }
  dt_ = options_.fixed_time_step_s > 0.0
            ? options_.fixed_time_step_s
            : std::min(options_.time_step_fraction() / (2.0 * std::numbers::pi * std::sqrt(omega2_max)),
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
  for (std::size_t i = 0; i < n; ++i) {
    const auto found = std::find(phases_.begin(), phases_.end(), phase_[i]);
    phase_index_[i] = static_cast<std::uint32_t>(found - phases_.begin());
    if (found == phases_.end()) phases_.push_back(phase_[i]);
  }
  phase_sine_.assign(phases_.size(), 0.0);
  if (voxelyze_) {
    link_previous_.assign((voxelyze_frames_ ? 8 : 6) * links_.size(), 0.0);
    if (voxelyze_frames_) {
      link_small_angle_.assign(links_.size(), 1.0);  // as Voxelyze's CVX_Link::reset
      link_history_.assign(links_.size(), 0.0);
      link_damped_.assign(links_.size(), 0.0);
    }
    link_force_.assign(12 * links_.size(), 0.0);
    link_beyond_series_.assign(links_.size(), 0.0);
    link_end_strain_.assign(2 * links_.size(), 0.0);
    poisson_strain_.assign(3 * n, 0.0);
    sqrt_mass_.resize(n);
    for (std::size_t i = 0; i < n; ++i) sqrt_mass_[i] = std::sqrt(mass_[i]);
    floor_fx_.assign(n, 0.0);
    floor_fy_.assign(n, 0.0);
    stuck_.assign(n, 1);  // Voxelyze starts every voxel in static friction
    std::array<std::int32_t, 6> none;
    none.fill(-1);
    voxel_links_.assign(n, none);
    for (std::size_t l = 0; l < links_.size(); ++l) {
      Link& link = links_[l];
      link.root_axial = std::sqrt(link.axial);
      link.root_torsion = std::sqrt(link.torsion * L * L / 6.0);
      link.damping_a = options_.bond_damping_ratio * sqrt_mass_[link.a];
      link.damping_b = options_.bond_damping_ratio * sqrt_mass_[link.b];
      if (equal_damping_ends_) link.damping_a = link.damping_b = 0.5 * (link.damping_a + link.damping_b);
      LinkColumns& c = link_columns_;
      c.a.push_back(link.a);
      c.b.push_back(link.b);
      c.axial.push_back(link.axial);
      c.torsion.push_back(link.torsion);
      c.poisson_ratio.push_back(link.poisson_ratio);
      c.e_hat_pa.push_back(link.e_hat_pa);
      c.end_share_a.push_back(link.end_share_a);
      c.end_share_b.push_back(link.end_share_b);
      c.root_axial.push_back(link.root_axial);
      c.root_torsion.push_back(link.root_torsion);
      c.damping_a.push_back(link.damping_a);
      c.damping_b.push_back(link.damping_b);
      voxel_links_[link.a][2 * link.axis] = static_cast<std::int32_t>(l);
      voxel_links_[link.b][2 * link.axis + 1] = static_cast<std::int32_t>(l);
    }
  }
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
    e += voxelyze_ ? voxelyze_axial_energy(link, stretch, rest) : 0.5 * link.axial * stretch * stretch;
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

void SoftBody::diverge(const std::string& reason) {
  if (status_ == SimulationStatus::kDiverged) return;
  status_ = SimulationStatus::kDiverged;
  divergence_reason_ = reason;
  divergence_time_s_ = time_s_;
}

void SoftBody::step(bool actuate) {
  if (status_ == SimulationStatus::kDiverged) return;
  if (voxelyze_) {
    max_strain_seen_ = 0.0;
    step_voxelyze(actuate);
  } else {
    compute_forces(actuate);
  }
  if (!(max_strain_seen_ <= options_.divergence_strain)) {  // also catches NaN
    char buffer[160];
    std::snprintf(buffer, sizeof buffer, "a link strain or floor penetration (in voxel sizes) of %.3g exceeds the divergence bound %.3g", max_strain_seen_,
                  options_.divergence_strain);
    diverge(buffer);
    return;
  }
  if (voxelyze_) {
    integrate_voxelyze();
  } else {
    integrate();
  }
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
  // the next step anyway, and the Voxelyze models' damping and friction state is put back.
  if (voxelyze_) {
    const std::vector<double> previous = link_previous_;
    const std::vector<double> small_angle = link_small_angle_, history = link_history_;
    const std::vector<double> strains = link_end_strain_, poisson = poisson_strain_;
    const std::vector<std::uint8_t> stuck = stuck_, contact = in_contact_;
    const bool valid = damping_rates_valid_;
    max_strain_seen_ = 0.0;
    step_voxelyze(false);
    link_previous_ = previous;
    link_small_angle_ = small_angle;
    link_history_ = history;
    link_end_strain_ = strains;
    poisson_strain_ = poisson;
    stuck_ = stuck;
    in_contact_ = contact;
    damping_rates_valid_ = valid;
  } else {
    compute_forces(false);
  }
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

std::string SoftBody::divergence_message() const {
  char at[64];
  std::snprintf(at, sizeof at, " at t = %.4f s", divergence_time_s_);
  return "diverged: " + divergence_reason_ + at;
}

}  // namespace evovox::softbody
