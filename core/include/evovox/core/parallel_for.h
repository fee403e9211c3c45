#pragma once
// Independent work items on several threads: body(k) for every k in 0 .. count - 1, each item
// taken once by whichever thread is free. For work whose items write only their own results
// (a robot's nudged runs, the designs of an interactive iteration), so the result does not depend
// on the thread count. Task evaluations go through EvaluationPool, which also caches them.

#include <cstddef>
#include <functional>

namespace evovox::core {

// threads = 0 uses every hardware thread; never more threads than items. If items throw, the
// remaining ones are skipped and the exception of the lowest-numbered failing item is rethrown
// once every thread has stopped.
void parallel_for(std::size_t count, int threads, const std::function<void(std::size_t)>& body);

}  // namespace evovox::core
