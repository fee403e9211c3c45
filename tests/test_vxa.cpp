// VoxCad .vxa files: what evovox writes reads back identically, files as other Voxelyze tools
// write them are understood, and broken ones are refused with the element at fault.

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "evovox/materials/input_error.h"
#include "evovox/materials/vxa.h"
#include "support/errors.h"

namespace evovox {
namespace {

std::string error_of(const std::string& text) {
  return test::input_error_of([&] { read_vxa_text(text, "robot.vxa"); });
}

TEST(Vxa, RoundTripKeepsLayoutPaletteAndEnvironment) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-ten");  // index 10 is written as ':'
  std::mt19937 rng(4);
  VoxelLayout layout(GridSize{5, 4, 3}, 0.01);
  for (auto& m : layout.materials()) m = static_cast<MaterialIndex>(rng() % (library.size() + 1));
  layout.set(0, 0, 0, 10);
  VxaEnvironment env;
  env.actuation_enabled = true;
  env.actuation_frequency_hz = 4.0;
  env.gravity_m_per_s2 = 9.80665;
  env.stop_time_s = 2.5;
  env.global_damping_ratio = 0.02;

  const std::string text = write_vxa_text(layout, library, env);
  EXPECT_NE(text.find("Compression=\"ASCII_READABLE\""), std::string::npos);
  const VxaDocument doc = read_vxa_text(text, "written.vxa");
  EXPECT_EQ(doc.layout.size(), layout.size());
  EXPECT_EQ(doc.layout.materials(), layout.materials());
  EXPECT_DOUBLE_EQ(doc.layout.voxel_size_m(), 0.01);
  ASSERT_EQ(doc.library.size(), library.size());
  for (std::size_t i = 1; i <= library.size(); ++i) {
    const Material& a = library.at(i);
    const Material& b = doc.library.at(i);
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.color, b.color);
    EXPECT_DOUBLE_EQ(a.youngs_modulus_pa, b.youngs_modulus_pa);
    EXPECT_DOUBLE_EQ(a.poisson_ratio, b.poisson_ratio);
    EXPECT_DOUBLE_EQ(a.density_kg_per_m3, b.density_kg_per_m3);
    EXPECT_DOUBLE_EQ(a.thermal_expansion_per_k, b.thermal_expansion_per_k);
    EXPECT_DOUBLE_EQ(a.static_friction, b.static_friction);
    EXPECT_DOUBLE_EQ(a.kinetic_friction, b.kinetic_friction);
  }
  EXPECT_TRUE(doc.environment.actuation_enabled);
  EXPECT_DOUBLE_EQ(doc.environment.actuation_frequency_hz, 4.0);
  EXPECT_DOUBLE_EQ(doc.environment.gravity_m_per_s2, 9.80665);
  EXPECT_DOUBLE_EQ(doc.environment.stop_time_s, 2.5);
  EXPECT_DOUBLE_EQ(doc.environment.global_damping_ratio, 0.02);
}

// Written the way evosoro and VoxCad write them: IDs that are not the order, fewer fields.
const char* kForeign = R"(<?xml version="1.0" encoding="ISO-8859-1"?>
<VXA Version="1.0">
<Environment><Gravity><GravEnabled>1</GravEnabled><GravAcc>-9.81</GravAcc><FloorEnabled>1</FloorEnabled></Gravity>
<Thermal><TempEnabled>1</TempEnabled><TempAmp>39</TempAmp><TempBase>25</TempBase><VaryTempEnabled>1</VaryTempEnabled>
<TempPeriod>0.25</TempPeriod></Thermal></Environment>
<VXC Version="0.94">
<Lattice><Lattice_Dim>0.01</Lattice_Dim></Lattice>
<Palette>
<Material ID="7"><Name>Muscle</Name><Display><Red>1</Red><Green>0</Green><Blue>0</Blue></Display>
<Mechanical><Elastic_Mod>5e+006</Elastic_Mod><Density>1e+006</Density><Poissons_Ratio>0.35</Poissons_Ratio>
<CTE>0.01</CTE><uStatic>1</uStatic><uDynamic>0.5</uDynamic></Mechanical></Material>
<Material ID="3"><Name>Bone</Name><Display><Red>0</Red><Green>0</Green><Blue>1</Blue></Display>
<Mechanical><Elastic_Mod>5e+008</Elastic_Mod><Density>1e+006</Density><Poissons_Ratio>0.35</Poissons_Ratio>
<CTE>0</CTE></Mechanical></Material>
</Palette>
<Structure Compression="ASCII_READABLE"><X_Voxels>3</X_Voxels><Y_Voxels>2</Y_Voxels><Z_Voxels>2</Z_Voxels>
<Data><Layer><![CDATA[120012]]></Layer><Layer><![CDATA[000111]]></Layer></Data></Structure>
</VXC></VXA>
)";

