// Surfaces of voxel layouts and the printable exports: every body closed, manifold, free of
// self-intersections and of exactly the voxels' volume; 3MF and STL read back; voxelisation of
// meshes against analytic volumes; refusal of meshes that bound no solid.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <tuple>

#include <nlohmann/json.hpp>

#include "evovox/fem/modal_model.h"
#include "evovox/geometry/layout_export.h"
#include "evovox/geometry/mesh_io.h"
#include "evovox/geometry/picture.h"
#include "evovox/geometry/surface_check.h"
#include "evovox/geometry/three_mf.h"
#include "evovox/geometry/voxel_surface.h"
#include "evovox/geometry/voxelize.h"
#include "evovox/geometry/vtu.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/material_library.h"
#include "support/layouts.h"

namespace evovox::geometry {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "evovox_geometry_test";
  fs::create_directories(dir);
  return dir / name;
}

VoxelLayout checkerboard(GridSize size) {
  VoxelLayout layout(size, 1e-3);
  for (int z = 0; z < size.nz; ++z)
    for (int y = 0; y < size.ny; ++y)
      for (int x = 0; x < size.nx; ++x) layout.set(x, y, z, static_cast<MaterialIndex>(1 + (x + y + z) % 2));
  return layout;
}

std::size_t count_of(const VoxelLayout& layout, MaterialIndex m) {
  return static_cast<std::size_t>(std::count(layout.materials().begin(), layout.materials().end(), m));
}

// Every material's body is a valid solid holding exactly that material's voxels.
void expect_valid_bodies(const VoxelLayout& layout, int materials, bool merge) {
  SurfaceOptions options;
  options.merge_coplanar_faces = merge;
  const double voxel_mm3 = std::pow(layout.voxel_size_m() / options.unit_m, 3);
  for (int m = 1; m <= materials; ++m) {
    const auto material = static_cast<MaterialIndex>(m);
    const TriangleSurface surface = material_surface(layout, material, options);
    if (count_of(layout, material) == 0) {
      EXPECT_TRUE(surface.triangles.empty());
      continue;
    }
    const SurfaceCheck check = check_surface(surface);
    EXPECT_TRUE(check.is_polygon_mesh) << "material " << m << " merge " << merge;
    EXPECT_TRUE(check.is_closed) << "material " << m << " merge " << merge;
    EXPECT_EQ(check.self_intersections, 0u) << "material " << m << " merge " << merge;
    EXPECT_TRUE(check.ok()) << (check.problems.empty() ? "" : check.problems.front());
    EXPECT_NEAR(check.volume, static_cast<double>(count_of(layout, material)) * voxel_mm3, 1e-9 * check.volume)
        << "material " << m << " merge " << merge;
  }
}

TEST(VoxelSurface, SolidBlockIsTwelveTrianglesWhenMerged) {
  const VoxelLayout block(GridSize{10, 7, 4}, 1e-3, MaterialIndex{1});
  SurfaceOptions merged;
  const TriangleSurface s = material_surface(block, 1, merged);
  EXPECT_EQ(s.triangle_count(), 12u);
  EXPECT_EQ(s.vertex_count(), 8u);
  EXPECT_NEAR(check_surface(s).volume, 280.0, 1e-9);
  SurfaceOptions squares;
  squares.merge_coplanar_faces = false;
  const TriangleSurface unmerged = material_surface(block, 1, squares);
  EXPECT_EQ(unmerged.triangle_count(), 2u * 2u * (10 * 7 + 10 * 4 + 7 * 4));
  EXPECT_NEAR(check_surface(unmerged).volume, 280.0, 1e-9);
}

TEST(VoxelSurface, RandomTwoMaterialLayoutGivesValidBodies) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const VoxelLayout layout = test::random_layout(GridSize{7, 6, 5}, seed, {2, 0.3});
    expect_valid_bodies(layout, 2, true);
    expect_valid_bodies(layout, 2, false);
  }
}

