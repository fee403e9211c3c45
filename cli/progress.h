#pragma once
// Progress of a generational run on stderr: a bar redrawn in place on a terminal, plain log
// lines (about twenty per run) otherwise, nothing with --quiet.

#include <algorithm>
#include <cstdio>
#include <string>

#include <unistd.h>

namespace evovox::cli {

class Progress {
 public:
  // `unit` names what is counted ("gen" for generations, "solves" for a gradient run's solves).
  Progress(int total, bool quiet, std::string unit = "gen")
      : total_(total), quiet_(quiet), terminal_(::isatty(STDERR_FILENO) != 0), unit_(std::move(unit)) {}

  // `done` generations finished; `status` is the run's state in words (best fitness, ...).
  void update(int done, const std::string& status) const {
    if (quiet_) return;
    if (terminal_) {
      const int width = 30;
      const int filled = total_ > 0 ? std::min(width, done * width / total_) : width;
      std::fprintf(stderr, "\r[%s%s] %s %d/%d  %s   ", std::string(static_cast<std::size_t>(filled), '#').c_str(),
                   std::string(static_cast<std::size_t>(width - filled), '.').c_str(), unit_.c_str(), done, total_,
                   status.c_str());
      if (done == total_) std::fprintf(stderr, "\n");
    } else {
      const int every = std::max(1, total_ / 20);
      if (done % every == 0 || done == total_) std::fprintf(stderr, "%s %d/%d %s\n", unit_.c_str(), done, total_, status.c_str());
    }
  }

 private:
  int total_;
  bool quiet_;
  bool terminal_;
  std::string unit_;
};

}  // namespace evovox::cli
