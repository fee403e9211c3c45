#pragma once
// Writes a file so that readers see either the old or the complete new content, never a torn
// one: the text goes to a temporary file beside the target, which is then renamed over it.

#include <cstdint>
#include <filesystem>
#include <string>

namespace evovox {

// Throws InputError (naming the path) when the directory is not writable.
void write_file_atomically(const std::filesystem::path& path, const std::string& content);
// Before work whose result goes to `path`: creates its directory if missing (as every output
// option does), then throws InputError naming `what` (the option) and the path unless a file can
// be written there (the directory writable, the path not a directory), so that a long
// computation is not lost to an output path that cannot be written.
void prepare_output_file(const std::filesystem::path& path, const std::string& what);
// Creates `dir` and its parents if missing; throws InputError naming it when it cannot (a
// read-only file system, permissions, a file in the way).
void create_output_directory(const std::filesystem::path& dir);

// The largest input file read whole (layouts, configs, checkpoints): far above any file evovox
// writes, so a device or a runaway file cannot exhaust memory.
inline constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{1} << 30;

// Reads a whole regular file of at most `max_bytes`; throws InputError naming the path when it is
// missing, not a regular file (a directory, FIFO, device, symlink loop), too large or unreadable.
std::string read_text_file(const std::filesystem::path& path, std::uintmax_t max_bytes = kMaxInputFileBytes);
// The checks of read_text_file() without reading: for files handed to another library's reader.
void check_input_file(const std::filesystem::path& path, std::uintmax_t max_bytes = kMaxInputFileBytes);

}  // namespace evovox
