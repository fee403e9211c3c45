// The soft-body lattice (Voxelyze model) against continuum mechanics: CalculiX static solutions
// (C3D20, 16 elements per edge) of the same block, at 2, 4 and 8 voxels per edge, for the
// compression of a block under its own weight on the floor and the free thermal expansion of a
// block with nu = 0.35. The lattice's discretisation error is printed per refinement and
// recorded as a test property (docs/soft-robots.md quotes it).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "evovox/fem/calculix.h"
#include "evovox/fem/mesh.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/softbody/soft_body.h"

namespace evovox {
namespace {

constexpr double kSide = 0.02;      // block edge, m
constexpr int kContinuumCells = 16;  // C3D20 elements per edge of the CalculiX block
constexpr double kE = 5e6, kNu = 0.35;

MaterialLibrary block_material(double density, double cte) {
  Material m;
  m.name = "block";
  m.youngs_modulus_pa = kE;
  m.poisson_ratio = kNu;
  m.density_kg_per_m3 = density;
  m.thermal_expansion_per_k = cte;
  m.static_friction = 1.0;
  m.kinetic_friction = 0.5;
  return MaterialLibrary("continuum", "", {m});
}

// CalculiX's displacements of the block kSide^3 meshed with kContinuumCells C3D20 per edge.
struct Continuum {
  fem::Mesh mesh;
  std::vector<std::array<double, 3>> u;
  // Mean vertical displacement over the nodes at height z whose x and y are voxel centres of an
  // n-voxel lattice (they are mesh nodes: kContinuumCells is a multiple of 2 n).
  double mean_uz_at(double z, int n) const {
    double sum = 0.0;
    int count = 0;
    const double L = kSide / n;
    for (std::size_t i = 0; i < mesh.node_count(); ++i) {
      const auto& p = mesh.node_positions_m[i];
      const auto centre = [&](double c) {
        const double k = c / L - 0.5;
        return std::abs(k - std::round(k)) < 1e-9;
      };
      if (std::abs(p[2] - z) < 1e-9 && centre(p[0]) && centre(p[1])) {
        sum += u[i][2];
        ++count;
      }
    }
    EXPECT_EQ(count, n * n) << "z = " << z;
    return sum / count;
  }
};

Continuum calculix(const MaterialLibrary& library, const fem::CalculixStaticLoad& load, bool clamp_bottom,
                   const std::string& job) {
  Continuum c;
  const VoxelLayout layout(GridSize{kContinuumCells, kContinuumCells, kContinuumCells}, kSide / kContinuumCells,
                           MaterialIndex{1});
  c.mesh = fem::build_mesh(layout);
  std::vector<char> clamped(c.mesh.node_count(), 0);
  for (std::size_t i = 0; i < c.mesh.node_count(); ++i) {
    if (clamp_bottom && std::abs(c.mesh.node_positions_m[i][2]) < 1e-12) clamped[i] = 1;
  }
  const auto dir = std::filesystem::temp_directory_path() / ("evovox_ccx_static_" + job);
  std::filesystem::create_directories(dir);
  write_file_atomically(dir / (job + ".inp"),
                        fem::write_calculix_static_deck(c.mesh, clamped, library, layout.materials(), load));
  const std::string command = "cd '" + dir.string() + "' && OMP_NUM_THREADS=2 ccx -i " + job + " > ccx.log 2>&1";
  const int status = std::system(command.c_str());
  EXPECT_EQ(status, 0) << "ccx failed; see " << dir / "ccx.log";
  if (status == 0) c.u = fem::parse_calculix_displacements(read_text_file(dir / (job + ".dat")), c.mesh.node_count());
  std::filesystem::remove_all(dir);
  return c;
}

double layer_mean_z(const softbody::SoftBody& body, int z) {
  double sum = 0.0;
  int count = 0;
  for (std::size_t i = 0; i < body.voxel_count(); ++i) {
    if (body.grid_coordinates()[i][2] != z) continue;
    sum += body.position(i)[2];
    ++count;
  }
  return sum / count;
}

TEST(Continuum, BlockUnderItsOwnWeightCompressesAsCalculiX) {
  // rho g H / E = 0.4 % strain at the bottom: linear enough for a linear static reference. The
  // lattice rests on the floor, its bottom voxels held by static friction; the continuum block's
  // bottom face is bonded to a rigid floor. Compared: the shortening between the heights of the
  // bottom and top voxel centres, L / 2 and H - L / 2 (the floor spring's own compression
  // drops out).
  const double density = 1e5;
  const MaterialLibrary library = block_material(density, 0.0);
  fem::CalculixStaticLoad load;
  load.gravity_m_per_s2 = 9.80665;
  const Continuum reference = calculix(library, load, true, "weight");
  ASSERT_FALSE(reference.u.empty());
  double previous_error = 1e9;
  for (const int n : {2, 4, 8}) {
    const double L = kSide / n;
    softbody::PhysicsOptions o;
    softbody::SoftBody body(VoxelLayout(GridSize{n, n, n}, L, MaterialIndex{1}), library, o);
    body.run_until(1.5, false);
    const double lattice = (n - 1) * L - (layer_mean_z(body, n - 1) - layer_mean_z(body, 0));
    const double continuum = reference.mean_uz_at(0.5 * L, n) - reference.mean_uz_at(kSide - 0.5 * L, n);
    const double error = lattice / continuum - 1.0;
    std::printf("self-weight, %d voxels per edge: lattice %.4e m, CalculiX %.4e m, error %+.1f %%\n", n, lattice,
                continuum, 100 * error);
    RecordProperty("weight_error_percent_" + std::to_string(n), std::to_string(100 * error));
    // The lattice converges towards the continuum as it is refined.
    EXPECT_LT(std::abs(error), previous_error + 1e-3) << n;
    previous_error = std::abs(error);
  }
  EXPECT_LT(previous_error, 0.15);  // at 8 voxels per edge
}

TEST(Continuum, FreeThermalExpansionChangesTheVolumeAsCalculiX) {
  // A 1 % linear expansion (CTE 0.01 / K, 1 K) of a free block, nu = 0.35: the volume change of
  // the box spanned by the outer voxel centres against the CalculiX block's (statically
  // determinate supports only: no stress).
  const MaterialLibrary library = block_material(1e3, 0.01);
  fem::CalculixStaticLoad load;
  load.temperature_rise_k = 1.0;
  const fem::Mesh mesh = fem::build_mesh(
      VoxelLayout(GridSize{kContinuumCells, kContinuumCells, kContinuumCells}, kSide / kContinuumCells, MaterialIndex{1}));
  const auto node_at = [&](double x, double y, double z) {
    for (std::size_t i = 0; i < mesh.node_count(); ++i) {
      const auto& p = mesh.node_positions_m[i];
      if (std::abs(p[0] - x) < 1e-12 && std::abs(p[1] - y) < 1e-12 && std::abs(p[2] - z) < 1e-12) return i;
    }
    ADD_FAILURE() << "no node at " << x << ", " << y << ", " << z;
    return std::size_t{0};
  };
  const std::size_t o = node_at(0, 0, 0), x = node_at(kSide, 0, 0), y = node_at(0, kSide, 0);
  load.fixed_directions = {{o, 0}, {o, 1}, {o, 2}, {x, 1}, {x, 2}, {y, 2}};
  const Continuum reference = calculix(library, load, false, "thermal");
  ASSERT_FALSE(reference.u.empty());
  const std::size_t far = node_at(kSide, kSide, kSide);
  double continuum_volume = 1.0;
  for (int k = 0; k < 3; ++k) continuum_volume *= 1.0 + (reference.u[far][k] - reference.u[o][k]) / kSide;
  for (const int n : {2, 4, 8}) {
    const double L = kSide / n;
    softbody::PhysicsOptions options;
    options.gravity_m_per_s2 = 0.0;
    options.floor = false;
    options.temperature_varies = false;  // held at T_base + A
    options.temperature_amplitude_k = 1.0;
    softbody::SoftBody body(VoxelLayout(GridSize{n, n, n}, L, MaterialIndex{1}), library, options);
    body.run_until(0.2, true);
    double lattice_volume = 1.0;
    for (int axis = 0; axis < 3; ++axis) {
      double low = 0.0, high = 0.0;
      int count = 0;
      for (std::size_t i = 0; i < body.voxel_count(); ++i) {
        const int g = body.grid_coordinates()[i][static_cast<std::size_t>(axis)];
        if (g == 0) low += body.position(i)[static_cast<std::size_t>(axis)], ++count;
        if (g == n - 1) high += body.position(i)[static_cast<std::size_t>(axis)];
      }
      lattice_volume *= (high - low) / count / ((n - 1) * L);
    }
    const double error = (lattice_volume - 1.0) / (continuum_volume - 1.0) - 1.0;
    std::printf("free expansion, %d voxels per edge: volume change lattice %.6f, CalculiX %.6f, error %+.2f %%\n", n,
                lattice_volume - 1.0, continuum_volume - 1.0, 100 * error);
    RecordProperty("thermal_error_percent_" + std::to_string(n), std::to_string(100 * error));
    EXPECT_LT(std::abs(error), 0.02) << n;
  }
}

}  // namespace
}  // namespace evovox
