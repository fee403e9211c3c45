#include "evovox/geometry/png_rows.h"

#include <csetjmp>
#include <string>

#include <png.h>

#include "evovox/materials/input_error.h"

namespace evovox::geometry {

// libpng reports errors through longjmp; every call that can fail runs under setjmp here and
// turns the failure into an InputError naming the file.
struct PngRowWriter::State {
  std::filesystem::path path;
  std::FILE* file = nullptr;
  png_structp png = nullptr;
  png_infop info = nullptr;
  int width = 0;
  int height = 0;
  int rows = 0;
  bool finished = false;
};

namespace {
[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  throw InputError(path.string() + ": " + what);
}
}  // namespace

PngRowWriter::PngRowWriter(const std::filesystem::path& path, int width, int height, int compression)
    : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.path = path;
  s.width = width;
  s.height = height;
  if (width < 1 || height < 1 || width > (1 << 20) || height > (1 << 20)) fail(path, "image size out of range");
  s.file = std::fopen(path.c_str(), "wb");
  if (s.file == nullptr) fail(path, "cannot be written");
  s.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  s.info = s.png ? png_create_info_struct(s.png) : nullptr;
  if (s.png == nullptr || s.info == nullptr) fail(path, "libpng could not start");
  if (setjmp(png_jmpbuf(s.png))) fail(path, "libpng failed to write the header");
  png_init_io(s.png, s.file);
  png_set_compression_level(s.png, compression);
  // One filter, "up" (each byte minus the one above): slices are mostly rows like the previous
  // one, which it turns into zeros. libpng's default tries all five filters on every row, which
  // took 60 % of an export's time for no smaller files.
  png_set_filter(s.png, PNG_FILTER_TYPE_BASE, PNG_FILTER_UP);
  png_set_IHDR(s.png, s.info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(s.png, s.info);
}

PngRowWriter::~PngRowWriter() {
  State& s = *state_;
  if (s.png != nullptr) png_destroy_write_struct(&s.png, &s.info);
  if (s.file != nullptr) std::fclose(s.file);
}

void PngRowWriter::write_row(std::span<const std::uint8_t> rgb) {
  State& s = *state_;
  if (rgb.size() != static_cast<std::size_t>(s.width) * 3 || s.rows >= s.height || s.finished) {
    throw std::logic_error("PngRowWriter: a row of the wrong size or beyond the image");
  }
  if (setjmp(png_jmpbuf(s.png))) fail(s.path, "libpng failed to write a row (disk full?)");
  png_write_row(s.png, const_cast<png_bytep>(rgb.data()));
  ++s.rows;
}

void PngRowWriter::finish() {
  State& s = *state_;
  if (s.rows != s.height) throw std::logic_error("PngRowWriter: finished before the last row");
  if (setjmp(png_jmpbuf(s.png))) fail(s.path, "libpng failed to end the file");
  png_write_end(s.png, nullptr);
  s.finished = true;
  const bool closed = std::fclose(s.file) == 0;
  s.file = nullptr;
  if (!closed) fail(s.path, "could not be written completely (disk full?)");
}

RgbImage read_png_rgb(const std::filesystem::path& path) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str())) {
    fail(path, std::string("not a readable PNG (") + image.message + ")");
  }
  image.format = PNG_FORMAT_RGB;
  RgbImage out;
  out.width = static_cast<int>(image.width);
  out.height = static_cast<int>(image.height);
  out.rgb.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, out.rgb.data(), 0, nullptr)) {
    png_image_free(&image);
    fail(path, std::string("PNG could not be decoded (") + image.message + ")");
  }
  return out;
}

}  // namespace evovox::geometry
