#pragma once
// A Voxelyze-class soft-body simulator, written fresh after Hiller & Lipson's published model:
// every voxel is a point mass with an orientation, joined to its face neighbours by elastic
// Euler-Bernoulli beams; muscle voxels change their rest size with a global sinusoidal
// "temperature"; a floor pushes back and holds with Coulomb friction; gravity pulls down.
// Four models (PhysicsModel): Voxelyze's own, term by term (the default, what VoxCad, evosoro and
// voxcraft users get), the same measured in a symmetric link frame (kept for earlier records),
// the same with Voxelyze's unphysical terms corrected, and evovox's first model.
// docs/soft-robots.md lists every term of each. SI units throughout (m, kg, s, N, Pa, rad).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::softbody {

using Vec3 = std::array<double, 3>;

enum class PhysicsModel {
  // Voxelyze's model term by term (jonhiller/Voxelyze, read in its source; see
  // ../shared/reference/voxelyze/README.md): Poisson's ratio in the stress and in the cross
  // section, axial force sigma A with the nominal area, bond damping on the rate of the link's
  // deformation (explicit, each end with its own voxel's mass), a floor spring 2 E L whose force
  // k x - c v may pull, static friction against the spring part, the step rule
  // 1 / (2 pi sqrt(E_hat A / L / m)), and a link's deformation measured in Voxelyze's frames: the
  // negative voxel's while the link is nearly straight, the line between the voxels' centres
  // beyond a switch with hysteresis (soft_body_voxelyze_frames.cpp). Voxelyze's behaviour where
  // it is physically wrong (a floor that pulls a voxel rising out of it; bond damping forces that
  // are not equal and opposite between voxels of different density; kinetic friction that
  // reverses a slow voxel; beam moments that do not conserve angular momentum at second order)
  // is kept here, deliberately.
  kVoxelyze,
  // kVoxelyze with every link measured in the frame halfway between its voxels' orientations
  // instead of Voxelyze's frames: what evovox's `voxelyze` model was until 2026-12-24 (an
  // evolved gait goes 7.7 % shorter than in Voxelyze). Kept so that runs and evidence recorded
  // then replay as they were made.
  kVoxelyzeMidFrame,
  // Voxelyze's terms in the mid frame (angular momentum exact) with three terms corrected: the
  // floor only pushes, a link's damping forces on its two voxels are equal and opposite (mean of
  // the two ends' sqrt(m)), and kinetic friction stops a sliding voxel but never reverses it
  // within a step (Voxelyze's friction turns rounding noise in a voxel's velocity into a force
  // mu_k N in a random direction).
  kVoxelyzeCorrected,
  // evovox's first model (until issue 12): no Poisson effect, axial force E L (x - rest), implicit
  // bond damping on relative velocities, a floor spring E L that only pushes. Kept so that runs
  // made with it can be reproduced; its displacements depend on the time step.
  kClassic,
};
std::string_view to_string(PhysicsModel model);
// "voxelyze", "voxelyze-mid-frame", "voxelyze-corrected" or "classic"; throws InputError naming
// `field` otherwise.
PhysicsModel parse_physics_model(std::string_view text, const std::string& field);
// Records of how a robot was simulated (a run's config.json, a robot's "simulation" record, a
// .vxa's Evovox block) written since 2026-12-24 carry kPhysicsRevision. A record without it
// was written when "voxelyze" named what is now "voxelyze-mid-frame": recorded_physics_name maps
// it so that the record replays as it was made; other names pass through.
inline constexpr int kPhysicsRevision = 2;
std::string recorded_physics_name(const std::string& name, bool has_revision);

// Default step fractions, measured on evolved robots (docs/soft-robots.md, "Time-step
// convergence"): the corrected model's displacements change by under 1 % when 0.225 is halved;
// the Voxelyze model's friction kicks scatter them by about 10 % at any step, so its default is
// the cheapest step at which its deterministic scenes (the reference walker) have converged.
inline constexpr double kVoxelyzeTimeStepSafety = 0.45;
inline constexpr double kVoxelyzeCorrectedTimeStepSafety = 0.225;
inline constexpr double kClassicTimeStepSafety = 0.9;

// The most integration steps one simulation may take (a 3 s robot of the seed takes 10^4-10^5).
inline constexpr double kMaxSimulationSteps = 1e8;

struct PhysicsOptions {
  PhysicsModel model = PhysicsModel::kVoxelyze;

