#include "shared_run.h"

#include <algorithm>
#include <cstdio>

#include "commands.h"
#include "evovox/runs/distributed_evaluation.h"

namespace evovox::cli {

int run_sharing_evaluations(const cluster::Job& job, const core::Task& task, bool quiet,
                            const std::function<int(core::RemoteWorkers*)>& run) {
  if (job.rank() != 0) {
    runs::serve_evaluations(task, job);
    return job.combined_status(kExitSuccess);
  }
  int status = kExitSuccess;
  {
    runs::RankWorkers workers(job);  // tells the workers to stop when it goes
    status = run_catching_errors([&]() { return run(&workers); });
    if (!quiet && workers.sent() > 0) {
      std::printf("shared %ld evaluations with %d worker ranks: %.3f s of their evaluation, %.4f s of messaging and "
                  "polling (%.3f %%)\n",
                  workers.sent(), workers.count(), workers.evaluation_seconds(), workers.overhead_seconds(),
                  100.0 * workers.overhead_seconds() / std::max(workers.evaluation_seconds(), 1e-12));
    }
  }
  return job.combined_status(status);
}

}  // namespace evovox::cli