// Closed, manifold, free of self-intersections and of exactly the voxels' volume, merged or
// not, for random layouts of one to three materials with and without empty voxels. Before the
// pairing rule at edges where two voxels touch (voxel_surface.cpp, pair_faces_across_edges)
// looked at both ends of the edge, 13 % of such bodies had an edge shared by four triangles.
class RandomBodies : public ::testing::TestWithParam<std::tuple<unsigned, double, int>> {};

TEST_P(RandomBodies, AreValidSolids) {
  const auto [seed, empty_fraction, materials] = GetParam();
  const VoxelLayout layout = test::random_layout(GridSize{6, 5, 4}, seed, {materials, empty_fraction});
  expect_valid_bodies(layout, materials, true);
  expect_valid_bodies(layout, materials, false);
}

INSTANTIATE_TEST_SUITE_P(SeedsFractionsMaterials, RandomBodies,
                         ::testing::Combine(::testing::Range(1u, 21u), ::testing::Values(0.0, 0.3, 0.5),
                                            ::testing::Values(2, 3)));

TEST(VoxelSurface, EdgeContactJoinedAroundBothEndsIsManifold) {
  // Voxels (3,0,0) and (3,1,1) touch only along the edge x in [3, 4], y = z = 1, and are joined
  // through the columns x = 2 and x = 4 around both of its ends: the smallest layout that broke
  // the surface builder (found by the sweep above).
  VoxelLayout layout(GridSize{6, 3, 3}, 1e-3);
  for (const auto& [x, y, z] : std::vector<std::array<int, 3>>{
           {2, 0, 0}, {3, 0, 0}, {4, 0, 0}, {4, 1, 0}, {2, 0, 1}, {2, 1, 1}, {3, 1, 1}, {4, 1, 1}}) {
    layout.set(x, y, z, 1);
  }
  expect_valid_bodies(layout, 1, true);
  expect_valid_bodies(layout, 1, false);
}

TEST(VoxelSurface, CheckerboardOfEdgeAndCornerContactsGivesManifoldBodies) {
  // Every voxel touches its own material only along edges and at corners: the worst case.
  for (const GridSize size : {GridSize{4, 4, 4}, GridSize{5, 3, 1}, GridSize{6, 5, 3}}) {
    const VoxelLayout layout = checkerboard(size);
    expect_valid_bodies(layout, 2, true);
    expect_valid_bodies(layout, 2, false);
  }
}

TEST(VoxelSurface, CornerTouchingVoidsAndDiagonalPairs) {
  // Two voxels sharing only an edge, and a 2x2x2 block missing two opposite corners (two voids
  // that touch at the centre vertex).
  VoxelLayout edge(GridSize{2, 2, 1}, 1e-3);
  edge.set(0, 0, 0, 1);
  edge.set(1, 1, 0, 1);
  expect_valid_bodies(edge, 1, true);
  const TriangleSurface s = material_surface(edge, 1, {});
  EXPECT_EQ(s.vertex_count(), 16u);  // the shared edge has one copy per cube

  VoxelLayout block(GridSize{2, 2, 2}, 1e-3, MaterialIndex{1});
  block.set(0, 0, 0, kEmptyVoxel);
  block.set(1, 1, 1, kEmptyVoxel);
  expect_valid_bodies(block, 1, true);
  expect_valid_bodies(block, 1, false);
}

TEST(VoxelSurface, HollowBoxHasInwardFacingCavity) {
  VoxelLayout box(GridSize{5, 5, 5}, 2e-3, MaterialIndex{1});
  box.set(2, 2, 2, kEmptyVoxel);
  expect_valid_bodies(box, 1, true);
  const SurfaceCheck check = check_surface(material_surface(box, 1, {}));
  EXPECT_NEAR(check.volume, 124.0 * 8.0, 1e-9);
}

