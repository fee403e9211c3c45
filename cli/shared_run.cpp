#include "shared_run.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include "commands.h"
#include "enum_option.h"
#include "evovox/runs/distributed_evaluation.h"

namespace evovox::cli {

bool shares_evaluations(Distribution distribution, const cluster::Job& job, int runs) {
  if (!job.distributed()) return false;
  switch (distribution) {
    case Distribution::kRuns: return false;
    case Distribution::kEvaluations: return true;
    case Distribution::kAuto: break;
  }
  return job.size() > runs;
}

void add_distribute_option(CLI::App& command, Distribution& distribution) {
  add_enum_option(command, "--distribute", distribution,
                  "Under mpirun: runs hands whole runs to free ranks; evaluations runs each run in turn on every rank "
                  "(rank 0 evolves, the others evaluate); auto: evaluations when ranks outnumber runs");
}

int run_sharing_evaluations(const cluster::Job& job, const core::Task& task, int threads, bool quiet,
                            const std::function<int(runs::RankWorkers*)>& run, const runs::StartServer& starts) {
  if (job.rank() != 0) {
    const int status = run_catching_errors([&]() {
      runs::serve_evaluations(task, job, threads, starts);
      return kExitSuccess;
    });
    return job.combined_status(status);
  }
  int status = kExitSuccess;
  {
    runs::RankWorkers workers(job);  // tells the workers to stop when it goes
    status = run_catching_errors([&]() { return run(&workers); });
    if (!quiet && workers.sent() > 0) {
      const std::string starts =
          workers.starts_sent() > 0 ? " and " + std::to_string(workers.starts_sent()) + " gradient starts" : "";
      std::printf("shared %ld evaluations%s with %d worker rank%s (%d threads): %.3f s of their work, %.4f s of "
                  "messaging and polling (%.3f %%); worker threads idle %.1f %% of the run\n",
                  workers.sent() - workers.starts_sent(), starts.c_str(), workers.ranks(), workers.ranks() == 1 ? "" : "s",
                  workers.count(),
                  workers.evaluation_seconds(), workers.overhead_seconds(),
                  100.0 * workers.overhead_seconds() / std::max(workers.evaluation_seconds(), 1e-12),
                  100.0 * workers.idle_fraction());
    }
  }
  return job.combined_status(status);
}

}  // namespace evovox::cli
