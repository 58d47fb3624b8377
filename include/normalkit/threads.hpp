// How many threads normalkit's parallel loops may use where they are called.
//
// Kernels choose their partitions (vertex ranges, text chunks) from this count;
// results never depend on it. tbb::this_task_arena::max_concurrency() alone is not that count:
// under tbb::global_control's max_allowed_parallelism (the CLI's --threads, the benchmarks'
// thread rows) it still reports the arena's size, so one allowed thread was partitioned as two.
#pragma once

#include <cstddef>

namespace nk {

// The current task arena's concurrency, capped by tbb::global_control's max_allowed_parallelism;
// at least 1.
std::size_t thread_count();

}  // namespace nk