TEST(VoxelSurface, TwoDimensionalLayoutIsOneVoxelThickSlab) {
  const VoxelLayout beam = test::random_layout(GridSize{40, 10, 1}, 7, {2, 0.0});
  expect_valid_bodies(beam, 2, true);
  SurfaceOptions metres;
  metres.unit_m = 1.0;
  const SurfaceCheck check = check_surface(envelope_surface(beam, metres));
  EXPECT_NEAR(check.volume, 400e-9, 1e-18);
}

TEST(VoxelSurface, MergingNeverIncreasesTheTriangleCount) {
  const VoxelLayout layout = test::random_layout(GridSize{12, 9, 6}, 11, {3, 0.2});
  SurfaceOptions squares;
  squares.merge_coplanar_faces = false;
  for (MaterialIndex m = 1; m <= 3; ++m) {
    EXPECT_LE(material_surface(layout, m, {}).triangle_count(), material_surface(layout, m, squares).triangle_count());
  }
  expect_valid_bodies(layout, 3, true);
}

TEST(Exports, MaterialBodiesTouchAlongTheirInterface) {
  // Soft left half, stiff right half: both bodies have a face on the plane x = 2 mm.
  VoxelLayout layout(GridSize{4, 2, 2}, 1e-3, MaterialIndex{1});
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 2; x < 4; ++x) layout.set(x, y, z, 2);
  const auto bodies = material_bodies(layout, MaterialLibrary::builtin("paper-two"));
  ASSERT_EQ(bodies.size(), 2u);
  EXPECT_EQ(bodies[0].name, "soft");
  EXPECT_EQ(bodies[1].name, "stiff");
  for (const MaterialBody& body : bodies) {
    double interface_area = 0.0;
    for (const auto& t : body.surface.triangles) {
      const auto& a = body.surface.vertices[static_cast<std::size_t>(t[0])];
      const auto& b = body.surface.vertices[static_cast<std::size_t>(t[1])];
      const auto& c = body.surface.vertices[static_cast<std::size_t>(t[2])];
      if (a[0] == 2.0 && b[0] == 2.0 && c[0] == 2.0) {
        interface_area += 0.5 * std::abs((b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]));
      }
    }
    EXPECT_NEAR(interface_area, 4.0, 1e-12) << body.name;
  }
}

TEST(Exports, ThreeMfReadsBackWithObjectsMaterialsAndVolumes) {
  const VoxelLayout layout = test::random_layout(GridSize{6, 5, 4}, 5, {2, 0.25});
  const MaterialLibrary library = MaterialLibrary::builtin("polyjet");
  const auto bodies = material_bodies(layout, library);
  const fs::path path = scratch("layout.3mf");
  write_3mf(bodies, path);
  const auto read = read_3mf(path);
  ASSERT_EQ(read.size(), bodies.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].name, bodies[i].name);
    EXPECT_EQ(read[i].base_material, bodies[i].name);
    EXPECT_EQ(read[i].color, bodies[i].color);
    EXPECT_DOUBLE_EQ(read[i].surface.unit_m, 1e-3);
    EXPECT_EQ(read[i].surface.triangle_count(), bodies[i].surface.triangle_count());
    const SurfaceCheck check = check_surface(read[i].surface);
    EXPECT_TRUE(check.ok()) << read[i].name << ": " << (check.problems.empty() ? "" : check.problems.front());
    EXPECT_NEAR(check.volume, static_cast<double>(count_of(layout, static_cast<MaterialIndex>(i + 1))), 1e-4);
  }
}

