// Phase timing and progress for the CLI: a phase that runs longer than a second reports on
// stderr once a second ("normalkit: reading bunny.ply ... 3 s") until it ends.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace nk::cli {

class Phase {
 public:
  explicit Phase(std::string what);
  ~Phase();
  Phase(const Phase&) = delete;
  Phase& operator=(const Phase&) = delete;
  double seconds() const;

 private:
  std::string what_;
  std::chrono::steady_clock::time_point start_;
  std::mutex mutex_;
  std::condition_variable done_;
  bool finished_ = false;
  std::thread reporter_;
};

// Times of finished phases, for --stats.
struct Timings {
  std::vector<std::pair<std::string, double>> phases;
  template <typename F>
  decltype(auto) run(const std::string& name, const std::string& what, F&& f) {
    Phase phase(what);
    struct Record {
      Timings& timings;
      const std::string& name;
      Phase& phase;
      ~Record() { timings.phases.emplace_back(name, phase.seconds()); }
    } record{*this, name, phase};
    return f();
  }
};

}  // namespace nk::cli
