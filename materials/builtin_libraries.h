#pragma once
// The material libraries of data/materials/, embedded at build time (builtin_libraries.cpp.in).

#include <span>
#include <string_view>

namespace evovox::detail {

struct BuiltinLibraryText {
  std::string_view name;
  std::string_view json;
};

std::span<const BuiltinLibraryText> builtin_library_texts();

}  // namespace evovox::detail
