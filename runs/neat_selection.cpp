#include "evovox/runs/neat_selection.h"

#include <nlohmann/json.hpp>

namespace evovox::runs {

bool survival_fraction_is_valid(double fraction, engines::Encoding encoding, engines::SelectionMode selection,
                                std::string* error) {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  const std::string shown = "survival_fraction = " + nlohmann::json(fraction).dump();
  if (!(fraction > 0.0 && fraction <= 1.0)) {
    return fail(shown + " is outside the allowed range (0, 1] (the best share of each species that may be parents)");
  }
  if (fraction == 1.0) return true;
  if (encoding != engines::Encoding::kCppn) {
    return fail(shown + " applies to CPPN-NEAT's species: encoding must be cppn, not direct");
  }
  if (selection == engines::SelectionMode::kRandom) {
    return fail(shown + ": selection = random draws parents without ranking them, so no share of a species survives "
                        "before the others; use selection = fitness or pareto");
  }
  return true;
}

}  // namespace evovox::runs
