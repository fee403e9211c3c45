#pragma once
// Ceres logs through glog; evovox gives its reasons to the user through each summary instead, so
// glog is set to fatal messages only, once per process (private to evovox::resonance).

#include <mutex>

#include <glog/logging.h>

namespace evovox::resonance::detail {

inline void quiet_ceres_logging() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (!google::IsGoogleLoggingInitialized()) google::InitGoogleLogging("evovox");
    FLAGS_minloglevel = google::GLOG_FATAL;
  });
}

}  // namespace evovox::resonance::detail
