#pragma once
// One run of `tune` or `robot` under several MPI ranks (docs/cluster.md): rank 0 runs it with
// its evaluation pool sharing phenotypes with the other ranks, which evaluate them until it is
// done. Every rank returns the job's combined exit status.

#include <functional>

#include "evovox/cluster/job.h"
#include "evovox/core/remote_workers.h"
#include "evovox/core/task.h"

namespace evovox::cli {

// `run` gets the remote workers to attach to its pool; errors it throws are reported as main
// reports them (every rank must reach the end). Unless `quiet`, rank 0 prints what sharing cost.
int run_sharing_evaluations(const cluster::Job& job, const core::Task& task, bool quiet,
                            const std::function<int(core::RemoteWorkers*)>& run);

}  // namespace evovox::cli
