#pragma once
// Writes a file so that readers see either the old or the complete new content, never a torn
// one: the text goes to a temporary file beside the target, which is then renamed over it.

#include <filesystem>
#include <string>

namespace evovox {

// Throws InputError (naming the path) when the directory is not writable.
void write_file_atomically(const std::filesystem::path& path, const std::string& content);
// Reads a whole file; throws InputError naming the path when it cannot be read.
std::string read_text_file(const std::filesystem::path& path);

}  // namespace evovox