  // Gravity along -z, m/s^2 (standard gravity). 0 switches it off.
  double gravity_m_per_s2 = 9.80665;
  // A floor at z = 0 with penalty contact and Coulomb friction (each material's mu_s, mu_k).
  bool floor = true;

  // Damping ratios zeta, each applied as c = 2 zeta sqrt(m k) with k the link's axial stiffness.
  // Bond damping acts on the relative motion of linked voxels (internal damping, 1 = critical);
  // global damping on each voxel's absolute velocity (a little air drag);
  // collision damping on the normal velocity into the floor. Voxelyze's and evosoro's defaults.
  // The global ratio is evosoro's SlowDampingZ: c = 2 zeta sqrt(m k) uses the stiff voxel spring
  // k = E L, so even 0.01 would be a heavy drag on slow rigid motion.
  double bond_damping_ratio = 1.0;
  double global_damping_ratio = 1.7378e-5;
  double collision_damping_ratio = 0.8;

  // Time step = safety / (2 pi sqrt(k / m)), the largest over the robot's links of the link's
  // axial stiffness k over the lighter voxel's mass m. Voxelyze models: k = E_hat A / rest with
  // E_hat = E / ((1 + nu) (1 - 2 nu)) (Voxelyze's recommendedTimeStep), evaluated at rest, A = L^2
  // and rest = L (1 - CTE x amplitude), the most contracted rest length actuation reaches (the
  // stiffest the link gets). Classic: k = E (1 - nu) / ((1 + nu) (1 - 2 nu)) L. Never more than
  // 1/50 of an actuation period. Unset: the model's default (k...TimeStepSafety above).
  std::optional<double> time_step_safety;
  double time_step_fraction() const;
  // A fixed step instead (s); 0 uses the rule above. Too large a value is reported as divergence.
  double fixed_time_step_s = 0.0;

  // Actuation: T(t) = T_base + A sin(2 pi f t + material phase + voxel phase); a voxel's rest
  // size is L (1 + CTE (T - T_base)). With the palette's CTE of 0.01 / K, 14 K gives the seed's
  // +-14 % linear strain (chapter 6, "+-14% of its original length").
  double actuation_frequency_hz = 4.0;
  double temperature_amplitude_k = 14.0;
  // Actuation driven voxel by voxel by the caller instead (SoftBody::set_actuation_strains;
  // chapter 4's membrane model): the largest linear strain a muscle voxel (a material with a
  // thermal expansion) will be asked for, e.g. 0.39. The step rule takes each muscle's most
  // contracted rest length from it; passive voxels stay at their rest size. Unset: the
  // temperature signal above drives the muscles.
  std::optional<double> driven_strain_amplitude;
  // VoxCad's VaryTempEnabled: false holds the temperature at T_base + A while actuating (every
  // muscle expanded by CTE A, no oscillation), as VoxCad does.
  bool temperature_varies = true;
  // The actuation clock: false starts it when actuation starts (after a settling phase, as
  // evovox's robot runs do); true runs it from t = 0, as VoxCad does (no separate settling).
  bool clock_from_zero = false;
  // Rest sizes never shrink below this fraction of L, so a voxel cannot invert.
  double min_rest_scale = 0.2;

  // Divergence: a link strained beyond this (|stretch - 1|), a voxel sunk deeper than this many
  // voxel sizes into the floor, or any non-finite state ends the simulation with status
  // kDiverged. Actuation alone strains links by about 0.14.
  double divergence_strain = 1.5;

  // Self-collision: surface voxels are spheres of diameter L that push apart with a penalty
  // spring (the pair's series E times L) and collision damping when they overlap. Voxels whose
  // grid cells touch (face, edge or corner neighbours in the layout) are excluded: the lattice
  // of links already keeps them apart. Off by default, as in Voxelyze.
  bool self_collision = false;

  bool IsValid(std::string* error) const;
};

// A static rigid obstacle made of voxels: fixed spheres of diameter `voxel_size_m` at the grid
// centres of `layout`'s occupied voxels, offset by `origin_m` (the obstacle grid's minimum corner
// in the world frame). Every robot voxel collides with them (penalty and collision damping, and
// kinetic Coulomb friction with the voxel's mu_k; no static friction), whether or not
// self-collision is on. Young's modulus of the obstacle material sets the contact stiffness with
// the robot's voxels (springs in series).
struct Obstacle {
  VoxelLayout layout;
  Vec3 origin_m{};
  double youngs_modulus_pa = 5e8;
};

