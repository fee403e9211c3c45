#pragma once
// The error type for invalid user input (files, fields, command-line values).
//
// evovox reports errors in three tiers: invalid input throws InputError with a message naming
// the file, the field and the allowed range; numerical failure is a status in a result struct;
// a broken internal invariant is an assertion.

#include <stdexcept>
#include <string>

namespace evovox {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace evovox
