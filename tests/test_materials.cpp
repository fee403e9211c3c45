// Material libraries and voxel layouts: loading, validation errors, round trips.

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>

#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"
#include "support/errors.h"

namespace evovox {
namespace {

using test::input_error_of;

TEST(MaterialLibrary, BuiltinsLoadWithPaperValues) {
  const auto names = MaterialLibrary::builtin_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "paper-two"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "paper-ten"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "polyjet"), names.end());

  const MaterialLibrary two = MaterialLibrary::builtin("paper-two");
  ASSERT_EQ(two.size(), 2u);
  EXPECT_DOUBLE_EQ(two.at(*two.find("soft")).youngs_modulus_pa, 1e9);
  EXPECT_DOUBLE_EQ(two.at(*two.find("stiff")).youngs_modulus_pa, 1e10);
  EXPECT_DOUBLE_EQ(two.at(1).poisson_ratio, 0.3);
  EXPECT_DOUBLE_EQ(two.at(1).density_kg_per_m3, 1000.0);

  const MaterialLibrary ten = MaterialLibrary::builtin("paper-ten");
  ASSERT_EQ(ten.size(), 10u);
  const auto order = ten.indices_by_stiffness();
  for (std::size_t i = 0; i < order.size(); ++i) {
    EXPECT_DOUBLE_EQ(ten.at(order[i]).youngs_modulus_pa, 1e9 * static_cast<double>(i + 1));
  }
  const MaterialLibrary polyjet = MaterialLibrary::builtin("polyjet");
  for (const Material& m : polyjet.materials()) EXPECT_FALSE(m.source.empty()) << m.name;
}

TEST(MaterialLibrary, JsonRoundTrip) {
  const MaterialLibrary original = MaterialLibrary::builtin("polyjet");
  const MaterialLibrary copy = MaterialLibrary::from_json_text(original.to_json_text(), "copy");
  ASSERT_EQ(copy.size(), original.size());
  for (std::size_t i = 1; i <= copy.size(); ++i) {
    EXPECT_EQ(copy.at(i).name, original.at(i).name);
    EXPECT_EQ(copy.at(i).youngs_modulus_pa, original.at(i).youngs_modulus_pa);
    EXPECT_EQ(copy.at(i).color, original.at(i).color);
  }
}

std::string library_with(const std::string& field_text) {
  return R"({"name": "t", "materials": [{"name": "a", )" + field_text + "}]}";
}

TEST(MaterialLibrary, ValidationNamesFileMaterialFieldAndRange) {
  const std::string negative = input_error_of([] {
    MaterialLibrary::from_json_text(
        library_with(R"("youngs_modulus_pa": -5, "poisson_ratio": 0.3, "density_kg_per_m3": 1000)"), "lib.json");
  });
  EXPECT_NE(negative.find("lib.json"), std::string::npos) << negative;
  EXPECT_NE(negative.find("'a'"), std::string::npos) << negative;
  EXPECT_NE(negative.find("youngs_modulus_pa"), std::string::npos) << negative;
  EXPECT_NE(negative.find("1e-6 <= E <= 1e15 Pa"), std::string::npos) << negative;
  // Values that would overflow a model's matrices are out of range too.
  const std::string huge = input_error_of([] {
    MaterialLibrary::from_json_text(
        library_with(R"("youngs_modulus_pa": 1e308, "poisson_ratio": 0.3, "density_kg_per_m3": 1000)"), "lib.json");
  });
  EXPECT_NE(huge.find("field 'youngs_modulus_pa' = 1e+308 is outside the allowed range"), std::string::npos) << huge;

  const std::string incompressible = input_error_of([] {
    MaterialLibrary::from_json_text(
        library_with(R"("youngs_modulus_pa": 1e9, "poisson_ratio": 0.5, "density_kg_per_m3": 1000)"), "lib.json");
  });
  EXPECT_NE(incompressible.find("poisson_ratio"), std::string::npos) << incompressible;
  EXPECT_NE(incompressible.find("-1 < nu < 0.5"), std::string::npos) << incompressible;

  const std::string no_density = input_error_of([] {
    MaterialLibrary::from_json_text(library_with(R"("youngs_modulus_pa": 1e9, "poisson_ratio": 0.3)"), "lib.json");
  });
  EXPECT_NE(no_density.find("density_kg_per_m3"), std::string::npos) << no_density;

  const std::string malformed = input_error_of([] { MaterialLibrary::from_json_text("{\"name\": ", "broken.json"); });
  EXPECT_NE(malformed.find("broken.json"), std::string::npos) << malformed;
  EXPECT_NE(malformed.find("malformed JSON"), std::string::npos) << malformed;

  const std::string duplicate = input_error_of([] {
    MaterialLibrary::from_json_text(
        R"({"name": "t", "materials": [
          {"name": "a", "youngs_modulus_pa": 1e9, "poisson_ratio": 0.3, "density_kg_per_m3": 1000},
          {"name": "a", "youngs_modulus_pa": 2e9, "poisson_ratio": 0.3, "density_kg_per_m3": 1000}]})",
        "dup.json");
  });
  EXPECT_NE(duplicate.find("appears twice"), std::string::npos) << duplicate;

  const std::string unknown = input_error_of([] { MaterialLibrary::builtin("no-such-library"); });
  EXPECT_NE(unknown.find("paper-two"), std::string::npos) << unknown;
}

