#pragma once
// 8-bit RGB PNG files written one row at a time through libpng (memory: one row), and read back
// whole (for checks and tests).

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <span>
#include <vector>

namespace evovox::geometry {

class PngRowWriter {
 public:
  // Opens `path` for a width x height image; zlib `compression` 0..9. Throws InputError naming
  // the path when it cannot be written.
  PngRowWriter(const std::filesystem::path& path, int width, int height, int compression);
  ~PngRowWriter();
  PngRowWriter(const PngRowWriter&) = delete;
  PngRowWriter& operator=(const PngRowWriter&) = delete;
  // The next row, top first: 3 bytes (r, g, b) per pixel.
  void write_row(std::span<const std::uint8_t> rgb);
  // Ends the file (after `height` rows); throws InputError naming the path on a write error.
  void finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, top row first, 3 bytes per pixel
};
// Reads an 8-bit RGB (or palette / grey, expanded) PNG. Throws InputError naming the path.
RgbImage read_png_rgb(const std::filesystem::path& path);

}  // namespace evovox::geometry
