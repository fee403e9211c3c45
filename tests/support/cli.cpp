#include "support/cli.h"

#include <array>
#include <cstdio>

#include <sys/wait.h>

namespace evovox::test {

CliRun run_cli(const std::string& arguments) {
  const std::string command = std::string(EVOVOX_CLI_PATH) + " " + arguments + " 2>&1";
  CliRun result;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe)) result.output += buffer.data();
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace evovox::test
