#pragma once
// What invalid input says: the message of the InputError an action throws.

#include <functional>
#include <string>

namespace evovox::test {

// The InputError's message, or an empty string when the action throws none.
std::string input_error_of(const std::function<void()>& action);

}  // namespace evovox::test