enum class SimulationStatus {
  kRunning,
  kCompleted,
  kDiverged,  // see SoftBody::divergence_reason() and divergence_time_s()
};
std::string_view to_string(SimulationStatus status);

// Per-voxel material data the simulator needs, resolved from a material library.
struct VoxelMaterial {
  double youngs_modulus_pa = 0.0;
  double poisson_ratio = 0.0;
  double density_kg_per_m3 = 0.0;
  double thermal_expansion_per_k = 0.0;
  double actuation_phase_rad = 0.0;
  double static_friction = 1.0;
  double kinetic_friction = 0.5;
};

class SoftBody {
 public:
  // Every occupied voxel of `layout` becomes a simulated voxel; face neighbours are linked. The
  // body is placed so its lowest voxels rest on the floor (z = 0). `voxel_phase_rad`, if not
  // empty, holds one extra actuation phase per grid voxel (chapters 5-6). Throws InputError for
  // an empty layout, unknown materials or invalid options.
  SoftBody(const VoxelLayout& layout, const MaterialLibrary& library, const PhysicsOptions& options,
           std::vector<double> voxel_phase_rad = {});

  // Adds static obstacle voxels (see Obstacle). Throws InputError for a non-positive modulus.
  void add_obstacle(const Obstacle& obstacle);
  std::size_t obstacle_voxel_count() const { return obstacle_x_.size(); }

  // With PhysicsOptions::driven_strain_amplitude: each voxel's actuation strain from now on (one
  // per simulated voxel, in voxel order), clipped to +-the amplitude for muscle voxels and to 0
  // for passive ones; the rest size is L (1 + strain) while actuating. Throws InputError when
  // the body is not driven or the count is wrong.
  void set_actuation_strains(const std::vector<double>& strains);
  // Whether a voxel touched the floor in the last step (chapter 4's touch sensors).
  bool touches_floor(std::size_t voxel) const { return in_contact_[voxel] != 0; }

  // Advances by one time step. Actuation follows the temperature while `actuate` is true.
  // Does nothing once diverged.
  void step(bool actuate);
  // Steps until `time_s` (or divergence); returns the status.
  SimulationStatus run_until(double time_s, bool actuate);
  // Bounded work, checked before a task's first step: throws InputError (with the step count,
  // the time and the step) when simulating `simulated_time_s` would take more than
  // kMaxSimulationSteps steps.
  void require_step_budget(double simulated_time_s) const;
  // Checks the current state (link strains, finiteness) without stepping; marks the body
  // diverged if it is. step() checks before each integration, so call this after the last one.
  SimulationStatus check_divergence();

  double time_s() const { return time_s_; }
  double time_step_s() const { return dt_; }
  SimulationStatus status() const { return status_; }
  const std::string& divergence_reason() const { return divergence_reason_; }
  double divergence_time_s() const { return divergence_time_s_; }
  // "diverged: <reason> at t = <time> s", for a task's status message.
  std::string divergence_message() const;
  long steps() const { return steps_; }

  std::size_t voxel_count() const { return mass_.size(); }
  std::size_t link_count() const { return links_.size(); }
  double voxel_size_m() const { return voxel_size_m_; }
  double total_mass_kg() const { return total_mass_; }
  Vec3 position(std::size_t voxel) const { return {px_[voxel], py_[voxel], pz_[voxel]}; }
  Vec3 velocity(std::size_t voxel) const;
  // Voxel (x, y, z) of the layout each simulated voxel came from.
  const std::vector<std::array<int, 3>>& grid_coordinates() const { return grid_; }

  Vec3 centre_of_mass() const;
  Vec3 linear_momentum() const;
  // About the origin: sum of r x p plus the voxels' spin I omega.
  Vec3 angular_momentum() const;
  double kinetic_energy_j() const;
  // Elastic energy of the links and the floor contacts plus gravitational energy (m g z).
  double potential_energy_j() const;

  // Loads and initial conditions, as Voxelyze offers them (setForce, setVelocity, setFixed): a
  // constant external force on a voxel (N) from now on, its velocity or spin now, or a clamp.
  void set_external_force(std::size_t voxel, const Vec3& force_n);
  void set_velocity(std::size_t voxel, const Vec3& velocity_m_per_s);
  void set_angular_velocity(std::size_t voxel, const Vec3& omega_rad_per_s);
  // Holds a voxel where it is (position and orientation), as a clamp: it still pulls on its links.
  void set_fixed(std::size_t voxel);

