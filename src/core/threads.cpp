// thread_count: the arena's concurrency, capped by the global thread limit (threads.hpp).
#include "normalkit/threads.hpp"

#include <algorithm>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

namespace nk {

std::size_t thread_count() {
  const auto arena = std::size_t(std::max(1, tbb::this_task_arena::max_concurrency()));
  const std::size_t limit = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
  return std::max<std::size_t>(1, std::min(arena, limit));
}

}  // namespace nk
