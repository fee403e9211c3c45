#pragma once
// VoxCad / Voxelyze .vxa files: a layout, its material palette and the simulation environment,
// as XML (Simulator, Environment, VXC with Lattice, Palette and one ASCII layer per z-slice).
//
// One writer and one reader for every part of evovox that talks to Voxelyze-based tools.
// VoxCad ignores the palette's ID attributes and numbers materials by their order, so materials
// are written, and read, in library index order. Units are SI throughout, as in VoxCad.

#include <array>
#include <filesystem>
#include <vector>
#include <optional>
#include <string>

#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox {

// The environment and simulator settings a .vxa file carries. Defaults are the chapter-2 setup
// as evovox simulates it (softbody::PhysicsOptions; a test keeps the two equal): evosoro's
// damping and time-step fraction, and 14 K of temperature swing, which with the palette's CTE
// of 0.01 / K gives the seed's +-14 % strain.
struct VxaEnvironment {
  double gravity_m_per_s2 = 9.80665;  // magnitude; written as a negative z acceleration
  bool gravity_enabled = true;
  bool floor_enabled = true;
  // VoxCad's thermal switches: TempEnabled turns temperature on (off: no expansion at all);
  // VaryTempEnabled makes it T_base + A sin(2 pi t / TempPeriod + phase) (off: held at T_base + A).
  bool temperature_enabled = false;   // TempEnabled
  bool actuation_enabled = false;     // VaryTempEnabled: the sinusoidal temperature
  double temperature_amplitude_k = 14.0;
  double temperature_base_k = 25.0;
  double actuation_frequency_hz = 4.0;  // written as TempPeriod = 1 / f
  // DtFrac: fraction of the stable step; absent, the simulator's default for its model.
  std::optional<double> time_step_fraction;
  double bond_damping_ratio = 1.0;      // BondDampingZ
  double collision_damping_ratio = 0.8; // ColDampingZ
  double global_damping_ratio = 1.7378e-5;  // SlowDampingZ (evosoro's default)
  double stop_time_s = 0.0;             // 0: no stop condition written
  // Written by evovox (an <Evovox> element VoxCad ignores), absent in other tools' files: the
  // unactuated settling time before the actuation clock starts, and the physics model's name.
  // A file without them has VoxCad's semantics: the clock runs from t = 0.
  std::optional<double> evovox_settle_time_s;
  std::optional<std::string> evovox_physics;
  // What the physics names meant when the file was written (softbody::kPhysicsRevision; absent in
  // files written before 2026-12-24, whose "voxelyze" is today's "voxelyze-mid-frame").
  std::optional<int> evovox_physics_revision;
  // VoxCad's self-collision (Simulator/Collisions/SelfColEnabled): surface voxels collide.
  bool self_collision = false;
  // Boundary-condition boxes that fix every degree of freedom (Environment/Boundary_Conditions:
  // an FRegion with PrimType 0, a box, and DofFixed 63): VoxCad clamps the voxels they touch (a
  // voxel touches a box when the box overlaps the voxel's centre +- half a voxel). Corners in
  // fractions of the workspace (the lattice's nx L x ny L x nz L), as VoxCad stores them. Read
  // back from any file; other boundary conditions (forces, displacements) are not read.
  struct FixedBox {
    std::array<double, 3> min_fraction{};
    std::array<double, 3> max_fraction{};
    bool operator==(const FixedBox&) const = default;
  };
  std::vector<FixedBox> fixed_boxes;

  bool IsValid(std::string* error) const;
};

struct VxaDocument {
  VoxelLayout layout;        // voxel size = the lattice dimension
  MaterialLibrary library;   // the palette, in file order
  VxaEnvironment environment;
};

// VoxCad's ASCII_READABLE structure stores one character per voxel, '0' + material index
// ('0' empty, '1'..'9', then ':' for 10 and so on); indices up to 40 stay clear of the
// characters that would break XML CDATA. Throws InputError when the layout uses a material the
// library lacks, the library has more than 40 materials, or the environment is invalid.
std::string write_vxa_text(const VoxelLayout& layout, const MaterialLibrary& library,
                           const VxaEnvironment& environment = {});
void save_vxa_file(const std::filesystem::path& path, const VoxelLayout& layout, const MaterialLibrary& library,
                   const VxaEnvironment& environment = {});

// Parses a .vxa (or bare .vxc) document; `origin` names it in errors, which give the element
// and the allowed values. Only the ASCII_READABLE structure encoding is read.
VxaDocument read_vxa_text(const std::string& text, const std::string& origin);
// Which voxels of `layout` (one flag per grid voxel, occupied or not) the environment's fixed boxes
// clamp, by VoxCad's rule above.
std::vector<bool> voxels_in_fixed_boxes(const VoxelLayout& layout, const VxaEnvironment& environment);
VxaDocument load_vxa_file(const std::filesystem::path& path);

}  // namespace evovox