 private:
  struct Link {
    std::uint32_t a = 0;  // the voxel on the negative side
    std::uint32_t b = 0;  // its neighbour along +axis
    std::uint8_t axis = 0;
    double axial = 0.0;      // E L, N/m (also the shear term 12 E I / L^3 for I = L^4 / 12)
    double torsion = 0.0;    // G L^3 / 6, N m / rad
    double damping = 0.0;    // classic: bond damping coefficient, N s / m
    double rot_damping = 0.0;  // classic: N m s / rad
    // Voxelyze models: the link material (E in series, nu such that E_hat is in series too).
    double youngs_modulus_pa = 0.0;
    double poisson_ratio = 0.0;
    double e_hat_pa = 0.0;       // E / ((1 + nu) (1 - 2 nu))
    // How the link's strain is shared by its ends (Voxelyze): 2 / (1 + r) and 2 r / (1 + r), with
    // r = E_b / E_a.
    double end_share_a = 1.0, end_share_b = 1.0;
    // Bond damping factors (constant per link, precomputed for the inner loop): sqrt(E L),
    // sqrt(G J / L x L^2 / 6), and zeta sqrt(m) of each end.
    double root_axial = 0.0;
    double root_torsion = 0.0;
    double damping_a = 0.0, damping_b = 0.0;
  };
  // The Voxelyze models' link constants by column, for the vectorised link loop.
  struct LinkColumns {
    std::vector<std::uint32_t> a, b;
    std::vector<double> axial, torsion, poisson_ratio, e_hat_pa, end_share_a, end_share_b, root_axial, root_torsion,
        damping_a, damping_b;
  };

  void compute_forces(bool actuate);
  void update_rest_sizes(bool actuate);
  // Forces of links [begin, end), all along Axis; returns their largest strain.
  template <int Axis>
  double add_link_forces(std::size_t begin, std::size_t end);
  void add_floor_forces(std::size_t i);
  void integrate();
  // The Voxelyze models (soft_body_voxelyze.cpp).
  void step_voxelyze(bool actuate);
  void update_poisson_strains();
  template <int Axis>
  double add_voxelyze_link_forces(std::size_t begin, std::size_t end);
  template <int Axis>
  double voxelyze_link_exact(std::size_t l);
  // The `voxelyze` model's links in Voxelyze's own frames (soft_body_voxelyze_frames.cpp).
  template <int Axis>
  double add_voxelyze_frame_link_forces(std::size_t begin, std::size_t end);
  template <int Axis>
  double voxelyze_frame_link_exact(std::size_t l);
  // Adds the link loop's results (link_force_) of links [begin, end) to their voxels, in link
  // order (so a robot's result does not depend on how the work is split).
  void add_link_results(std::size_t begin, std::size_t end);
  void add_voxelyze_floor_forces(std::size_t i);
  void integrate_voxelyze();
  double voxelyze_axial_energy(const Link& link, double stretch, double rest) const;
  void add_collision_forces();
  void add_contact(std::size_t i, double ox, double oy, double oz, double ovx, double ovy, double ovz, double e_other,
                   double m_other, std::size_t j, bool j_is_voxel);
  void apply_damping();
  void diverge(const std::string& reason);

  PhysicsOptions options_;
  double voxel_size_m_ = 0.0;
  double dt_ = 0.0;
  double time_s_ = 0.0;
  double actuation_time_s_ = 0.0;  // time spent actuating: the actuation clock starts at 0
  long steps_ = 0;
  double total_mass_ = 0.0;
  SimulationStatus status_ = SimulationStatus::kRunning;
  std::string divergence_reason_;
  double divergence_time_s_ = 0.0;
  double max_strain_seen_ = 0.0;

