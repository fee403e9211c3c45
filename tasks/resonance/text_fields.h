#pragma once
// What the resonance readers and messages share about text (private to evovox::resonance):
// header names compared without case, the rule that finds a table's frequency column, and
// numbers written for messages.

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <string>
#include <vector>

namespace evovox::resonance::detail {

inline std::string lower_case(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

// The columns of a header that may be the frequency: the one named frequency_hz when there is
// one (evovox's own tables, beside other columns that say Hz: a standard error, a peak's
// position), else every column whose name says Hz or freq. One column is the frequency; none
// or several is each reader's error to name.
inline std::vector<int> frequency_columns(const std::vector<std::string>& names) {
  std::vector<int> columns;
  for (int c = 0; c < static_cast<int>(names.size()); ++c) {
    if (lower_case(names[c]) == "frequency_hz") return {c};
  }
  for (int c = 0; c < static_cast<int>(names.size()); ++c) {
    const std::string name = lower_case(names[c]);
    if (name.find("hz") != std::string::npos || name.find("freq") != std::string::npos) columns.push_back(c);
  }
  return columns;
}

// Six significant digits, for messages.
inline std::string format_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

}  // namespace evovox::resonance::detail
