#pragma once
// Delimited text tables as spreadsheets and measurement tools export them: one row per line,
// '#' starting a comment, blank lines skipped. The reader only splits; what the fields mean (a
// header, numbers, units) is each caller's.

#include <string>
#include <vector>

namespace evovox {

struct TextRow {
  int line = 0;  // 1-based line number in the text, for messages
  std::vector<std::string> fields;
};

enum class FieldSeparators {
  // Commas and white space alike: "100, 200 300" is three fields (lists of numbers).
  kCommasAndWhiteSpace,
  // Commas when the line holds one, each field trimmed, so that a name may hold spaces
  // ("Frequency (Hz)"); white space otherwise (a tool's space-separated export).
  kCommasElseWhiteSpace,
};

// The rows of `text` that hold at least one field, in order.
std::vector<TextRow> split_text_rows(const std::string& text,
                                     FieldSeparators separators = FieldSeparators::kCommasAndWhiteSpace);

// Parses the whole field as a double (strtod: decimal, exponent, inf, nan); false when any
// character is left over or there is none.
bool parse_number_field(const std::string& field, double* value);

}  // namespace evovox
