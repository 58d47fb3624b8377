// nk::thread_count: the task arena's concurrency, capped by tbb::global_control, so that the
// CLI's --threads 1 and the benchmarks' one-thread rows partition the work for one thread.
#include <gtest/gtest.h>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include "normalkit/threads.hpp"

namespace nk {
namespace {

TEST(ThreadCount, IsTheArenasConcurrencyCappedByTheGlobalLimit) {
  const auto arena = std::size_t(tbb::this_task_arena::max_concurrency());
  EXPECT_EQ(thread_count(), arena);
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    EXPECT_EQ(thread_count(), 1u);  // max_concurrency() alone still says `arena` here
    EXPECT_EQ(std::size_t(tbb::this_task_arena::max_concurrency()), arena);
  }
  {
    tbb::global_control many(tbb::global_control::max_allowed_parallelism, arena + 5);
    EXPECT_EQ(thread_count(), arena);
  }
  EXPECT_EQ(tbb::task_arena(1).execute([] { return thread_count(); }), 1u);
  // An arena larger than the global limit (by default the machine's thread count) gets the limit.
  const std::size_t limit = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
  EXPECT_EQ(tbb::task_arena(int(limit) + 1).execute([] { return thread_count(); }), limit);
}

}  // namespace
}  // namespace nk
