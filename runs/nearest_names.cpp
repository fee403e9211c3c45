#include "evovox/runs/nearest_names.h"

#include <algorithm>
#include <string_view>

namespace evovox::runs {
namespace {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[a.size()][b.size()];
}

}  // namespace

std::vector<std::string> nearest_names(const std::string& typed, const std::vector<std::string>& known) {
  std::vector<std::size_t> distances;
  std::size_t least = typed.size() / 3;  // farther than this is no longer a misspelling
  for (const std::string& name : known) {
    distances.push_back(edit_distance(typed, name));
    least = std::min(least, distances.back());
  }
  std::vector<std::string> nearest;
  for (std::size_t k = 0; k < known.size() && nearest.size() < 3; ++k) {
    if (distances[k] == least && distances[k] * 3 <= typed.size()) nearest.push_back(known[k]);
  }
  return nearest;
}

std::string did_you_mean(const std::string& typed, const std::vector<std::string>& known) {
  const std::vector<std::string> nearest = nearest_names(typed, known);
  std::string text;
  for (std::size_t k = 0; k < nearest.size(); ++k) text += (k == 0 ? "; did you mean " : " or ") + nearest[k];
  return nearest.empty() ? text : text + "?";
}

}  // namespace evovox::runs
