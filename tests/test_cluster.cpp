// The job and run queue in one process (the MPI side is tests/mpi/runs_across_ranks.sh, run by
// ctest under mpirun with 2 and 3 ranks).

#include <gtest/gtest.h>

#include <optional>
#include <vector>

#include "evovox/cluster/job.h"
#include "evovox/cluster/run_queue.h"

namespace evovox::cluster {
namespace {

TEST(Cluster, OneProcessTakesEveryRunInOrder) {
  // Not started by an MPI launcher (ctest runs this binary directly): a job of one.
  const Job job(nullptr, nullptr);
  EXPECT_EQ(job.rank(), 0);
  EXPECT_EQ(job.size(), 1);
  EXPECT_FALSE(job.distributed());
  EXPECT_EQ(job.describe(), "one process");
  EXPECT_EQ(job.combined_status(3), 3);
  EXPECT_EQ(Job::current(), &job);
  RunQueue queue(job, 4);
  std::vector<int> taken;
  while (const std::optional<int> r = queue.next()) taken.push_back(*r);
  EXPECT_EQ(taken, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(queue.taken(), 4);
  EXPECT_FALSE(queue.next().has_value());
  RunQueue empty(job, 0);
  EXPECT_FALSE(empty.next().has_value());
}

}  // namespace
}  // namespace evovox::cluster