TEST(VoxelLayout, JsonRoundTripKeepsOrientation) {
  VoxelLayout layout({4, 3, 2}, 2e-3, MaterialIndex{1});
  layout.set(0, 0, 0, 2);
  layout.set(3, 2, 1, 0);
  layout.set(1, 2, 0, 11);
  const VoxelLayout copy = VoxelLayout::from_json_text(layout.to_json_text(), "copy");
  EXPECT_EQ(copy.size(), layout.size());
  EXPECT_DOUBLE_EQ(copy.voxel_size_m(), 2e-3);
  EXPECT_EQ(copy.materials(), layout.materials());
  // Rows are written top first: the first row string of layer 0 is y = 2.
  EXPECT_NE(layout.to_json_text().find("\"1b11\""), std::string::npos);
}

TEST(VoxelLayout, FileRoundTripIsAtomic) {
  const auto dir = std::filesystem::temp_directory_path() / "evovox_layout_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / "beam.json";
  VoxelLayout layout({5, 2, 1}, 1e-3, MaterialIndex{2});
  layout.save_file(path);
  EXPECT_EQ(VoxelLayout::load_file(path).materials(), layout.materials());
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << "temporary file left behind";
  }
  std::filesystem::remove_all(dir);
}

TEST(VoxelLayout, BadInputGivesSpecificErrors) {
  const std::string mismatch = input_error_of([] {
    VoxelLayout::from_json_text(R"({"size": [3, 1, 1], "voxel_size_m": 0.001, "layers": [["11"]]})", "short.json");
  });
  EXPECT_NE(mismatch.find("short.json"), std::string::npos) << mismatch;
  EXPECT_NE(mismatch.find("nx = 3"), std::string::npos) << mismatch;

  const std::string layers = input_error_of([] {
    VoxelLayout::from_json_text(R"({"size": [2, 1, 2], "voxel_size_m": 0.001, "layers": [["11"]]})", "z.json");
  });
  EXPECT_NE(layers.find("nz = 2"), std::string::npos) << layers;

  const std::string character = input_error_of([] {
    VoxelLayout::from_json_text(R"({"size": [2, 1, 1], "voxel_size_m": 0.001, "layers": [["1#"]]})", "c.json");
  });
  EXPECT_NE(character.find("'#'"), std::string::npos) << character;

  const std::string size = input_error_of([] {
    VoxelLayout::from_json_text(R"({"size": [0, 1, 1], "voxel_size_m": 0.001, "layers": []})", "s.json");
  });
  EXPECT_NE(size.find(">= 1"), std::string::npos) << size;

  const std::string voxel = input_error_of([] {
    VoxelLayout::from_json_text(R"({"size": [1, 1, 1], "voxel_size_m": -1, "layers": [["1"]]})", "v.json");
  });
  EXPECT_NE(voxel.find("voxel_size_m"), std::string::npos) << voxel;

  const std::string data = input_error_of([] { VoxelLayout({2, 2, 1}, 1e-3, std::vector<MaterialIndex>(3, 1)); });
  EXPECT_NE(data.find("3 voxel values"), std::string::npos) << data;

  EXPECT_NE(input_error_of([] { VoxelLayout::load_file("/nonexistent/layout.json"); }).find("/nonexistent/layout.json"),
            std::string::npos);
}

TEST(VoxelLayout, RecordsItsMaterialLibrary) {
  VoxelLayout layout({3, 2, 1}, 1e-3, std::vector<MaterialIndex>{1, 2, 1, 2, 1, 2});
  EXPECT_EQ(layout.library(), nullptr);
  EXPECT_EQ(VoxelLayout::from_json_text(layout.to_json_text(), "plain").library(), nullptr);

  // A built-in library is recorded by name.
  layout.set_library(std::make_shared<const MaterialLibrary>(MaterialLibrary::builtin("paper-ten")));
  const std::string by_name = layout.to_json_text();
  EXPECT_NE(by_name.find("\"materials\": \"paper-ten\""), std::string::npos) << by_name;
  const VoxelLayout named = VoxelLayout::from_json_text(by_name, "named");
  ASSERT_NE(named.library(), nullptr);
  EXPECT_EQ(named.library()->name(), "paper-ten");
  EXPECT_EQ(named.materials(), layout.materials());

  // Any other library travels in full, and comes back equal.
  Material a{"a", 2e6, 0.3, 1100.0, {}, "test"};
  Material b{"b", 3e9, 0.35, 1200.0, {}, "test"};
  const MaterialLibrary own("own", "made here", {a, b});
  layout.set_library(std::make_shared<const MaterialLibrary>(own));
  const VoxelLayout embedded = VoxelLayout::from_json_text(layout.to_json_text(), "embedded");
  ASSERT_NE(embedded.library(), nullptr);
  EXPECT_EQ(embedded.library()->to_json_text(), own.to_json_text());

  // The command-line option wins when given, the recorded library otherwise.
  EXPECT_EQ(library_for(embedded, "paper-two", false).name(), "own");
  EXPECT_EQ(library_for(embedded, "paper-two", true).name(), "paper-two");
  EXPECT_EQ(library_for(VoxelLayout({1, 1, 1}, 1e-3, MaterialIndex{1}), "paper-two", false).name(), "paper-two");

  // Bad records name the file and the field.
  const std::string body = R"("size": [2, 1, 1], "voxel_size_m": 0.001, "layers": [["13"]])";
  EXPECT_NE(input_error_of([&] { VoxelLayout::from_json_text("{\"materials\": \"paper-two\", " + body + "}", "f.json"); })
                .find("f.json: material index 3 is outside the recorded library 'paper-two'"),
            std::string::npos);
  EXPECT_NE(input_error_of([&] { VoxelLayout::from_json_text("{\"materials\": \"nope\", " + body + "}", "f.json"); })
                .find("f.json: field 'materials' = 'nope' is not a built-in library"),
            std::string::npos);
  EXPECT_NE(input_error_of([&] { VoxelLayout::from_json_text("{\"materials\": 3, " + body + "}", "f.json"); })
                .find("field 'materials' must be a library name or a library object"),
            std::string::npos);
}

TEST(VoxelLayout, ParsesGridSizes) {
  EXPECT_EQ(parse_grid_size("40x10", "--shape"), (GridSize{40, 10, 1}));
  EXPECT_EQ(parse_grid_size("40x10x4", "--shape"), (GridSize{40, 10, 4}));
  EXPECT_NE(input_error_of([] { parse_grid_size("40x", "--shape"); }).find("--shape"), std::string::npos);
  EXPECT_NE(input_error_of([] { parse_grid_size("0x3", "--shape"); }).find("positive"), std::string::npos);
  EXPECT_NE(input_error_of([] { parse_grid_size("2x3x4x5", "--shape"); }).find("--shape"), std::string::npos);
}

TEST(VoxelLayout, CountsFaceConnectedPieces) {
  VoxelLayout layout({3, 3, 1}, 1e-3, MaterialIndex{0});
  EXPECT_EQ(layout.face_connected_components(), 0);
  layout.set(0, 0, 0, 1);
  layout.set(1, 1, 0, 1);  // touches the first only at a corner
  EXPECT_EQ(layout.face_connected_components(), 2);
  layout.set(1, 0, 0, 2);
  EXPECT_EQ(layout.face_connected_components(), 1);
}

}  // namespace
}  // namespace evovox