TEST(Exports, GradedLayoutsBecomeOneBodyPerMixtureAndReadBackFromThreeMf) {
  // TangoBlackPlus graded towards VeroWhitePlus with random fractions: rounded to tenths, one
  // body per (material, tenth); every voxel in exactly one body; read back through lib3mf.
  const MaterialLibrary library = MaterialLibrary::builtin("polyjet");
  VoxelLayout layout = test::random_layout(GridSize{6, 5, 3}, 9, {1, 0.2});
  layout.set(0, 0, 0, 2);  // an Agilus30 voxel, graded too
  Grading grading{3, std::vector<double>(layout.size().count(), 0.0)};
  std::mt19937 rng(4);
  for (std::size_t v = 0; v < grading.fractions.size(); ++v) {
    if (layout.materials()[v] != kEmptyVoxel) grading.fractions[v] = static_cast<double>(rng() % 1001) / 1000.0;
  }
  const auto bodies = graded_bodies(layout, library, grading, 10);
  std::map<std::string, std::size_t> expected;  // body name -> voxels, computed independently
  for (std::size_t v = 0; v < grading.fractions.size(); ++v) {
    const MaterialIndex m = layout.materials()[v];
    if (m == kEmptyVoxel) continue;
    const int tenth = static_cast<int>(std::lround(grading.fractions[v] * 10));
    const std::string own = library.at(m).name;
    const std::string name = tenth == 0 ? own : tenth == 10 ? std::string("VeroWhitePlus")
                                              : own + " " + std::to_string(100 - 10 * tenth) + "% + VeroWhitePlus " +
                                                    std::to_string(10 * tenth) + "%";
    ++expected[name];
  }
  ASSERT_EQ(bodies.size(), expected.size());
  std::size_t total = 0;
  for (const auto& b : bodies) {
    ASSERT_TRUE(expected.count(b.name)) << b.name;
    EXPECT_EQ(b.voxels, expected[b.name]) << b.name;
    total += b.voxels;
  }
  EXPECT_EQ(total, layout.occupied_count());
  const auto mixed = std::find_if(bodies.begin(), bodies.end(),
                                  [](const auto& b) { return b.name == "TangoBlackPlus 70% + VeroWhitePlus 30%"; });
  ASSERT_NE(mixed, bodies.end());
  // #202020 towards #f4f4f4 by 30 %: 0.7 * 32 + 0.3 * 244 = 95.6 -> 96.
  EXPECT_EQ(mixed->color, (Rgb{96, 96, 96}));
  const fs::path path = scratch("graded.3mf");
  write_3mf(bodies, path);
  const auto read = read_3mf(path);
  ASSERT_EQ(read.size(), bodies.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].base_material, bodies[i].name);
    const SurfaceCheck check = check_surface(read[i].surface);
    EXPECT_TRUE(check.ok()) << read[i].name;
    EXPECT_NEAR(check.volume, static_cast<double>(bodies[i].voxels), 1e-4) << read[i].name;
  }
  EXPECT_THROW(graded_bodies(layout, library, grading, 0), InputError);
}

TEST(Exports, StlReadsBackAsTheSameSolid) {
  VoxelLayout layout(GridSize{5, 4, 3}, 1e-3, MaterialIndex{1});
  layout.set(0, 0, 0, kEmptyVoxel);
  layout.set(4, 3, 2, kEmptyVoxel);
  const TriangleSurface surface = material_surface(layout, 1, {});
  for (bool binary : {true, false}) {
    const fs::path path = scratch(binary ? "block_binary.stl" : "block_ascii.stl");
    write_stl(surface, path, binary);
    const TriangleSurface read = read_surface_file(path, 1e-3);
    EXPECT_EQ(read.triangle_count(), surface.triangle_count());
    const SurfaceCheck check = check_surface(read);
    EXPECT_TRUE(check.ok());
    EXPECT_NEAR(check.volume, 58.0, 1e-9);
  }
}

