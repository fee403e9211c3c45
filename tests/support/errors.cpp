#include "support/errors.h"

#include "evovox/materials/input_error.h"

namespace evovox::test {

std::string input_error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

}  // namespace evovox::test
