#include "evovox/geometry/printer_slices.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <regex>
#include <set>
#include <system_error>

#include <nlohmann/json.hpp>

#include "evovox/geometry/png_rows.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"

namespace evovox::geometry {

namespace {

// A blue-noise threshold mask of kMask x kMask, by Ulichney's void-and-cluster method (1993):
// ranks given in turn to the pixel in the tightest cluster (removing) or the largest void
// (inserting) of a binary pattern, "tight" and "large" measured with a Gaussian filter of
// sigma 1.5 pixels on the torus. Thresholds of such a mask are spread evenly at every scale
// and have no preferred direction (an ordered Bayer matrix or a rank-1 lattice shows stripes).
constexpr int kMask = 64;
constexpr int kMaskPixels = kMask * kMask;

std::vector<int> void_and_cluster_ranks() {
  // The filter, by toroidal offset.
  std::vector<double> kernel(kMaskPixels);
  for (int dy = 0; dy < kMask; ++dy)
    for (int dx = 0; dx < kMask; ++dx) {
      const int x = std::min(dx, kMask - dx), y = std::min(dy, kMask - dy);
      kernel[static_cast<std::size_t>(dy * kMask + dx)] = std::exp(-(x * x + y * y) / (2.0 * 1.5 * 1.5));
    }
  std::vector<double> energy(kMaskPixels, 0.0);
  std::vector<char> on(kMaskPixels, 0);
  const auto toggle = [&](int p, bool set) {
    on[static_cast<std::size_t>(p)] = set ? 1 : 0;
    const int px = p % kMask, py = p / kMask;
    const double sign = set ? 1.0 : -1.0;
    for (int y = 0; y < kMask; ++y)
      for (int x = 0; x < kMask; ++x) {
        const int dx = (x - px + kMask) % kMask, dy = (y - py + kMask) % kMask;
        energy[static_cast<std::size_t>(y * kMask + x)] += sign * kernel[static_cast<std::size_t>(dy * kMask + dx)];
      }
  };
  // The extreme pixel among those on (`want_on`) or off; ties to the lowest index (deterministic).
  const auto extreme = [&](bool want_on, bool largest) {
    int best = -1;
    for (int p = 0; p < kMaskPixels; ++p) {
      if ((on[static_cast<std::size_t>(p)] != 0) != want_on) continue;
      if (best < 0 || (largest ? energy[static_cast<std::size_t>(p)] > energy[static_cast<std::size_t>(best)]
                               : energy[static_cast<std::size_t>(p)] < energy[static_cast<std::size_t>(best)])) {
        best = p;
      }
    }
    return best;
  };
  // The initial pattern: a tenth of the pixels from a fixed generator, then relaxed until moving
  // the tightest cluster's pixel to the largest void changes nothing.
  std::mt19937 rng(20261216);
  const int initial = kMaskPixels / 10;
  for (int placed = 0; placed < initial;) {
    const int p = static_cast<int>(rng() % kMaskPixels);
    if (on[static_cast<std::size_t>(p)] == 0) {
      toggle(p, true);
      ++placed;
    }
  }
  for (int moves = 0; moves < kMaskPixels; ++moves) {
    const int cluster = extreme(true, true);
    toggle(cluster, false);
    const int gap = extreme(false, false);
    toggle(gap, true);
    if (gap == cluster) break;
  }
  std::vector<int> rank(kMaskPixels, -1);
  const std::vector<char> start = on;
  const std::vector<double> start_energy = energy;
  // Phase 1: the initial pixels, ranked down from initial - 1 by removing the tightest cluster.
  for (int r = initial - 1; r >= 0; --r) {
    const int cluster = extreme(true, true);
    rank[static_cast<std::size_t>(cluster)] = r;
    toggle(cluster, false);
  }
  // Phases 2 and 3: from the initial pattern, the largest void gets the next rank until full.
  on = start;
  energy = start_energy;
  for (int r = initial; r < kMaskPixels; ++r) {
    const int gap = extreme(false, false);
    rank[static_cast<std::size_t>(gap)] = r;
    toggle(gap, true);
  }
  return rank;
}

const std::vector<int>& mask_ranks() {
  static const std::vector<int> ranks = void_and_cluster_ranks();
  return ranks;
}

// Each layer's offset into the mask: the R2 sequence (Roberts 2018, p the plastic number), so
// that consecutive layers' patterns do not line up.
constexpr double kPlastic = 1.32471795724474602596090885447809734;
int layer_offset_x(long k) {
  const double v = 0.5 + static_cast<double>(k) / kPlastic;
  return static_cast<int>((v - std::floor(v)) * kMask);
}
int layer_offset_y(long k) {
  const double v = 0.5 + static_cast<double>(k) / (kPlastic * kPlastic);
  return static_cast<int>((v - std::floor(v)) * kMask);
}

// The layout voxel of each printer voxel along one axis: the one holding its centre.
std::vector<int> voxel_of_pitch(long count, double pitch_m, double voxel_m, int voxels) {
  std::vector<int> out(static_cast<std::size_t>(count));
  for (long i = 0; i < count; ++i) {
    const double centre = (static_cast<double>(i) + 0.5) * pitch_m;
    out[static_cast<std::size_t>(i)] = std::clamp(static_cast<int>(std::floor(centre / voxel_m)), 0, voxels - 1);
  }
  return out;
}

}  // namespace

std::array<long, 3> PrinterGrid::voxels_for(const VoxelLayout& layout) const {
  const GridSize g = layout.size();
  const double h = layout.voxel_size_m();
  const auto count = [](double length, double pitch) { return std::max(1L, std::lround(length / pitch)); };
  return {count(g.nx * h, pitch_x_m()), count(g.ny * h, pitch_y_m()), count(g.nz * h, layer_m)};
}

bool PrinterGrid::IsValid(std::string* error) const {
  const auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!(dpi_x >= 10.0 && dpi_x <= 20000.0)) return fail("dpi_x = " + std::to_string(dpi_x) + " is outside 10..20000");
  if (!(dpi_y >= 10.0 && dpi_y <= 20000.0)) return fail("dpi_y = " + std::to_string(dpi_y) + " is outside 10..20000");
  if (!(layer_m >= 1e-6 && layer_m <= 1e-3)) {
    return fail("layer = " + std::to_string(layer_m * 1e6) + " um is outside 1..1000 um");
  }
  if (compression < 0 || compression > 9) return fail("compression = " + std::to_string(compression) + " is outside 0..9");
  return true;
}