// A UV sphere of radius r, closed and outward oriented, written as OFF.
void write_sphere_off(const fs::path& path, double r, int stacks, int slices) {
  std::ofstream out(path);
  const int vertices = 2 + (stacks - 1) * slices;
  const int faces = 2 * slices * (stacks - 1);
  out << "OFF\n" << vertices << ' ' << faces << " 0\n";
  out.precision(17);
  out << 0 << ' ' << 0 << ' ' << r << '\n';
  for (int i = 1; i < stacks; ++i) {
    const double phi = std::numbers::pi * i / stacks;
    for (int j = 0; j < slices; ++j) {
      const double theta = 2 * std::numbers::pi * j / slices;
      out << r * std::sin(phi) * std::cos(theta) << ' ' << r * std::sin(phi) * std::sin(theta) << ' '
          << r * std::cos(phi) << '\n';
    }
  }
  out << 0 << ' ' << 0 << ' ' << -r << '\n';
  const auto ring = [slices](int i, int j) { return 1 + (i - 1) * slices + (j % slices); };
  for (int j = 0; j < slices; ++j) out << "3 0 " << ring(1, j) << ' ' << ring(1, j + 1) << '\n';
  for (int i = 1; i < stacks - 1; ++i)
    for (int j = 0; j < slices; ++j) {
      out << "3 " << ring(i, j) << ' ' << ring(i + 1, j) << ' ' << ring(i + 1, j + 1) << '\n';
      out << "3 " << ring(i, j) << ' ' << ring(i + 1, j + 1) << ' ' << ring(i, j + 1) << '\n';
    }
  for (int j = 0; j < slices; ++j) {
    out << "3 " << vertices - 1 << ' ' << ring(stacks - 1, j + 1) << ' ' << ring(stacks - 1, j) << '\n';
  }
}

TEST(Voxelize, SphereAtResolutionFortyHasTheBallsVolume) {
  const fs::path path = scratch("sphere.off");
  const double r = 10.0;  // mm
  write_sphere_off(path, r, 90, 180);
  VoxelizeOptions options;
  options.resolution = 40;
  const VoxelizeResult result = voxelize_file(path, 1e-3, options);
  EXPECT_EQ(result.layout.size(), (GridSize{40, 40, 40}));
  EXPECT_NEAR(result.layout.voxel_size_m(), 0.5e-3, 1e-9);
  const double volume_mm3 = static_cast<double>(result.inside_voxels) * 0.125;
  const double ball = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(volume_mm3 / ball, 1.0, 0.02);
  EXPECT_EQ(result.face_connected_pieces, 1);
  // Symmetric about the centre: the grid straddles it evenly.
  const VoxelLayout& l = result.layout;
  for (int z = 0; z < 40; ++z)
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 40; ++x) ASSERT_EQ(l.at(x, y, z), l.at(39 - x, y, z));
}

TEST(Voxelize, VoxelSizeOverridesResolution) {
  const fs::path path = scratch("cube.stl");
  write_stl(material_surface(VoxelLayout(GridSize{4, 2, 2}, 5e-3, MaterialIndex{1}), 1, {}), path);
  VoxelizeOptions options;
  options.voxel_size_m = 2.5e-3;
  const VoxelizeResult result = voxelize_file(path, 1e-3, options);
  EXPECT_EQ(result.layout.size(), (GridSize{8, 4, 4}));
  EXPECT_EQ(result.inside_voxels, 128u);
}

