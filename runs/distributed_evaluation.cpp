#include "evovox/runs/distributed_evaluation.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstring>
#include <deque>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace evovox::runs {

namespace {

template <typename T>
void put(std::string& out, const T& value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof value);
}

template <typename T>
T take(const std::string& in, std::size_t& at) {
  if (at + sizeof(T) > in.size()) throw std::runtime_error("distributed evaluation: truncated message");
  T value;
  std::memcpy(&value, in.data() + at, sizeof value);
  at += sizeof value;
  return value;
}

}  // namespace

std::string encode_layout(const VoxelLayout& layout) {
  std::string out;
  const GridSize g = layout.size();
  put<std::int32_t>(out, g.nx);
  put<std::int32_t>(out, g.ny);
  put<std::int32_t>(out, g.nz);
  put<double>(out, layout.voxel_size_m());
  out.append(reinterpret_cast<const char*>(layout.materials().data()), layout.materials().size());
  // The robot's controller, when it has one (a flag, the frequency, one phase per grid voxel).
  const auto& control = layout.control();
  put<std::uint8_t>(out, control ? 1 : 0);
  if (control) {
    put<double>(out, control->frequency_hz);
    for (double phase : control->phase_offsets_rad) put<double>(out, phase);
  }
  // Or its closed-loop controller (a flag, clock, amplitude, interval, 16 weights per grid voxel).
  const auto& closed = layout.closed_loop();
  put<std::uint8_t>(out, closed ? 1 : 0);
  if (closed) {
    put<double>(out, closed->clock_frequency_hz);
    put<double>(out, closed->strain_amplitude);
    put<double>(out, closed->update_interval_s);
    for (const SynapseWeights& w : closed->synapses) out.append(reinterpret_cast<const char*>(w.data()), w.size());
  }
  return out;
}

VoxelLayout decode_layout(const std::string& bytes) {
  std::size_t at = 0;
  const int nx = take<std::int32_t>(bytes, at), ny = take<std::int32_t>(bytes, at), nz = take<std::int32_t>(bytes, at);
  const double voxel = take<double>(bytes, at);
  VoxelLayout layout(GridSize{nx, ny, nz}, voxel);
  if (bytes.size() - at < layout.materials().size() + 1) throw std::runtime_error("distributed evaluation: layout size");
  std::memcpy(layout.materials().data(), bytes.data() + at, layout.materials().size());
  at += layout.materials().size();
  if (take<std::uint8_t>(bytes, at) != 0) {
    ActuationControl control;
    control.frequency_hz = take<double>(bytes, at);
    control.phase_offsets_rad.resize(layout.materials().size());
    for (double& phase : control.phase_offsets_rad) phase = take<double>(bytes, at);
    layout.set_control(std::move(control));
  }
  if (take<std::uint8_t>(bytes, at) != 0) {
    ClosedLoopControl closed;
    closed.clock_frequency_hz = take<double>(bytes, at);
    closed.strain_amplitude = take<double>(bytes, at);
    closed.update_interval_s = take<double>(bytes, at);
    closed.synapses.resize(layout.materials().size());
    for (SynapseWeights& w : closed.synapses) {
      if (bytes.size() - at < w.size()) throw std::runtime_error("distributed evaluation: layout size");
      std::memcpy(w.data(), bytes.data() + at, w.size());
      at += w.size();
    }
    layout.set_closed_loop(std::move(closed));
  }
  if (at != bytes.size()) throw std::runtime_error("distributed evaluation: layout size");
  return layout;
}

std::string encode_evaluation(const core::Evaluation& e) {
  std::string out;
  put<double>(out, e.fitness);
  put<std::uint8_t>(out, e.valid ? 1 : 0);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(e.objectives.size()));
  for (double v : e.objectives) put<double>(out, v);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(e.measurements.size()));
  for (double v : e.measurements) put<double>(out, v);
  out += e.status;
  return out;
}

core::Evaluation decode_evaluation(const std::string& bytes) {
  std::size_t at = 0;
  core::Evaluation e;
  e.fitness = take<double>(bytes, at);
  e.valid = take<std::uint8_t>(bytes, at) != 0;
  const std::uint32_t objectives = take<std::uint32_t>(bytes, at);
  for (std::uint32_t k = 0; k < objectives; ++k) e.objectives.push_back(take<double>(bytes, at));
  const std::uint32_t measurements = take<std::uint32_t>(bytes, at);
  for (std::uint32_t k = 0; k < measurements; ++k) e.measurements.push_back(take<double>(bytes, at));
  e.status = bytes.substr(at);
  return e;
}

