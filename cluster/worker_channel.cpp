#include "evovox/cluster/worker_channel.h"

#include <chrono>
#include <stdexcept>
#include <thread>

#ifdef EVOVOX_WITH_MPI
#include <mpi.h>
#endif

namespace evovox::cluster {

namespace {
constexpr int kRequest = 7201;
constexpr int kReply = 7202;
constexpr int kStop = 7203;

[[noreturn]] void no_mpi() { throw std::logic_error("cluster::WorkerChannel used in a job without MPI workers"); }
}  // namespace

#ifdef EVOVOX_WITH_MPI
namespace {
// Receives a message of unknown length already probed.
std::string receive_probed(const MPI_Status& status) {
  int count = 0;
  MPI_Get_count(&status, MPI_CHAR, &count);
  std::string bytes(static_cast<std::size_t>(count), '\0');
  MPI_Recv(bytes.data(), count, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return bytes;
}
}  // namespace
#endif

void WorkerChannel::send(int worker, const std::string& request) const {
#ifdef EVOVOX_WITH_MPI
  if (job_.distributed()) {
    MPI_Send(request.data(), static_cast<int>(request.size()), MPI_CHAR, worker, kRequest, MPI_COMM_WORLD);
    return;
  }
#endif
  (void)worker;
  (void)request;
  no_mpi();
}

bool WorkerChannel::poll(int* worker, std::string* reply) const {
#ifdef EVOVOX_WITH_MPI
  if (job_.distributed()) {
    int arrived = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, kReply, MPI_COMM_WORLD, &arrived, &status);
    if (!arrived) return false;
    *worker = status.MPI_SOURCE;
    *reply = receive_probed(status);
    return true;
  }
#endif
  (void)worker;
  (void)reply;
  return false;
}

void WorkerChannel::stop_workers() const {
#ifdef EVOVOX_WITH_MPI
  if (job_.distributed()) {
    for (int w = 1; w < job_.size(); ++w) MPI_Send(nullptr, 0, MPI_CHAR, w, kStop, MPI_COMM_WORLD);
  }
#endif
}

bool WorkerChannel::receive(std::string* request) const {
  for (;;) {
    switch (try_receive(request)) {
      case Arrival::kRequest: return true;
      case Arrival::kStop: return false;
      case Arrival::kNothing: std::this_thread::sleep_for(std::chrono::microseconds(100)); break;
    }
  }
}

WorkerChannel::Arrival WorkerChannel::try_receive(std::string* request) const {
#ifdef EVOVOX_WITH_MPI
  if (job_.distributed()) {
    int arrived = 0;
    MPI_Status status;
    MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &arrived, &status);
    if (!arrived) return Arrival::kNothing;
    if (status.MPI_TAG == kStop) {
      MPI_Recv(nullptr, 0, MPI_CHAR, 0, kStop, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      return Arrival::kStop;
    }
    *request = receive_probed(status);
    return Arrival::kRequest;
  }
#endif
  (void)request;
  no_mpi();
}

void WorkerChannel::reply(const std::string& bytes) const {
#ifdef EVOVOX_WITH_MPI
  if (job_.distributed()) {
    MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_CHAR, 0, kReply, MPI_COMM_WORLD);
    return;
  }
#endif
  (void)bytes;
  no_mpi();
}

}  // namespace evovox::cluster
