#pragma once
// Checks of a number option that say what is allowed. CLI11's PositiveNumber and
// NonNegativeNumber name their range as 0 .. DBL_MAX written out in 300 digits, and refuse 0 as
// "not in range 0.000000 to ...".

#include <cmath>
#include <string>

#include <CLI/CLI.hpp>

namespace evovox::cli {

// A finite number > 0 (`strict`) or >= 0.
inline CLI::Validator sign_check(bool strict) {
  return CLI::Validator(
      [strict](std::string& text) -> std::string {
        double value = 0.0;
        if (!CLI::detail::lexical_cast(text, value)) return "'" + text + "' is not a number";
        const bool ok = std::isfinite(value) && (strict ? value > 0.0 : value >= 0.0);
        if (ok) return std::string();
        return "Value " + text + " is outside the allowed range (" + (strict ? "a finite number > 0" : "a finite number >= 0") + ")";
      },
      strict ? "POSITIVE" : "NONNEGATIVE");
}

inline const CLI::Validator kPositive = sign_check(true);
inline const CLI::Validator kNonNegative = sign_check(false);

}  // namespace evovox::cli
