#pragma once
// The settings of CPPN-NEAT's selection that tuning and robot runs share.

#include <string>

#include "evovox/engines/neat.h"

namespace evovox::runs {

// survival_fraction (engines::NeatOptions) in (0, 1], and other than 1 only where CPPN-NEAT
// ranks parents: encoding = cppn, selection fitness or pareto (random parents have no rank).
// On failure `error` names the setting and why.
bool survival_fraction_is_valid(double fraction, engines::Encoding encoding, engines::SelectionMode selection,
                                std::string* error);

}  // namespace evovox::runs
