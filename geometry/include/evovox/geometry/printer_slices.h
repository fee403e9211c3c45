#pragma once
// Printer-native output for multi-material PolyJet printers (Stratasys J7xx/J8xx class, GrabCAD
// Voxel Print): the layout resampled onto the printer's own voxel grid (dpi in x and y, the
// layer height in z) and written as one PNG per print layer, every pixel one printer voxel
// coloured by its resin, empty space the background colour. Graded voxels (a Grading) are
// dithered into their two resins. Written slice by slice, row by row: memory stays a few rows
// whatever the part's size.
//
// Sampling: printer voxel (i, j, k) takes the layout voxel holding its centre ((i + 1/2) pitch_x,
// (j + 1/2) pitch_y, (k + 1/2) layer). The printer grid has round(size / pitch) voxels along each
// axis, so the printed part is within half a pitch of the layout's size and each layout voxel gets
// floor or ceil of (voxel edge / pitch) printer voxels along each axis.
//
// Dithering (blue noise): printer voxel (i, j, k) of a voxel with fraction f takes the second
// resin when its threshold t(i, j, k) < f. The thresholds come from a 64 x 64 blue-noise mask made
// by Ulichney's void-and-cluster method, tiled over each layer and shifted from layer to layer by
// the R2 low-discrepancy sequence (Roberts 2018). Blue-noise thresholds are spread evenly at every
// scale and in no preferred direction, so the printed fraction of each layout voxel matches f
// closely (docs/exports.md gives the measured error), the mixture has no stripes or seams at voxel
// faces, and every pixel's choice depends on the pixel alone (the export streams).

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "evovox/materials/grading.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::geometry {

struct PrinterGrid {
  // Printer resolution; the defaults are a PolyJet printer's (600 x 600 dpi, 27 um layers).
  double dpi_x = 600.0;
  double dpi_y = 600.0;
  double layer_m = 27e-6;
  // zlib level of the PNG files (0 none .. 9 smallest); 3 is about as small as 6 for these
  // images of large flat regions and writes faster (docs/performance.md).
  int compression = 3;

  // The build tray, x, y and z: a PolyJet J850's (490 x 390 x 200 mm). A layout that does not
  // fit is refused: it could not be printed, and its slices would take hours to write.
  std::array<double, 3> tray_m{0.49, 0.39, 0.20};

  double pitch_x_m() const { return 0.0254 / dpi_x; }
  double pitch_y_m() const { return 0.0254 / dpi_y; }
  // Printer voxels along x, y, z for a layout (at least 1 each).
  std::array<long, 3> voxels_for(const VoxelLayout& layout) const;
  // dpi in [10, 20000], layer in [1 um, 1 mm], compression in [0, 9].
  bool IsValid(std::string* error) const;
};

// Which resin and colour prints each library material, and the colour of empty space. The
// colours are the keys the printer software maps to resins, so they must be distinct.
struct ResinPalette {
  struct Resin {
    std::string material;  // the library material's name
    std::string resin;     // what the printer loads for it
    Rgb color;
  };
  std::vector<Resin> resins;  // one per library material, in library order (index - 1)
  Rgb background{255, 255, 255};

  // Every material printed as itself: resin = material name, colour = its display colour; the
  // background white, or the first of black, magenta, cyan that no material uses.
  static ResinPalette defaults(const MaterialLibrary& library);
  // The defaults with a palette file's changes: {"background": "#rrggbb", "resins": {"<material>":
  // {"resin": "...", "color": "#rrggbb"}}} (every member optional). Throws InputError naming
  // `origin` and the field: an unknown material, a malformed colour.
  static ResinPalette from_json_text(const std::string& text, const std::string& origin, const MaterialLibrary& library);
  // Colours distinct from each other and from the background.
  bool IsValid(std::string* error) const;
};

// What was written: the manifest's contents.
struct SliceSummary {
  std::array<long, 3> printer_voxels{};  // along x, y and z (slices)
  std::array<double, 3> printed_size_m{};
  std::vector<long long> voxels_per_material;  // printer voxels per library material (index - 1)
  long long empty_voxels = 0;
  std::size_t graded_voxels = 0;  // layout voxels with a fraction strictly between 0 and 1
  std::vector<std::filesystem::path> files;
  std::size_t bytes_written = 0;
  std::size_t buffer_bytes = 0;  // the writer's own buffers (rows), for the streaming claim
  double seconds = 0.0;
};

// The dither threshold of printer voxel (i, j, k), in (0, 1).
double dither_threshold(long i, long j, long k);

// The file name of slice `number` (1-based) of `count`: slice_00001.png (more digits beyond 99999).
std::string slice_file_name(long number, long count);

// Why `layout` cannot be printed on `grid`'s tray (empty when it fits).
std::string tray_problem(const VoxelLayout& layout, const PrinterGrid& grid, const std::string& printer);

// Writes every slice into `directory` (created if absent; existing slice files are replaced,
// stale higher-numbered ones removed) and manifest.json beside them. `grading` may be null.
// Throws InputError naming the file on write errors.
SliceSummary write_printer_slices(const VoxelLayout& layout, const MaterialLibrary& library, const Grading* grading,
                                  const ResinPalette& palette, const PrinterGrid& grid,
                                  const std::filesystem::path& directory, const std::string& printer = "polyjet");

}  // namespace evovox::geometry
