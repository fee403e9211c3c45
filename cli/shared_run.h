#pragma once
// One run of `tune` or `robot` under several MPI ranks (docs/cluster.md): rank 0 runs it with
// its evaluation pool (and a gradient run its starts) shared with the other ranks, which compute
// what they are sent until it is done. Every rank returns the job's combined exit status.

#include <array>
#include <functional>
#include <string_view>
#include <utility>

#include <CLI/CLI.hpp>

#include "evovox/cluster/job.h"
#include "evovox/core/enum_names.h"
#include "evovox/core/task.h"
#include "evovox/runs/distributed_evaluation.h"

namespace evovox::cli {

// How the ranks of an MPI job share `--runs K` (`--distribute`): whole runs handed out to
// whichever rank is free, or each run in turn with its evaluations shared by every rank; auto
// shares evaluations when there are more ranks than runs. Without MPI there is one process and
// the choice changes nothing.
enum class Distribution { kAuto, kRuns, kEvaluations };

}  // namespace evovox::cli

template <>
struct evovox::core::EnumNames<evovox::cli::Distribution> {
  using D = evovox::cli::Distribution;
  static constexpr std::array<std::pair<D, std::string_view>, 3> pairs{
      {{D::kAuto, "auto"}, {D::kRuns, "runs"}, {D::kEvaluations, "evaluations"}}};
};

namespace evovox::cli {

// Whether `job` shares each of `runs` runs' evaluations (rather than handing out whole runs).
bool shares_evaluations(Distribution distribution, const cluster::Job& job, int runs);
// Adds --distribute to a command that has --runs.
void add_distribute_option(CLI::App& command, Distribution& distribution);

// `run` gets the worker ranks to attach to its pool (and gradient design); errors it throws are
// reported as main reports them (every rank must reach the end). Worker ranks evaluate with
// `threads` threads each and serve gradient starts with `starts`. Unless `quiet`, rank 0 prints
// what sharing cost.
int run_sharing_evaluations(const cluster::Job& job, const core::Task& task, int threads, bool quiet,
                            const std::function<int(runs::RankWorkers*)>& run, const runs::StartServer& starts = {});

}  // namespace evovox::cli
