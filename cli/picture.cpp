#include "picture.h"

#include <cstdio>
#include <vector>

#include <png.h>

#include "evovox/materials/input_error.h"

namespace evovox::cli {

void write_layout_png(const VoxelLayout& layout, const MaterialLibrary& library, const std::filesystem::path& path,
                      int pixels_per_voxel) {
  const GridSize g = layout.size();
  const int gap = g.nz > 1 ? 1 : 0;  // one voxel of background between layers
  const int width = (g.nx * g.nz + gap * (g.nz - 1)) * pixels_per_voxel;
  const int height = g.ny * pixels_per_voxel;
  std::vector<png_byte> pixels(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3, 255);
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        const MaterialIndex m = layout.at(x, y, z);
        const Rgb c = m == kEmptyVoxel ? Rgb{220, 220, 220} : library.at(m).color;
        const int x0 = (z * (g.nx + gap) + x) * pixels_per_voxel;
        const int y0 = (g.ny - 1 - y) * pixels_per_voxel;  // image rows run downwards
        for (int dy = 0; dy < pixels_per_voxel; ++dy)
          for (int dx = 0; dx < pixels_per_voxel; ++dx) {
            png_byte* p = &pixels[(static_cast<std::size_t>(y0 + dy) * static_cast<std::size_t>(width) +
                                   static_cast<std::size_t>(x0 + dx)) * 3];
            p[0] = c.r;
            p[1] = c.g;
            p[2] = c.b;
          }
      }
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  FILE* file = std::fopen(tmp.c_str(), "wb");
  if (!file) throw InputError(path.string() + ": cannot open for writing");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
    std::filesystem::remove(tmp);
    throw InputError(path.string() + ": PNG encoding failed");
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int row = 0; row < height; ++row) {
    png_write_row(png, &pixels[static_cast<std::size_t>(row) * static_cast<std::size_t>(width) * 3]);
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  const bool closed = std::fclose(file) == 0;
  if (!closed) throw InputError(path.string() + ": write failed");
  std::filesystem::rename(tmp, path);
}

}  // namespace evovox::cli