// Messages: a request is a kind, a tag and a payload; a reply the kind, the tag, the worker's
// seconds of work and a payload. Kinds: 't' how many slots, 'e' evaluate (tag: the pool's index),
// 's' a gradient start (tag: the start), 'x' (replies only) the work failed, payload the message.
namespace {
constexpr char kSlots = 't';
constexpr char kEvaluate = 'e';
constexpr char kStart = 's';
constexpr char kFailed = 'x';
constexpr std::size_t kHeader = 1 + sizeof(std::uint64_t);

std::string message(char kind, std::uint64_t tag, const std::string& payload) {
  std::string out(1, kind);
  put<std::uint64_t>(out, tag);
  return out + payload;
}
}  // namespace

RankWorkers::RankWorkers(const cluster::Job& job)
    : channel_(job),
      slots_(static_cast<std::size_t>(channel_.workers()), 0),
      busy_(static_cast<std::size_t>(channel_.workers()), 0) {
  for (int w = 1; w <= channel_.workers(); ++w) channel_.send(w, message(kSlots, 0, ""));
  for (int answered = 0; answered < channel_.workers();) {
    int worker = 0;
    std::string reply;
    if (!channel_.poll(&worker, &reply)) {
      std::this_thread::sleep_for(std::chrono::microseconds(100));
      continue;
    }
    std::size_t at = kHeader + sizeof(double);
    if (reply.empty() || reply[0] != kSlots) throw std::logic_error("RankWorkers: a worker answered out of turn");
    slots_.at(static_cast<std::size_t>(worker - 1)) = std::max(1, static_cast<int>(take<std::int32_t>(reply, at)));
    ++answered;
  }
}

RankWorkers::~RankWorkers() { channel_.stop_workers(); }

int RankWorkers::count() const {
  int all = 0;
  for (int s : slots_) all += s;
  return all;
}

double RankWorkers::idle_fraction() const {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - created_).count();
  return count() > 0 && elapsed > 0.0 ? std::max(0.0, 1.0 - evaluation_seconds_ / (count() * elapsed)) : 0.0;
}

int RankWorkers::idle() const { return count() - static_cast<int>(in_flight_.size()); }

void RankWorkers::send(char kind, std::uint64_t tag, const std::string& payload) {
  // The worker with the most free slots, so that work spreads over ranks before threads.
  std::size_t best = slots_.size();
  for (std::size_t w = 0; w < slots_.size(); ++w) {
    if (busy_[w] < slots_[w] && (best == slots_.size() || slots_[w] - busy_[w] > slots_[best] - busy_[best])) best = w;
  }
  if (best == slots_.size()) throw std::logic_error("RankWorkers: work sent without a free slot");
  if (!in_flight_.emplace(std::make_pair(kind, tag), InFlight{static_cast<int>(best) + 1, std::chrono::steady_clock::now()})
           .second) {
    throw std::logic_error("RankWorkers: the same work sent twice");
  }
  ++busy_[best];
  channel_.send(static_cast<int>(best) + 1, message(kind, tag, payload));
  ++sent_;
}

bool RankWorkers::receive(char kind, std::uint64_t* tag, std::string* payload) {
  int worker = 0;
  std::string reply;
  if (!channel_.poll(&worker, &reply)) return false;
  std::size_t at = 1;
  if (reply.empty()) throw std::runtime_error("distributed evaluation: an empty reply");
  const char got = reply[0];
  *tag = take<std::uint64_t>(reply, at);
  const double seconds = take<double>(reply, at);
  *payload = reply.substr(at);
  if (got == kFailed) {
    throw std::runtime_error("rank " + std::to_string(worker) + ": " + *payload);
  }
  // The two kinds of work are shared one after the other: a reply of the other kind is a bug.
  const auto found = in_flight_.find({got, *tag});
  if (got != kind || found == in_flight_.end() || found->second.worker != worker) {
    throw std::logic_error("RankWorkers: a reply to work that was not sent");
  }
  const double round_trip = std::chrono::duration<double>(std::chrono::steady_clock::now() - found->second.started).count();
  evaluation_seconds_ += seconds;
  overhead_seconds_ += std::max(0.0, round_trip - seconds);
  --busy_[static_cast<std::size_t>(worker - 1)];
  in_flight_.erase(found);
  return true;
}