TEST(Vxa, ReadsFilesOfOtherToolsByPaletteOrder) {
  const VxaDocument doc = read_vxa_text(kForeign, "robot.vxa");
  ASSERT_EQ(doc.library.size(), 2u);
  EXPECT_EQ(doc.library.at(1).name, "Muscle");  // first listed is index 1, whatever its ID
  EXPECT_EQ(doc.library.at(2).name, "Bone");
  EXPECT_EQ(doc.library.at(1).color, (Rgb{255, 0, 0}));
  EXPECT_DOUBLE_EQ(doc.library.at(1).thermal_expansion_per_k, 0.01);
  EXPECT_EQ(doc.layout.size(), (GridSize{3, 2, 2}));
  // Layer z, row y, column x: x runs fastest.
  EXPECT_EQ(doc.layout.at(0, 0, 0), 1);
  EXPECT_EQ(doc.layout.at(1, 0, 0), 2);
  EXPECT_EQ(doc.layout.at(2, 0, 0), 0);
  EXPECT_EQ(doc.layout.at(2, 1, 0), 2);
  EXPECT_EQ(doc.layout.at(0, 1, 1), 1);
  EXPECT_DOUBLE_EQ(doc.environment.actuation_frequency_hz, 4.0);
  EXPECT_DOUBLE_EQ(doc.environment.gravity_m_per_s2, 9.81);
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  text.replace(text.find(from), from.size(), to);
  return text;
}

TEST(Vxa, BrokenFilesNameTheElementAtFault) {
  EXPECT_NE(error_of("<VXA><VXC>").find("malformed XML"), std::string::npos);
  EXPECT_NE(error_of(replaced(kForeign, "ASCII_READABLE", "ZLIB")).find("Compression = 'ZLIB'"), std::string::npos);
  EXPECT_NE(error_of(replaced(kForeign, "120012", "12001")).find("Layer[1]: 5 voxels, expected"), std::string::npos);
  EXPECT_NE(error_of(replaced(kForeign, "120012", "120013")).find("allowed 0..2"), std::string::npos);
  EXPECT_NE(error_of(replaced(kForeign, "<Z_Voxels>2", "<Z_Voxels>3")).find("expected Z_Voxels = 3"), std::string::npos);
  const std::string negative = error_of(replaced(kForeign, "5e+008", "-5e+008"));
  EXPECT_NE(negative.find("Bone"), std::string::npos) << negative;
  EXPECT_NE(negative.find("youngs_modulus_pa"), std::string::npos) << negative;
  EXPECT_NE(error_of(replaced(kForeign, "0.01</Lattice_Dim>", "abc</Lattice_Dim>")).find("Lattice_Dim: 'abc'"),
            std::string::npos);
  EXPECT_NE(error_of(replaced(kForeign, "0.25</TempPeriod>", "0</TempPeriod>")).find("TempPeriod"), std::string::npos);
}

TEST(Vxa, WriterRefusesWhatTheFormatCannotHold) {
  const MaterialLibrary two = MaterialLibrary::builtin("paper-two");
  VoxelLayout layout(GridSize{2, 2, 1}, 0.01, MaterialIndex{3});
  EXPECT_THROW(write_vxa_text(layout, two), InputError);
  VxaEnvironment env;
  env.actuation_frequency_hz = 0.0;
  EXPECT_THROW(write_vxa_text(VoxelLayout(GridSize{2, 2, 1}, 0.01, MaterialIndex{1}), two, env), InputError);
}

}  // namespace
}  // namespace evovox