ResinPalette ResinPalette::defaults(const MaterialLibrary& library) {
  ResinPalette p;
  for (std::size_t m = 1; m <= library.size(); ++m) {
    const Material& material = library.at(static_cast<MaterialIndex>(m));
    p.resins.push_back({material.name, material.name, material.color});
  }
  // White unless a material is white (paper-two's soft one is): then black, then magenta, cyan.
  for (const Rgb candidate : {Rgb{255, 255, 255}, Rgb{0, 0, 0}, Rgb{255, 0, 255}, Rgb{0, 255, 255}}) {
    p.background = candidate;
    if (std::none_of(p.resins.begin(), p.resins.end(), [&](const Resin& r) { return r.color == candidate; })) break;
  }
  return p;
}

ResinPalette ResinPalette::from_json_text(const std::string& text, const std::string& origin,
                                          const MaterialLibrary& library) {
  ResinPalette p = defaults(library);
  const nlohmann::json doc = parse_json_text(text, origin);
  if (!doc.is_object()) throw InputError(origin + ": a palette is an object with 'background' and 'resins'");
  for (const auto& [key, value] : doc.items()) {
    if (key != "background" && key != "resins" && key != "description") {
      throw InputError(origin + ": field '" + key + "' is not part of a palette (background, resins, description)");
    }
  }
  if (doc.contains("background")) {
    if (!doc["background"].is_string()) throw InputError(origin + ": field 'background' must be a string \"#rrggbb\"");
    p.background = parse_rgb(doc["background"].get<std::string>(), origin + ": field 'background'");
  }
  if (doc.contains("resins")) {
    const nlohmann::json& resins = doc["resins"];
    if (!resins.is_object()) throw InputError(origin + ": field 'resins' must be an object keyed by material name");
    for (const auto& [name, value] : resins.items()) {
      const std::string where = origin + ": field 'resins/" + name + "'";
      auto found = std::find_if(p.resins.begin(), p.resins.end(), [&](const Resin& r) { return r.material == name; });
      if (found == p.resins.end()) {
        std::string known;
        for (const Resin& r : p.resins) known += (known.empty() ? "" : ", ") + r.material;
        throw InputError(where + ": '" + name + "' is not a material of the library '" + library.name() + "' (" + known + ")");
      }
      if (!value.is_object()) throw InputError(where + " must be an object with 'resin' and/or 'color'");
      for (const auto& [k, v] : value.items()) {
        if (k == "resin") {
          if (!v.is_string() || v.get<std::string>().empty()) throw InputError(where + "/resin' must be a non-empty string");
          found->resin = v.get<std::string>();
        } else if (k == "color") {
          if (!v.is_string()) throw InputError(where + "/color' must be a string \"#rrggbb\"");
          found->color = parse_rgb(v.get<std::string>(), where + "/color'");
        } else {
          throw InputError(where + "/" + k + "' is not part of a resin (resin, color)");
        }
      }
    }
  }
  std::string error;
  if (!p.IsValid(&error)) throw InputError(origin + ": " + error);
  return p;
}

