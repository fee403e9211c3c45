#pragma once
// The evovox program run as a user runs it, for the suites that test the command line.

#include <string>

namespace evovox::test {

struct CliRun {
  int exit_code = -1;    // -1 when the program did not exit normally (a signal)
  std::string output;    // stdout and stderr
};

// Runs `evovox ARGUMENTS` through the shell (so ARGUMENTS may quote and redirect).
CliRun run_cli(const std::string& arguments);

}  // namespace evovox::test