  std::vector<std::array<int, 3>> grid_;
  std::vector<VoxelMaterial> material_;
  std::vector<double> phase_;  // material + voxel phase, rad
  std::vector<double> phases_, phase_sine_;  // the distinct phases and their current sines
  std::vector<std::uint32_t> phase_index_;
  std::vector<double> actuation_amplitude_;  // CTE x temperature amplitude, or the driven amplitude
  std::vector<double> driven_strain_;        // set_actuation_strains, clipped
  // State, one entry per voxel (structure of arrays for the inner loops).
  std::vector<double> px_, py_, pz_;        // position, m
  std::vector<double> mx_, my_, mz_;        // linear momentum, kg m/s
  std::vector<double> qw_, qx_, qy_, qz_;   // orientation (unit quaternion)
  std::vector<double> lx_, ly_, lz_;        // angular momentum, kg m^2/s
  std::vector<double> fx_, fy_, fz_;        // force accumulators, N
  std::vector<double> tx_, ty_, tz_;        // moment accumulators, N m
  std::vector<double> ex_, ey_, ez_;        // external forces (set_external_force), N
  std::vector<double> mass_, inertia_;      // kg, kg m^2 (m L^2 / 6)
  std::vector<double> scale_;               // current rest size / L
  std::vector<double> floor_stiffness_, floor_damping_, global_damping_, global_rot_damping_;
  // Sum of the damping coefficients acting on each voxel's own velocity (links and global).
  std::vector<double> damping_diagonal_, rot_damping_diagonal_;
  std::vector<double> inv_mass_, inv_inertia_, damping_relax_, rot_damping_relax_;  // 1/(1 + dt D/m)
  std::vector<double> vx_, vy_, vz_, wx_, wy_, wz_;  // velocities for the damping sub-step
  std::vector<std::uint8_t> in_contact_, sliding_, fixed_;
  std::vector<std::uint8_t> stuck_;  // held by static friction during the current step
  std::vector<Link> links_;  // sorted by axis
  // Collision: the robot's surface voxels (fewer than six links) and the obstacle spheres.
  std::vector<std::uint32_t> surface_;
  std::vector<double> obstacle_x_, obstacle_y_, obstacle_z_, obstacle_e_;
  std::vector<std::pair<std::int64_t, std::uint32_t>> cells_;  // broad phase: (cell key, surface entry)
  std::vector<std::pair<std::int64_t, std::uint32_t>> obstacle_cells_;  // (cell key, obstacle), sorted once
  std::int64_t cell_key(double x, double y, double z) const;
  static std::int64_t cell_key_of(std::int64_t cx, std::int64_t cy, std::int64_t cz);
  std::array<std::size_t, 4> axis_begin_{};

  // Voxelyze models' state.
  bool voxelyze_ = false;
  bool floor_pulls_ = false;       // Voxelyze's floor force k x - c v is not clamped at zero
  bool voxelyze_frames_ = false;   // links in Voxelyze's frames (kVoxelyze) or the mid frame
  bool equal_damping_ends_ = false;  // corrected: one sqrt(m) for both ends of a link
  bool any_poisson_ = false;
  bool damping_rates_valid_ = false;  // the first step has no previous deformation
  double previous_dt_ = 0.0;
  LinkColumns link_columns_;
  // A link's deformation at the previous step (bond damping), columns of one entry per link. Mid
  // frame, 6 columns: axial stretch x - rest, transverse offsets y, z (m), half rotations t
  // (rad). Voxelyze's frames, 8: stretch and offsets (m), angle1's y and z, angle2 (rad).
  std::vector<double> link_previous_;
  // Voxelyze's frames: per link, small angle (1) or centre line (0); a previous deformation
  // exists (0 until the first step); damped this step (not on a switch of frame).
  // Doubles of 0 and 1, like the loop's other values: bytes would make GCC take 32 links per
  // vector step and spill.
  std::vector<double> link_small_angle_, link_history_, link_damped_;
  // The link loop's results, 12 columns: world force on a, on b, moment on a, on b.
  std::vector<double> link_force_;
  // > 0 where the link loop's rotation series was out of range and the exact path redoes the
  // link (both link loops; a double, not a byte, for the vector width as above).
  std::vector<double> link_beyond_series_;
  std::vector<double> link_end_strain_;  // the last step's (x - rest) / rest, shared out: 2 per link
  // Per voxel and direction (2 axis + 0 for the link towards +axis, + 1 towards -axis): the link
  // index, or -1.
  std::vector<std::array<std::int32_t, 6>> voxel_links_;
  std::vector<double> poisson_strain_;  // 3 per voxel: the voxel's strain along x, y, z
  std::vector<double> sqrt_mass_, floor_fx_, floor_fy_;
};

}  // namespace evovox::softbody
