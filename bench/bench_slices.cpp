// The printer-slice export's hot path: resampling a layout onto a PolyJet printer's grid (600 x
// 600 dpi, 27 um layers), dithering graded voxels, and writing each layer as a PNG through
// libpng, for a 20 x 20 x 2 mm part (472 x 472 x 74 printer voxels) at zlib levels 1, 3 and 6,
// discrete and graded. The counter is printer voxels per second. The whole 50 mm cube of the
// issue (2.6e9 printer voxels) and its peak memory: docs/performance.md.
//
// Run: build/bench/bench_slices

#include <benchmark/benchmark.h>

#include <filesystem>

#include "evovox/geometry/printer_slices.h"
#include "evovox/materials/grading.h"
#include "evovox/materials/material_library.h"

namespace {

using namespace evovox;

VoxelLayout checker(int n, int nz) {
  VoxelLayout layout(GridSize{n, n, nz}, 1e-3, MaterialIndex{1});
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) layout.set(x, y, z, ((x / 4 + y / 4 + z) % 2 == 0) ? 1 : 3);
  return layout;
}

void BM_PolyjetSlices(benchmark::State& state) {
  const int compression = static_cast<int>(state.range(0));
  const bool graded = state.range(1) != 0;
  const MaterialLibrary library = MaterialLibrary::builtin("polyjet");
  const VoxelLayout layout = checker(20, 2);
  Grading grading{3, std::vector<double>(layout.size().count())};
  for (std::size_t v = 0; v < grading.fractions.size(); ++v) grading.fractions[v] = static_cast<double>(v % 10) / 10.0;
  geometry::PrinterGrid grid;
  grid.compression = compression;
  const geometry::ResinPalette palette = geometry::ResinPalette::defaults(library);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "evovox_bench_slices";
  std::size_t bytes = 0;
  long long voxels = 0;
  for (auto _ : state) {
    const geometry::SliceSummary s =
        geometry::write_printer_slices(layout, library, graded ? &grading : nullptr, palette, grid, dir);
    bytes = s.bytes_written;
    voxels = static_cast<long long>(s.printer_voxels[0]) * s.printer_voxels[1] * s.printer_voxels[2];
  }
  state.counters["printer_voxels_per_s"] =
      benchmark::Counter(static_cast<double>(voxels) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["MB_written"] = static_cast<double>(bytes) / 1e6;
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_PolyjetSlices)
    ->ArgsProduct({{1, 3, 6}, {0, 1}})
    ->ArgNames({"zlib", "graded"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