void RankWorkers::start(std::size_t index, const VoxelLayout& phenotype) {
  send(kEvaluate, index, encode_layout(phenotype));
}

bool RankWorkers::poll(std::size_t* index, core::Evaluation* evaluation) {
  std::uint64_t tag = 0;
  std::string payload;
  if (!receive(kEvaluate, &tag, &payload)) return false;
  *index = static_cast<std::size_t>(tag);
  *evaluation = decode_evaluation(payload);
  return true;
}

void RankWorkers::start(int start, const std::string& request) {
  send(kStart, static_cast<std::uint64_t>(start), request);
  ++starts_sent_;
}

bool RankWorkers::poll(int* start, std::string* reply) {
  std::uint64_t tag = 0;
  if (!receive(kStart, &tag, reply)) return false;
  *start = static_cast<int>(tag);
  return true;
}

void serve_evaluations(const core::Task& task, const cluster::Job& job, int threads, const StartServer& starts) {
  const cluster::WorkerChannel channel(job);
  const int count = threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  // Only this thread calls MPI; the work threads take requests from `queue` and leave replies
  // in `done`.
  std::mutex mutex;
  std::condition_variable ready, replied;
  std::deque<std::string> queue;
  int busy = 0;  // requests taken and not yet replied to
  std::vector<std::string> done;
  bool stopping = false;
  std::vector<std::thread> workers;
  for (int t = 0; t < count; ++t) {
    workers.emplace_back([&]() {
      const std::unique_ptr<core::TaskEvaluator> evaluator = task.make_evaluator();
      std::unique_lock lock(mutex);
      for (;;) {
        ready.wait(lock, [&] { return stopping || !queue.empty(); });
        if (stopping) return;
        const std::string request = std::move(queue.front());
        queue.pop_front();
        lock.unlock();
        std::size_t at = 1;
        const char kind = request[0];
        const std::uint64_t tag = take<std::uint64_t>(request, at);
        const auto begun = std::chrono::steady_clock::now();
        std::string reply;
        try {
          std::string result;
          if (kind == kEvaluate) {
            result = encode_evaluation(evaluator->evaluate(decode_layout(request.substr(at))));
          } else if (kind == kStart && starts) {
            result = starts(request.substr(at));
          } else {
            throw std::logic_error(std::string("work of kind '") + kind + "' this worker does not serve");
          }
          std::string header(1, kind);
          put<std::uint64_t>(header, tag);
          put<double>(header, std::chrono::duration<double>(std::chrono::steady_clock::now() - begun).count());
          reply = header + result;
        } catch (const std::exception& e) {
          reply = std::string(1, kFailed);
          put<std::uint64_t>(reply, tag);
          put<double>(reply, 0.0);
          reply += e.what();
        }
        lock.lock();
        done.push_back(std::move(reply));
        --busy;
        replied.notify_one();
      }
    });
  }
  // Rank 0 stops the workers once it has every reply it waits for (or gives up after an error):
  // work still queued is dropped. On any way out the work threads are stopped and joined.
  const auto finish = [&]() {
    {
      std::lock_guard lock(mutex);
      stopping = true;
    }
    ready.notify_all();
    for (std::thread& w : workers) w.join();
  };
  try {
    for (;;) {
      {
        // Every thread busy: rank 0 sends nothing until a reply frees a slot, so wait for one
        // without polling (the work threads keep the cores).
        std::unique_lock lock(mutex);
        replied.wait(lock, [&] { return busy < count || !done.empty(); });
      }
      std::string request;
      const auto arrival = channel.try_receive(&request);
      if (arrival == cluster::WorkerChannel::Arrival::kStop) break;
      if (arrival == cluster::WorkerChannel::Arrival::kRequest) {
        if (!request.empty() && request[0] == kSlots) {
          std::string reply = message(kSlots, 0, "");
          put<double>(reply, 0.0);
          put<std::int32_t>(reply, count);
          channel.reply(reply);
        } else {
          if (request.size() < kHeader) throw std::runtime_error("distributed evaluation: truncated request");
          std::lock_guard lock(mutex);
          queue.push_back(std::move(request));
          ++busy;
          ready.notify_one();
        }
        continue;
      }
      std::vector<std::string> replies;
      {
        std::lock_guard lock(mutex);
        replies.swap(done);
      }
      for (const std::string& reply : replies) channel.reply(reply);
      if (replies.empty()) std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  } catch (...) {
    finish();
    throw;
  }
  finish();
}

}  // namespace evovox::runs
