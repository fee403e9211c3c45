// PolyJet slice stacks: the printer grid's arithmetic, every pixel against the layout voxel it
// samples, per-voxel volumes from the written images, dithered fractions of graded voxels, the
// palette and grading files' validation. Every check reads the PNG files back.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "evovox/geometry/png_rows.h"
#include "evovox/geometry/printer_slices.h"
#include "evovox/materials/grading.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/material_library.h"
#include "support/errors.h"
#include "support/files.h"
#include "support/layouts.h"

namespace evovox::geometry {
namespace {

namespace fs = std::filesystem;

// A directory of this test's own (ctest runs parameterised cases in parallel processes).
fs::path own_directory(const std::string& prefix) {
  std::string name = prefix + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return test::fresh_directory(name);
}

// The action's InputError names every one of `parts`.
void expect_refused(const std::function<void()>& action, const std::vector<std::string>& parts) {
  const std::string message = test::input_error_of(action);
  ASSERT_FALSE(message.empty()) << "no InputError";
  for (const std::string& part : parts) EXPECT_NE(message.find(part), std::string::npos) << message << " lacks " << part;
}

// The printer voxels of every layout voxel, counted from the written slices: the colour of each
// pixel is mapped back to its material, the pixel to the layout voxel holding its centre.
struct ReadBack {
  std::vector<std::map<int, long>> per_voxel;  // layout voxel -> material index (0 empty) -> printer voxels
  std::array<long, 3> pixels{};
  long mismatches = 0;  // pixels whose colour is no palette colour
};

ReadBack read_slices(const fs::path& dir, const VoxelLayout& layout, const ResinPalette& palette, const PrinterGrid& grid) {
  ReadBack back;
  back.per_voxel.resize(layout.size().count());
  const auto manifest = nlohmann::json::parse(std::ifstream(dir / "manifest.json"));
  const long slices = manifest["slices"].get<long>();
  back.pixels[2] = slices;
  const double h = layout.voxel_size_m();
  for (long k = 0; k < slices; ++k) {
    const RgbImage image = read_png_rgb(dir / slice_file_name(k + 1, slices));
    back.pixels[0] = image.width;
    back.pixels[1] = image.height;
    const int z = std::min(layout.size().nz - 1, static_cast<int>(std::floor((k + 0.5) * grid.layer_m / h)));
    for (int r = 0; r < image.height; ++r) {
      const long j = image.height - 1 - r;
      const int y = std::min(layout.size().ny - 1, static_cast<int>(std::floor((j + 0.5) * grid.pitch_y_m() / h)));
      for (int i = 0; i < image.width; ++i) {
        const int x = std::min(layout.size().nx - 1, static_cast<int>(std::floor((i + 0.5) * grid.pitch_x_m() / h)));
        const std::uint8_t* p = &image.rgb[(static_cast<std::size_t>(r) * image.width + i) * 3];
        const Rgb c{p[0], p[1], p[2]};
        int m = -1;
        if (c == palette.background) m = 0;
        for (std::size_t q = 0; q < palette.resins.size(); ++q) {
          if (palette.resins[q].color == c) m = static_cast<int>(q) + 1;
        }
        if (m < 0) {
          ++back.mismatches;
          continue;
        }
        ++back.per_voxel[layout.linear_index(x, y, z)][m];
      }
    }
  }
  return back;
}

// (grid, voxel edge m, dpi x, dpi y, layer m)
using GridCase = std::tuple<GridSize, double, double, double, double>;

class SliceGrids : public ::testing::TestWithParam<GridCase> {};

TEST_P(SliceGrids, EveryPixelCarriesItsVoxelsMaterialAndVolumesMatch) {
  const auto [size, voxel, dpi_x, dpi_y, layer] = GetParam();
  const MaterialLibrary library = MaterialLibrary::builtin("polyjet");
  const VoxelLayout layout = test::random_layout(size, 7, {5, 0.2, voxel});
  PrinterGrid grid;
  grid.dpi_x = dpi_x;
  grid.dpi_y = dpi_y;
  grid.layer_m = layer;
  const ResinPalette palette = ResinPalette::defaults(library);
  const fs::path dir = own_directory("evovox_slices_grid");
  const SliceSummary summary = write_printer_slices(layout, library, nullptr, palette, grid, dir);

  // The grid arithmetic: round(size / pitch) printer voxels along each axis.
  const std::array<double, 3> length{size.nx * voxel, size.ny * voxel, size.nz * voxel};
  const std::array<double, 3> pitch{0.0254 / dpi_x, 0.0254 / dpi_y, layer};
  const ReadBack back = read_slices(dir, layout, palette, grid);
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(back.pixels[a], std::max(1L, std::lround(length[a] / pitch[a]))) << "axis " << a;
    EXPECT_EQ(summary.printer_voxels[a], back.pixels[a]);
    EXPECT_NEAR(summary.printed_size_m[a], length[a], 0.5 * pitch[a] + 1e-12) << "axis " << a;
  }
  EXPECT_EQ(back.mismatches, 0);
  EXPECT_EQ(summary.files.size(), static_cast<std::size_t>(back.pixels[2]));
  // Every printer voxel of a layout voxel carries its material (or the background), and each
  // voxel's volume is the layout's within one pitch along each axis.
  std::vector<long long> totals(library.size() + 1, 0);
  const double per_voxel_count = (voxel / pitch[0]) * (voxel / pitch[1]) * (voxel / pitch[2]);
  for (std::size_t v = 0; v < back.per_voxel.size(); ++v) {
    const auto& counts = back.per_voxel[v];
    ASSERT_EQ(counts.size(), 1u) << "voxel " << v << " holds pixels of several materials";
    EXPECT_EQ(counts.begin()->first, layout.materials()[v]) << "voxel " << v;
    const double low = std::max(0.0, voxel / pitch[0] - 1) * std::max(0.0, voxel / pitch[1] - 1) *
                       std::max(0.0, voxel / pitch[2] - 1);
    const double high = (voxel / pitch[0] + 1) * (voxel / pitch[1] + 1) * (voxel / pitch[2] + 1);
    EXPECT_GE(counts.begin()->second, std::floor(low)) << "voxel " << v << " (about " << per_voxel_count << ")";
    EXPECT_LE(counts.begin()->second, std::ceil(high)) << "voxel " << v << " (about " << per_voxel_count << ")";
    totals[counts.begin()->first] += counts.begin()->second;
  }
  // The manifest's counts are the images'.
  for (std::size_t m = 1; m <= library.size(); ++m) EXPECT_EQ(summary.voxels_per_material[m - 1], totals[m]) << m;
  EXPECT_EQ(summary.empty_voxels, totals[0]);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(
    PrinterGrids, SliceGrids,
    ::testing::Values(GridCase{{4, 3, 2}, 1e-3, 600, 600, 27e-6},      // PolyJet: 23.6 x 23.6 x 37 per voxel
                      GridCase{{5, 2, 3}, 0.5e-3, 600, 300, 16e-6},    // unequal dpi, thinner layers
                      GridCase{{3, 4, 1}, 2e-3, 150, 200, 0.25e-3},    // a 2-D layout, coarse printer
                      GridCase{{2, 2, 2}, 0.1e-3, 600, 600, 27e-6},    // voxels of 2.4 x 2.4 x 3.7 printer voxels
                      GridCase{{6, 1, 2}, 1.3e-3, 1600, 1600, 14e-6}));  // high resolution, odd ratios

TEST(PrinterSlices, LayoutRowsAndLayersKeepTheirOrientation) {
  // Material 1 at the bottom left (x = 0, y = 0, z = 0), 2 elsewhere: the first slice's bottom
  // left pixel is material 1, its top right is 2, and the top slice has no 1 at all.
  const MaterialLibrary library = MaterialLibrary::builtin("polyjet");
  VoxelLayout layout(GridSize{2, 2, 2}, 1e-3, MaterialIndex{2});
  layout.set(0, 0, 0, 1);
  PrinterGrid grid;
  const ResinPalette palette = ResinPalette::defaults(library);
  const fs::path dir = own_directory("evovox_slices_orientation");
  const SliceSummary s = write_printer_slices(layout, library, nullptr, palette, grid, dir);
  const RgbImage first = read_png_rgb(s.files.front());
  const auto colour = [&](const RgbImage& im, int column, int row) {
    const std::uint8_t* p = &im.rgb[(static_cast<std::size_t>(row) * im.width + column) * 3];
    return Rgb{p[0], p[1], p[2]};
  };
  EXPECT_EQ(colour(first, 0, first.height - 1), palette.resins[0].color);
  EXPECT_EQ(colour(first, first.width - 1, 0), palette.resins[1].color);
  const RgbImage top = read_png_rgb(s.files.back());
  EXPECT_EQ(colour(top, 0, top.height - 1), palette.resins[1].color);
  EXPECT_EQ(fs::path(s.files.front()).filename(), "slice_00001.png");
  // A second, shorter export into the same directory leaves no slice of the first behind.
  grid.layer_m = 0.1e-3;
  write_printer_slices(layout, library, nullptr, palette, grid, dir);
  long files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.path().extension() == ".png" ? 1 : 0;
  EXPECT_EQ(files, 20);
  fs::remove_all(dir);
}

// (fraction, voxel edge m, dpi, layer m)
using DitherCase = std::tuple<double, double, double, double>;
class Dithering : public ::testing::TestWithParam<DitherCase> {};

TEST_P(Dithering, EachVoxelsPrintedFractionIsItsOwnWithinTwoPercent) {
  const auto [base, voxel, dpi, layer] = GetParam();
  const MaterialLibrary library = MaterialLibrary::builtin("polyjet");
  // 4 x 3 x 2 voxels of TangoBlackPlus graded towards VeroWhitePlus, fractions around `base`.
  VoxelLayout layout(GridSize{4, 3, 2}, voxel, MaterialIndex{1});
  layout.set(3, 2, 1, kEmptyVoxel);
  Grading grading{3, std::vector<double>(layout.size().count(), 0.0)};
  std::mt19937 rng(11);
  for (std::size_t v = 0; v < grading.fractions.size(); ++v) {
    if (layout.materials()[v] == kEmptyVoxel) continue;
    const double f = base + 0.1 * (static_cast<double>(rng() % 1000) / 1000.0 - 0.5);
    grading.fractions[v] = std::clamp(f, 0.0, 1.0);
  }
  grading.fractions[0] = 0.0;  // pure base material
  grading.fractions[1] = 1.0;  // pure second material
  PrinterGrid grid;
  grid.dpi_x = grid.dpi_y = dpi;
  grid.layer_m = layer;
  const ResinPalette palette = ResinPalette::defaults(library);
  const fs::path dir = own_directory("evovox_slices_dither");
  const SliceSummary s = write_printer_slices(layout, library, &grading, palette, grid, dir);
  EXPECT_EQ(s.graded_voxels, grading.mixed_count(layout));
  const ReadBack back = read_slices(dir, layout, palette, grid);
  EXPECT_EQ(back.mismatches, 0);
  double worst = 0.0;
  for (std::size_t v = 0; v < back.per_voxel.size(); ++v) {
    if (layout.materials()[v] == kEmptyVoxel) continue;
    const auto& c = back.per_voxel[v];
    const double to = c.count(3) ? static_cast<double>(c.at(3)) : 0.0;
    const double own = c.count(1) ? static_cast<double>(c.at(1)) : 0.0;
    ASSERT_EQ(c.size(), (to > 0 ? 1u : 0u) + (own > 0 ? 1u : 0u)) << "voxel " << v << " holds a third material";
    const double printed = to / (to + own);
    worst = std::max(worst, std::abs(printed - grading.fractions[v]));
    EXPECT_NEAR(printed, grading.fractions[v], 0.02) << "voxel " << v << " of " << (to + own) << " printer voxels";
  }
  EXPECT_EQ(back.per_voxel[0].count(3), 0u);  // fraction 0: none of the second material
  EXPECT_EQ(back.per_voxel[1].count(1), 0u);  // fraction 1: all of it
  RecordProperty("worst_fraction_error", std::to_string(worst));
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Fractions, Dithering,
                         ::testing::Values(DitherCase{0.05, 1e-3, 600, 27e-6}, DitherCase{0.25, 1e-3, 600, 27e-6},
                                           DitherCase{0.5, 1e-3, 600, 27e-6}, DitherCase{0.73, 1e-3, 600, 27e-6},
                                           DitherCase{0.95, 1e-3, 600, 27e-6}, DitherCase{0.5, 0.5e-3, 600, 27e-6},
                                           DitherCase{0.33, 2e-3, 300, 50e-6}, DitherCase{0.61, 1e-3, 1600, 14e-6}));

TEST(Dithering, ThresholdsAreEvenlySpreadOverAnyBox) {
  // Over boxes of many sizes and positions, the share of thresholds below f is f within 1 %.
  for (const auto& [i0, j0, k0, n] : std::vector<std::array<long, 4>>{{0, 0, 0, 8}, {13, 7, 3, 12}, {500, 90, 1000, 20},
                                                                        {123456, 654321, 7, 17}}) {
    for (double f : {0.1, 0.37, 0.5, 0.9}) {
      long below = 0;
      for (long i = 0; i < n; ++i)
        for (long j = 0; j < n; ++j)
          for (long k = 0; k < n; ++k) below += dither_threshold(i0 + i, j0 + j, k0 + k) < f ? 1 : 0;
      EXPECT_NEAR(static_cast<double>(below) / static_cast<double>(n * n * n), f, 0.01) << "box at " << i0 << " of " << n;
    }
  }
}

TEST(ResinPalettes, FilesChangeResinsAndColoursAndBadOnesAreRefused) {
  const MaterialLibrary library = MaterialLibrary::builtin("polyjet");
  const ResinPalette p = ResinPalette::from_json_text(
      R"({"background": "#000001", "resins": {"VeroClear": {"resin": "RGD810", "color": "#00ff00"}}})", "p.json", library);
  EXPECT_EQ(p.background, (Rgb{0, 0, 1}));
  const auto clear = std::find_if(p.resins.begin(), p.resins.end(), [](const auto& r) { return r.material == "VeroClear"; });
  ASSERT_NE(clear, p.resins.end());
  EXPECT_EQ(clear->resin, "RGD810");
  EXPECT_EQ(clear->color, (Rgb{0, 255, 0}));
  EXPECT_EQ(p.resins.front().resin, "TangoBlackPlus");  // the others keep their defaults
  expect_refused(
      [&] { ResinPalette::from_json_text(R"({"resins": {"Unobtainium": {"resin": "x"}}})", "p.json", library); },
      {"p.json", "resins/Unobtainium", "TangoBlackPlus"});
  expect_refused(
      [&] { ResinPalette::from_json_text(R"({"resins": {"VeroClear": {"color": "#f4f4f4"}}})", "p.json", library); },
      {"p.json", "VeroClear", "VeroWhitePlus", "#f4f4f4"});
  expect_refused([&] { ResinPalette::from_json_text(R"({"background": "#202020"})", "p.json", library); },
                           {"p.json", "background"});
  expect_refused([&] { ResinPalette::from_json_text(R"({"background": "black"})", "p.json", library); },
                           {"p.json", "background", "#rrggbb"});
  expect_refused([&] { ResinPalette::from_json_text(R"({"colours": {}})", "p.json", library); },
                           {"p.json", "colours"});
  // paper-two's soft material is white: the default background moves to black, then magenta.
  EXPECT_EQ(ResinPalette::defaults(MaterialLibrary::builtin("paper-two")).background, (Rgb{255, 0, 255}));
  EXPECT_EQ(ResinPalette::defaults(library).background, (Rgb{255, 255, 255}));
}

TEST(Gradings, LayoutFilesCarryThemAndBadOnesAreRefused) {
  VoxelLayout layout(GridSize{3, 1, 1}, 1e-3, MaterialIndex{1});
  layout.set(2, 0, 0, kEmptyVoxel);
  const Grading g{2, {0.25, 1.0, 0.0}};
  const std::string text = graded_layout_json_text(layout, g);
  const VoxelLayout back = VoxelLayout::from_json_text(text, "g.json");  // an ordinary layout as well
  EXPECT_EQ(back.materials(), layout.materials());
  const auto read = grading_from_json_text(text, "g.json", back, 2);
  ASSERT_TRUE(read.has_value());
  EXPECT_EQ(read->to, 2);
  EXPECT_EQ(read->fractions, g.fractions);
  EXPECT_EQ(read->mixed_count(layout), 1u);
  EXPECT_EQ(read->graded_count(layout), 2u);  // a fraction of 1 is graded (all of `to`), not mixed
  EXPECT_EQ((Grading{1, {0.5, 0.5, 0.0}}.graded_count(layout)), 0u);  // grading towards its own material
  EXPECT_FALSE(grading_from_json_text(layout.to_json_text(), "plain.json", layout, 2).has_value());
  // Commands with one material per voxel refuse a file that grades any voxel, and only those.
  const fs::path dir = own_directory("evovox_graded_refusal");
  const fs::path graded = dir / "graded.json", flat = dir / "flat.json", zero = dir / "zero.json";
  std::ofstream(graded) << text;
  std::ofstream(flat) << layout.to_json_text();
  std::ofstream(zero) << graded_layout_json_text(layout, Grading{2, {0.0, 0.0, 0.0}});
  expect_refused([&] { refuse_graded_layout(graded, back, 2, "this command reads one material per voxel"); },
                 {"graded.json: field 'grading' grades 2 voxels, and this command reads one material per voxel"});
  EXPECT_NO_THROW(refuse_graded_layout(flat, back, 2, "-"));
  EXPECT_NO_THROW(refuse_graded_layout(zero, back, 2, "-"));
  fs::remove_all(dir);
  auto with = [&](const std::string& grading) {
    nlohmann::json doc = nlohmann::json::parse(layout.to_json_text());
    doc["grading"] = nlohmann::json::parse(grading);
    return doc.dump();
  };
  expect_refused([&] { grading_from_json_text(with(R"({"to": 3, "fractions": [0, 0, 0]})"), "g.json", layout, 2); },
                           {"g.json", "grading/to"});
  expect_refused([&] { grading_from_json_text(with(R"({"to": 2, "fractions": [0, 0]})"), "g.json", layout, 2); },
                           {"g.json", "grading/fractions", "3 numbers"});
  expect_refused([&] { grading_from_json_text(with(R"({"to": 2, "fractions": [0, 1.5, 0]})"), "g.json", layout, 2); },
                           {"g.json", "grading/fractions/1"});
  expect_refused([&] { grading_from_json_text(with(R"({"to": 2, "fractions": [0, 0, 0.5]})"), "g.json", layout, 2); },
                           {"g.json", "grading/fractions/2", "empty voxel"});
  expect_refused([&] { grading_from_json_text(with(R"([1, 2])"), "g.json", layout, 2); }, {"g.json", "grading"});
}

TEST(PrinterGrids, APartLargerThanTheTrayIsRefusedBeforeAnythingIsWritten) {
  const MaterialLibrary library = MaterialLibrary::builtin("polyjet");
  const VoxelLayout metre(GridSize{4, 2, 1}, 1.0, MaterialIndex{1});  // 4 x 2 x 1 m
  const fs::path dir = own_directory("evovox_slices_tray");
  expect_refused([&] { write_printer_slices(metre, library, nullptr, ResinPalette::defaults(library), PrinterGrid{}, dir); },
                 {"4000.0 x 2000.0 x 1000.0 mm", "490 x 390 x 200 mm"});
  EXPECT_FALSE(fs::exists(dir / "slice_00001.png"));
  fs::remove_all(dir);
}

TEST(PrinterGrids, OutOfRangeSettingsAreRefused) {
  std::string error;
  PrinterGrid g;
  EXPECT_TRUE(g.IsValid(&error));
  g.dpi_x = 5;
  EXPECT_FALSE(g.IsValid(&error));
  EXPECT_NE(error.find("dpi_x"), std::string::npos);
  g = PrinterGrid{};
  g.layer_m = 2e-3;
  EXPECT_FALSE(g.IsValid(&error));
  EXPECT_NE(error.find("layer"), std::string::npos);
  g = PrinterGrid{};
  g.compression = 12;
  EXPECT_FALSE(g.IsValid(&error));
  EXPECT_EQ(slice_file_name(7, 37), "slice_00007.png");
  EXPECT_EQ(slice_file_name(7, 123456), "slice_000007.png");
}

}  // namespace
}  // namespace evovox::geometry
