// Agreement with CalculiX (ccx) on identical meshes: the first 10 frequencies within 0.01%.
//
// ccx expands 2-D plane-stress elements (CPS8) into one layer of bricks, which is not textbook
// plane stress when nu > 0: plane stress is compared at nu = 0, plane strain (CPE8) and 3-D
// (C3D20, 27-point integration) at nu = 0.3.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "evovox/fem/calculix.h"
#include "evovox/fem/modal_model.h"
#include "evovox/materials/atomic_file.h"
#include "support/layouts.h"

namespace evovox::fem {
namespace {

std::vector<double> run_calculix(const ModalModel& model, const VoxelLayout& layout, const std::string& job) {
  const auto dir = std::filesystem::temp_directory_path() / ("evovox_ccx_" + job);
  std::filesystem::create_directories(dir);
  write_file_atomically(dir / (job + ".inp"), write_calculix_frequency_deck(model.mesh(), model.clamped_node_flags(),
                                                                           model.library(), layout.materials(), 10));
  const std::string command = "cd '" + dir.string() + "' && OMP_NUM_THREADS=1 ccx -i " + job + " > ccx.log 2>&1";
  const int status = std::system(command.c_str());
  EXPECT_EQ(status, 0) << "ccx failed (is calculix-ccx installed? scripts/setup.sh installs it); see " << dir / "ccx.log";
  if (status != 0) return {};
  const auto frequencies = parse_calculix_frequencies(read_text_file(dir / (job + ".dat")));
  std::filesystem::remove_all(dir);
  return frequencies;
}

void expect_agreement(const VoxelLayout& layout, const MaterialLibrary& library, PlaneModel plane_model,
                      const std::string& job) {
  MeshOptions mesh_options;
  mesh_options.plane_model = plane_model;
  ModalModel model(layout, library, mesh_options);
  const ModalResult ours = model.solve(layout);
  ASSERT_TRUE(ours.ok()) << ours.message;
  const std::vector<double> reference = run_calculix(model, layout, job);
  ASSERT_GE(reference.size(), 10u);
  for (int i = 0; i < 10; ++i) {
    EXPECT_NEAR(ours.frequencies_hz[i] / reference[i], 1.0, 1e-4)
        << job << " mode " << i + 1 << ": evovox " << ours.frequencies_hz[i] << " Hz, ccx " << reference[i] << " Hz";
  }
}

TEST(CalculiX, AllSoftBeamPlaneStress) {
  expect_agreement(VoxelLayout({40, 10, 1}, 1e-3, MaterialIndex{1}), test::two_materials(0.0), PlaneModel::kPlaneStress,
                   "soft");
}

TEST(CalculiX, AllStiffBeamPlaneStress) {
  expect_agreement(VoxelLayout({40, 10, 1}, 1e-3, MaterialIndex{2}), test::two_materials(0.0), PlaneModel::kPlaneStress,
                   "stiff");
}

TEST(CalculiX, RandomTwoMaterialBeamPlaneStress) {
  expect_agreement(test::random_layout({40, 10, 1}, 1), test::two_materials(0.0), PlaneModel::kPlaneStress, "random_cps8");
}

TEST(CalculiX, RandomTwoMaterialBeamPlaneStrain) {
  expect_agreement(test::random_layout({40, 10, 1}, 2), test::two_materials(0.3), PlaneModel::kPlaneStrain, "random_cpe8");
}

TEST(CalculiX, RandomTwoMaterial3dBeam) {
  expect_agreement(test::random_layout({8, 3, 2}, 3), test::two_materials(0.3), PlaneModel::kPlaneStress, "random_c3d20");
}

TEST(CalculiX, ParsesTheEigenvalueTable) {
  const std::string dat =
      "\n     E I G E N V A L U E   O U T P U T\n\n MODE NO    EIGENVALUE                       FREQUENCY\n"
      "                                     REAL PART            IMAGINARY PART\n"
      "                           (RAD/TIME)      (CYCLES/TIME     (RAD/TIME)\n\n"
      "      1   0.3688363E+09   0.1920511E+05   0.3056607E+04   0.0000000E+00\n"
      "      2   0.9520226E+10   0.9757164E+05   0.1552894E+05   0.0000000E+00\n\n"
      "     P A R T I C I P A T I O N   F A C T O R S\n";
  const auto f = parse_calculix_frequencies(dat);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_DOUBLE_EQ(f[0], 3056.607);
  EXPECT_DOUBLE_EQ(f[1], 15528.94);
}

}  // namespace
}  // namespace evovox::fem
