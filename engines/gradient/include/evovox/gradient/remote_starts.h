#pragma once
// Gradient starts computed in other processes (MPI ranks: docs/cluster.md). A GradientDesign
// given remote starts hands each free slot a pending start from the queue its own threads take
// from. A start's course depends on its index and design only (each runs on its own evaluator),
// so the run's result is the one a single process computes. Requests and replies are opaque
// bytes to the transport; GradientDesign writes and reads them.

#include <string>

namespace evovox::gradient {

class RemoteStarts {
 public:
  virtual ~RemoteStarts() = default;
  // Slots in all (a worker rank with several threads has several), and those free now.
  virtual int count() const = 0;
  virtual int idle() const = 0;
  // Sends start `start`'s request to a free slot.
  virtual void start(int start, const std::string& request) = 0;
  // A finished start's reply, if one has arrived; false otherwise (it does not wait).
  virtual bool poll(int* start, std::string* reply) = 0;
};

}  // namespace evovox::gradient
