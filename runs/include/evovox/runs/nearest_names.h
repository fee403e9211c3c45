#pragma once
// Suggestions for a misspelt name (a setting in a --config file, a command-line option): the
// known names nearest to the one typed, so that an error can say "did you mean --cycles?".

#include <string>
#include <vector>

namespace evovox::runs {

// The names of `known` at the least edit distance from `typed` (insertions, deletions,
// substitutions and swaps of neighbours each count one), provided that distance is at most a
// third of the typed length; at most three, in the order of `known`. Empty when none is near.
std::vector<std::string> nearest_names(const std::string& typed, const std::vector<std::string>& known);

// "; did you mean A?" or "; did you mean A or B?" for nearest_names, "" when there is none.
std::string did_you_mean(const std::string& typed, const std::vector<std::string>& known);

}  // namespace evovox::runs
