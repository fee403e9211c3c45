#include "evovox/materials/text_table.h"

#include <algorithm>
#include <cstdlib>
#include <sstream>

namespace evovox {

std::vector<TextRow> split_text_rows(const std::string& text, FieldSeparators separators) {
  std::vector<TextRow> rows;
  std::istringstream lines(text);
  int line_number = 0;
  for (std::string line; std::getline(lines, line);) {
    ++line_number;
    line = line.substr(0, line.find('#'));
    if (!line.empty() && line.back() == '\r') line.pop_back();  // a CRLF file
    TextRow row{line_number, {}};
    if (separators == FieldSeparators::kCommasElseWhiteSpace && line.find(',') != std::string::npos) {
      std::istringstream fields(line);
      for (std::string field; std::getline(fields, field, ',');) {
        const auto first = field.find_first_not_of(" \t\r");
        const auto last = field.find_last_not_of(" \t\r");
        row.fields.push_back(first == std::string::npos ? std::string() : field.substr(first, last - first + 1));
      }
      if (line.back() == ',') row.fields.emplace_back();  // getline drops a trailing empty field
    } else {
      std::replace(line.begin(), line.end(), ',', ' ');
      std::istringstream fields(line);
      for (std::string field; fields >> field;) row.fields.push_back(field);
    }
    const bool blank = std::all_of(row.fields.begin(), row.fields.end(), [](const std::string& f) { return f.empty(); });
    if (!blank) rows.push_back(std::move(row));
  }
  return rows;
}

bool parse_number_field(const std::string& field, double* value) {
  char* end = nullptr;
  *value = std::strtod(field.c_str(), &end);
  return end != field.c_str() && *end == '\0';
}

}  // namespace evovox
