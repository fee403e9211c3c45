#include "evovox/materials/atomic_file.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include <unistd.h>

#include "evovox/materials/input_error.h"

namespace evovox {

void write_file_atomically(const std::filesystem::path& path, const std::string& content) {
  std::filesystem::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path.string() + ": cannot open for writing: " + std::strerror(errno));
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw InputError(path.string() + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw InputError(path.string() + ": cannot replace file: " + ec.message());
  }
}

void prepare_output_file(const std::filesystem::path& path, const std::string& what) {
  namespace fs = std::filesystem;
  const std::string named = what + " " + path.string() + ": ";
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(named + "is a directory; give a file name");
  const fs::path dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  fs::create_directories(dir, ec);
  if (ec) throw InputError(named + "cannot create the directory " + dir.string() + ": " + ec.message());
  if (!fs::is_directory(dir, ec)) throw InputError(named + dir.string() + " is not a directory");
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    throw InputError(named + "cannot write in " + dir.string() + ": " + std::strerror(errno));
  }
}

void create_output_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir.string() + ": cannot create the output directory: " + ec.message());
}

void check_input_file(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (ec && status.type() != std::filesystem::file_type::not_found) {
    throw InputError(path.string() + ": cannot open for reading: " + ec.message());
  }
  if (status.type() == std::filesystem::file_type::not_found) throw InputError(path.string() + ": no such file");
  if (status.type() != std::filesystem::file_type::regular) {
    throw InputError(path.string() + ": not a regular file (a directory, device, FIFO or socket); give a file");
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(path.string() + ": cannot open for reading: " + ec.message());
  if (size > max_bytes) {
    throw InputError(path.string() + ": " + std::to_string(size) + " bytes, more than the " + std::to_string(max_bytes) +
                     " an input file may have");
  }
}

std::string read_text_file(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  check_input_file(path, max_bytes);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open for reading");
  // Read with the limit too: the file may grow between the check and the read.
  std::string text;
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes) throw InputError(path.string() + ": grew beyond " + std::to_string(max_bytes) + " bytes while being read");
  }
  if (in.bad()) throw InputError(path.string() + ": read failed");
  return text;
}

}  // namespace evovox
