#pragma once
// Scratch directories and file helpers shared by the suites.

#include <filesystem>
#include <string>

namespace evovox::test {

// An empty directory under the system's temporary directory, created anew (removing what an
// earlier run left) so that every test starts clean.
std::filesystem::path fresh_directory(const std::string& name);

// The whole file as text; an empty string when it cannot be read.
std::string read_file(const std::filesystem::path& path);

}  // namespace evovox::test
