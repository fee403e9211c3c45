#include "evovox/runs/distributed_evaluation.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <stdexcept>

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
  return out;
}

VoxelLayout decode_layout(const std::string& bytes) {
  std::size_t at = 0;
  const int nx = take<std::int32_t>(bytes, at), ny = take<std::int32_t>(bytes, at), nz = take<std::int32_t>(bytes, at);
  const double voxel = take<double>(bytes, at);
  VoxelLayout layout(GridSize{nx, ny, nz}, voxel);
  if (bytes.size() - at != layout.materials().size()) throw std::runtime_error("distributed evaluation: layout size");
  std::memcpy(layout.materials().data(), bytes.data() + at, layout.materials().size());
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

RankWorkers::RankWorkers(const cluster::Job& job)
    : channel_(job),
      holding_(static_cast<std::size_t>(channel_.workers()), -1),
      started_(static_cast<std::size_t>(channel_.workers())) {}

RankWorkers::~RankWorkers() { channel_.stop_workers(); }

int RankWorkers::idle() const {
  int free = 0;
  for (long h : holding_) free += h < 0 ? 1 : 0;
  return free;
}

void RankWorkers::start(std::size_t index, const VoxelLayout& phenotype) {
  for (std::size_t w = 0; w < holding_.size(); ++w) {
    if (holding_[w] >= 0) continue;
    holding_[w] = static_cast<long>(index);
    started_[w] = std::chrono::steady_clock::now();
    channel_.send(static_cast<int>(w) + 1, encode_layout(phenotype));
    ++sent_;
    return;
  }
  throw std::logic_error("RankWorkers::start without an idle worker");
}

bool RankWorkers::poll(std::size_t* index, core::Evaluation* evaluation) {
  int worker = 0;
  std::string reply;
  if (!channel_.poll(&worker, &reply)) return false;
  const std::size_t w = static_cast<std::size_t>(worker - 1);
  long& held = holding_.at(w);
  *index = static_cast<std::size_t>(held);
  held = -1;
  // The reply: the worker's evaluation time (s), then the evaluation.
  std::size_t at = 0;
  const double seconds = take<double>(reply, at);
  *evaluation = decode_evaluation(reply.substr(at));
  const double round_trip = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_[w]).count();
  evaluation_seconds_ += seconds;
  overhead_seconds_ += std::max(0.0, round_trip - seconds);
  return true;
}

void serve_evaluations(const core::Task& task, const cluster::Job& job) {
  const cluster::WorkerChannel channel(job);
  const std::unique_ptr<core::TaskEvaluator> evaluator = task.make_evaluator();
  std::string request;
  while (channel.receive(&request)) {
    const auto start = std::chrono::steady_clock::now();
    const core::Evaluation evaluation = evaluator->evaluate(decode_layout(request));
    std::string reply;
    put<double>(reply, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    channel.reply(reply + encode_evaluation(evaluation));
  }
}

}  // namespace evovox::runs
