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

// The same, also giving the program's peak resident memory (its own, from wait4), in kB.
CliRun run_cli_measured(const std::string& arguments, long* max_rss_kb);

// Runs `evovox ARGUMENTS` and expects bad usage: exit 2 with `message` in the output.
void expect_refused(const std::string& arguments, const std::string& message);

}  // namespace evovox::test
