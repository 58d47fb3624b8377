#include "progress.hpp"

#include <cstdio>

namespace nk::cli {

Phase::Phase(std::string what) : what_(std::move(what)), start_(std::chrono::steady_clock::now()) {
  reporter_ = std::thread([this] {
    std::unique_lock lock(mutex_);
    while (!done_.wait_for(lock, std::chrono::seconds(1), [this] { return finished_; }))
      std::fprintf(stderr, "normalkit: %s ... %.0f s\n", what_.c_str(), seconds());
  });
}

Phase::~Phase() {
  {
    std::lock_guard lock(mutex_);
    finished_ = true;
  }
  done_.notify_one();
  reporter_.join();
}

double Phase::seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

}  // namespace nk::cli