std::string refusal(const TriangleSurface& surface) {
  try {
    voxelize(surface, {}, "part.stl");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Voxelize, RefusesMeshesThatBoundNoSolid) {
  TriangleSurface cube = material_surface(VoxelLayout(GridSize{1, 1, 1}, 1e-3, MaterialIndex{1}), 1, {});
  TriangleSurface open = cube;
  open.triangles.pop_back();
  EXPECT_NE(refusal(open).find("open"), std::string::npos) << refusal(open);
  EXPECT_NE(refusal(open).find("part.stl"), std::string::npos);

  // Two cubes glued along an edge into one vertex set: four triangles on one edge.
  VoxelLayout pair(GridSize{2, 2, 1}, 1e-3);
  pair.set(0, 0, 0, 1);
  pair.set(1, 1, 0, 1);
  TriangleSurface glued = material_surface(pair, 1, {});
  std::vector<int> canonical(glued.vertices.size());
  for (std::size_t i = 0; i < glued.vertices.size(); ++i) {
    canonical[i] = static_cast<int>(i);
    for (std::size_t j = 0; j < i; ++j) {
      if (glued.vertices[j] == glued.vertices[i]) {
        canonical[i] = canonical[j];
        break;
      }
    }
  }
  for (auto& t : glued.triangles)
    for (int& v : t) v = canonical[static_cast<std::size_t>(v)];
  EXPECT_NE(refusal(glued).find("manifold"), std::string::npos) << refusal(glued);

  // Two overlapping cubes: closed and manifold, but crossing.
  TriangleSurface overlap = cube;
  for (const auto& v : cube.vertices) overlap.vertices.push_back({v[0] + 0.5, v[1] + 0.5, v[2] + 0.5});
  for (const auto& t : cube.triangles) overlap.triangles.push_back({t[0] + 8, t[1] + 8, t[2] + 8});
  EXPECT_NE(refusal(overlap).find("intersect"), std::string::npos) << refusal(overlap);

  TriangleSurface inverted = cube;
  for (auto& t : inverted.triangles) std::swap(t[1], t[2]);
  EXPECT_NE(refusal(inverted).find("inward"), std::string::npos) << refusal(inverted);
}

TEST(MeshIo, UnknownFormatAndMissingFileNameTheFile) {
  try {
    read_surface_file("part.step", 1e-3);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(".stl, .off, .obj"), std::string::npos);
  }
  EXPECT_THROW(read_surface_file(scratch("missing.stl"), 1e-3), InputError);
}


// ---- ParaView files, read back by VTK itself -------------------------------------------------

nlohmann::json read_with_vtk(const fs::path& vtu) {
  const std::string command =
      std::string("/usr/bin/python3 ") + EVOVOX_SOURCE_DIR + "/tests/read_vtu.py " + vtu.string() + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  std::string text;
  char buffer[4096];
  while (pipe && std::fgets(buffer, sizeof buffer, pipe)) text += buffer;
  if (pipe) pclose(pipe);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error&) {
    ADD_FAILURE() << "VTK reader output: " << text;
    return {};
  }
}

void expect_vtu_round_trip(const VoxelLayout& layout, int expected_cell_type) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  fem::ModalOptions options;
  options.mode_count = 4;
  fem::ModalModel model(layout, library, {}, {}, options);
  const fem::ModalResult modes = model.solve(layout);
  ASSERT_TRUE(modes.ok());
  const fs::path path = scratch(layout.is_2d() ? "modes2d.vtu" : "modes3d.vtu");
  write_modes_vtu(model.mesh(), layout.materials(), library, modes, model.clamped_node_flags(), path);
  const nlohmann::json vtk = read_with_vtk(path);
  ASSERT_TRUE(vtk.is_object());
  const fem::Mesh& mesh = model.mesh();
  EXPECT_EQ(vtk["points"], mesh.node_count());
  EXPECT_EQ(vtk["cells"], mesh.element_count());
  EXPECT_EQ(vtk["cell_types"], nlohmann::json::array({expected_cell_type}));
  for (int a = 0; a < mesh.nodes_per_element(); ++a) EXPECT_EQ(vtk["connectivity_first_cell"][a], mesh.element_nodes(0)[a]);
  for (std::size_t n = 0; n < mesh.node_count(); ++n)
    for (std::size_t k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(vtk["coordinates"][n][k].get<double>(), mesh.node_positions_m[n][k]);
  for (std::size_t e = 0; e < mesh.element_count(); ++e) {
    EXPECT_EQ(vtk["material"][e], static_cast<int>(layout.materials()[mesh.element_voxel[e]]));
  }
  std::size_t clamped = 0;
  for (char c : model.clamped_node_flags()) clamped += c ? 1 : 0;
  EXPECT_EQ(vtk["clamped"], clamped);
  ASSERT_EQ(vtk["frequencies_hz"].size(), 4u);
  for (std::size_t m = 0; m < 4; ++m) EXPECT_DOUBLE_EQ(vtk["frequencies_hz"][m].get<double>(), modes.frequencies_hz[m]);
  EXPECT_EQ(vtk["point_arrays"], nlohmann::json::array({"mode_01", "mode_02", "mode_03", "mode_04", "clamped"}));
  EXPECT_EQ(vtk["material_names"], nlohmann::json::array({"soft", "stiff"}));
  EXPECT_DOUBLE_EQ(vtk["voxel_size_m"].get<double>(), layout.voxel_size_m());
  EXPECT_EQ(vtk["mode_01_components"], 3);
  const std::size_t dim = static_cast<std::size_t>(mesh.dimension);
  for (std::size_t n = 0; n < mesh.node_count(); ++n)
    for (std::size_t k = 0; k < 3; ++k) {
      const double ours = k < dim ? modes.mode_shapes(static_cast<Eigen::Index>(n * dim + k), 0) : 0.0;
      EXPECT_DOUBLE_EQ(vtk["mode_01"][n][k].get<double>(), ours);
    }
}

