#pragma once
// How long a thread that polls for results from other processes sleeps between looks: 0.1 ms
// after something arrived, doubling up to 1 ms while nothing does. Long evaluations then cost the
// local threads (which share the cores) almost nothing, and a burst of short ones is seen fast.

#include <algorithm>
#include <chrono>
#include <thread>

namespace evovox::core {

class PollPause {
 public:
  // After one look: `arrived` whether it found anything.
  void after(bool arrived) {
    if (arrived) {
      pause_ = kShortest;
      return;
    }
    std::this_thread::sleep_for(pause_);
    pause_ = std::min(2 * pause_, kLongest);
  }

 private:
  static constexpr std::chrono::microseconds kShortest{100};
  static constexpr std::chrono::microseconds kLongest{1000};
  std::chrono::microseconds pause_ = kShortest;
};

}  // namespace evovox::core