bool ResinPalette::IsValid(std::string* error) const {
  for (std::size_t a = 0; a < resins.size(); ++a) {
    if (resins[a].color == background) {
      if (error) *error = "material '" + resins[a].material + "' has the background colour " + format_rgb(background);
      return false;
    }
    for (std::size_t b = a + 1; b < resins.size(); ++b) {
      if (resins[a].color == resins[b].color) {
        if (error) {
          *error = "materials '" + resins[a].material + "' and '" + resins[b].material + "' share the colour " +
                   format_rgb(resins[a].color) + " (the printer could not tell them apart)";
        }
        return false;
      }
    }
  }
  return true;
}

double dither_threshold(long i, long j, long k) {
  const long x = (i + layer_offset_x(k)) % kMask, y = (j + layer_offset_y(k)) % kMask;
  return (mask_ranks()[static_cast<std::size_t>(y * kMask + x)] + 0.5) / kMaskPixels;
}

std::string slice_file_name(long number, long count) {
  const int digits = std::max(5, static_cast<int>(std::to_string(count).size()));
  std::string n = std::to_string(number);
  return "slice_" + std::string(static_cast<std::size_t>(std::max(0, digits - static_cast<int>(n.size()))), '0') + n + ".png";
}

std::string tray_problem(const VoxelLayout& layout, const PrinterGrid& grid, const std::string& printer) {
  const GridSize g = layout.size();
  const double h = layout.voxel_size_m();
  const std::array<double, 3> size_m{g.nx * h, g.ny * h, g.nz * h};
  for (int a = 0; a < 3; ++a) {
    if (size_m[a] > grid.tray_m[a] * (1.0 + 1e-12)) {
      char text[240];
      std::snprintf(text, sizeof text,
                    "the layout is %.1f x %.1f x %.1f mm, larger than the %s printer's tray of %.0f x %.0f x %.0f mm "
                    "(its size and voxel_size_m set it)",
                    size_m[0] * 1e3, size_m[1] * 1e3, size_m[2] * 1e3, printer.c_str(), grid.tray_m[0] * 1e3,
                    grid.tray_m[1] * 1e3, grid.tray_m[2] * 1e3);
      return text;
    }
  }
  return {};
}