TEST(Vtu, TwoDimensionalModesReadBackThroughVtk) {
  expect_vtu_round_trip(test::random_layout(GridSize{8, 3, 1}, 3, {2, 0.0}), 23);  // VTK_QUADRATIC_QUAD
}

TEST(Vtu, ThreeDimensionalModesReadBackThroughVtk) {
  expect_vtu_round_trip(test::random_layout(GridSize{4, 2, 2}, 4, {2, 0.0}), 25);  // VTK_QUADRATIC_HEXAHEDRON
}

// ---- Pictures -------------------------------------------------------------------------------

// Width and height from a PNG's IHDR chunk (bytes 16-23, big-endian), after checking the signature.
std::array<int, 2> png_size(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<unsigned char, 24> head{};
  in.read(reinterpret_cast<char*>(head.data()), head.size());
  static constexpr std::array<unsigned char, 8> kSignature{137, 80, 78, 71, 13, 10, 26, 10};
  if (!in || !std::equal(kSignature.begin(), kSignature.end(), head.begin())) return {0, 0};
  const auto be32 = [&](int at) {
    return (head[at] << 24) | (head[at + 1] << 16) | (head[at + 2] << 8) | head[at + 3];
  };
  return {be32(16), be32(20)};
}

TEST(Pictures, LayoutsAndModeShapesArePngFiles) {
  const MaterialLibrary library = MaterialLibrary::builtin("paper-two");
  const VoxelLayout beam = test::random_layout(GridSize{40, 10, 1}, 9, {2, 0.0});
  write_layout_png(beam, library, scratch("beam.png"));
  EXPECT_EQ(png_size(scratch("beam.png")), (std::array<int, 2>{480, 120}));
  const VoxelLayout cube = test::random_layout(GridSize{5, 4, 3}, 9, {2, 0.2});
  write_layout_png(cube, library, scratch("cube.png"));
  EXPECT_GT(png_size(scratch("cube.png"))[0], 60);

  for (const VoxelLayout* layout : {&beam, &cube}) {
    fem::ModalOptions options;
    options.mode_count = 3;
    VoxelLayout filled = *layout;
    for (auto& m : filled.materials()) m = m == kEmptyVoxel ? MaterialIndex{1} : m;
    fem::ModalModel model(filled, library, {}, {}, options);
    const fem::ModalResult modes = model.solve(filled);
    ASSERT_TRUE(modes.ok());
    const fs::path dir = scratch(layout->is_2d() ? "modes2d" : "modes3d");
    fs::create_directories(dir);
    const auto written = write_mode_shape_pngs(model.mesh(), filled.materials(), library, modes, dir);
    ASSERT_EQ(written.size(), 3u);
    for (const fs::path& p : written) {
      EXPECT_GT(png_size(p)[0], 0) << p;
      EXPECT_NE(p.filename().string().find("Hz.png"), std::string::npos);
    }
    EXPECT_THROW(write_mode_shape_png(model.mesh(), filled.materials(), library, modes, 3, dir / "x.png"), InputError);
  }
}

}  // namespace
}  // namespace evovox::geometry