SliceSummary write_printer_slices(const VoxelLayout& layout, const MaterialLibrary& library, const Grading* grading,
                                  const ResinPalette& palette, const PrinterGrid& grid,
                                  const std::filesystem::path& directory, const std::string& printer) {
  namespace fs = std::filesystem;
  const auto began = std::chrono::steady_clock::now();
  std::string error;
  if (!grid.IsValid(&error)) throw InputError("printer grid: " + error);
  if (!palette.IsValid(&error)) throw InputError("palette: " + error);
  if (palette.resins.size() != library.size()) throw std::logic_error("palette and library differ in size");
  if (layout.max_material_index() > library.size()) {
    throw InputError("layout material index " + std::to_string(layout.max_material_index()) + " is outside the library");
  }
  if (grading != nullptr && grading->fractions.size() != layout.size().count()) {
    throw std::logic_error("grading of another grid");
  }
  const GridSize g = layout.size();
  const double h = layout.voxel_size_m();
  if (const std::string problem = tray_problem(layout, grid, printer); !problem.empty()) throw InputError(problem);
  SliceSummary summary;
  summary.printer_voxels = grid.voxels_for(layout);
  const long nx = summary.printer_voxels[0], ny = summary.printer_voxels[1], nz = summary.printer_voxels[2];
  summary.printed_size_m = {nx * grid.pitch_x_m(), ny * grid.pitch_y_m(), nz * grid.layer_m};
  summary.voxels_per_material.assign(library.size(), 0);
  if (grading != nullptr) summary.graded_voxels = grading->mixed_count(layout);

  const std::vector<int> vx = voxel_of_pitch(nx, grid.pitch_x_m(), h, g.nx);
  const std::vector<int> vy = voxel_of_pitch(ny, grid.pitch_y_m(), h, g.ny);
  const std::vector<int> vz = voxel_of_pitch(nz, grid.layer_m, h, g.nz);
  std::error_code made;
  fs::create_directories(directory, made);
  if (made || !fs::is_directory(directory)) throw InputError(directory.string() + ": cannot create the slice directory");

  std::vector<std::uint8_t> row(static_cast<std::size_t>(nx) * 3);
  // Each row's thresholds, one mask row repeated (the mask itself is 32 kB).
  std::vector<double> row_threshold(static_cast<std::size_t>(nx));
  summary.buffer_bytes = row.size() + row_threshold.size() * sizeof(double) + kMaskPixels * sizeof(int) +
                         (vx.size() + vy.size() + vz.size()) * sizeof(int);
  for (long k = 0; k < nz; ++k) {
    const fs::path path = directory / slice_file_name(k + 1, nz);
    PngRowWriter png(path, static_cast<int>(nx), static_cast<int>(ny), grid.compression);
    const int z = vz[static_cast<std::size_t>(k)];
    for (long r = 0; r < ny; ++r) {
      const long j = ny - 1 - r;  // image rows top first: the largest y at the top, as the part looks
      const int y = vy[static_cast<std::size_t>(j)];
      if (grading != nullptr) {
        for (long i = 0; i < nx; ++i) row_threshold[static_cast<std::size_t>(i)] = dither_threshold(i, j, k);
      }
      for (long i = 0; i < nx; ++i) {
        const std::size_t v = layout.linear_index(vx[static_cast<std::size_t>(i)], y, z);
        MaterialIndex m = layout.materials()[v];
        if (m != kEmptyVoxel && grading != nullptr) {
          const double f = grading->fractions[v];
          if (f > 0.0 && row_threshold[static_cast<std::size_t>(i)] < f) m = grading->to;
        }
        const Rgb c = m == kEmptyVoxel ? palette.background : palette.resins[m - 1].color;
        if (m == kEmptyVoxel) {
          ++summary.empty_voxels;
        } else {
          ++summary.voxels_per_material[m - 1];
        }
        std::uint8_t* px = &row[static_cast<std::size_t>(i) * 3];
        px[0] = c.r;
        px[1] = c.g;
        px[2] = c.b;
      }
      png.write_row(row);
    }
    png.finish();
    summary.bytes_written += static_cast<std::size_t>(fs::file_size(path));
    summary.files.push_back(path);
  }
  // Slices of an earlier, taller export in the same directory would be printed with this one.
  const std::regex slice_name(R"(slice_([0-9]+)\.png)");
  for (const fs::directory_entry& entry : fs::directory_iterator(directory)) {
    std::smatch match;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, match, slice_name) && std::stol(match[1].str()) > nz) fs::remove(entry.path());
  }

  nlohmann::json resins = nlohmann::json::array();
  nlohmann::json counts = nlohmann::json::object();
  nlohmann::json volumes = nlohmann::json::object();
  const double printer_voxel_m3 = grid.pitch_x_m() * grid.pitch_y_m() * grid.layer_m;
  for (std::size_t m = 0; m < library.size(); ++m) {
    const ResinPalette::Resin& r = palette.resins[m];
    resins.push_back({{"index", m + 1}, {"material", r.material}, {"resin", r.resin}, {"color", format_rgb(r.color)}});
    counts[r.material] = summary.voxels_per_material[m];
    volumes[r.material] = static_cast<double>(summary.voxels_per_material[m]) * printer_voxel_m3;
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  const nlohmann::json manifest{
      {"format", "evovox-printer-slices"},
      {"version", 1},
      {"printer", printer},
      {"slices", nz},
      {"first_slice", slice_file_name(1, nz)},
      {"last_slice", slice_file_name(nz, nz)},
      {"order", "slice 1 is the bottom layer (z = 0); in each image column 0 is x = 0 and row 0 the largest y"},
      {"pixels", {nx, ny}},
      {"dpi", {grid.dpi_x, grid.dpi_y}},
      {"pitch_m", {grid.pitch_x_m(), grid.pitch_y_m()}},
      {"layer_height_m", grid.layer_m},
      {"printed_size_m", summary.printed_size_m},
      {"layout_size_m", {g.nx * h, g.ny * h, g.nz * h}},
      {"layout_grid", {g.nx, g.ny, g.nz}},
      {"voxel_size_m", h},
      {"background", format_rgb(palette.background)},
      {"palette", resins},
      {"printer_voxels", counts},
      {"empty_printer_voxels", summary.empty_voxels},
      {"volume_m3", volumes},
      {"graded_voxels", summary.graded_voxels},
      {"dither", summary.graded_voxels > 0 ? "blue noise: a printer voxel takes the second material where its threshold "
                                             "is below the voxel's fraction; thresholds from a 64 x 64 void-and-cluster "
                                             "mask (Ulichney 1993), shifted per layer by the R2 sequence"
                                           : "none (no graded voxels)"},
      {"png", "8-bit RGB, zlib level " + std::to_string(grid.compression)},
      {"bytes", summary.bytes_written},
      {"seconds", summary.seconds}};
  // Written last: a directory without a manifest is an export that did not finish.
  write_file_atomically(directory / "manifest.json", manifest.dump(2) + "\n");
  return summary;
}

}  // namespace evovox::geometry
