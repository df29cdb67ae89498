// CPU time, for the stage profile of `calibrate --profile` and the
// benchmarks: on a shared machine the wall time of a stage varies with the
// other work on it, the CPU time of the thread that did it much less.
#pragma once

#include <time.h>

#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace simucal {

// A std::chrono clock of the calling thread's CPU time
// (CLOCK_THREAD_CPUTIME_ID): `ThreadCpuClock::now() - start` is the CPU the
// thread spent since start.
struct ThreadCpuClock {
  using duration = std::chrono::nanoseconds;
  using rep = duration::rep;
  using period = duration::period;
  using time_point = std::chrono::time_point<ThreadCpuClock>;
  static constexpr bool is_steady = true;
  static time_point now() noexcept {
    timespec ts;
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return time_point(duration(static_cast<rep>(ts.tv_sec) * 1000000000 + ts.tv_nsec));
  }
};

// CPU seconds of the calling thread since start.
inline double CpuSecondsSince(ThreadCpuClock::time_point start) {
  return std::chrono::duration<double>(ThreadCpuClock::now() - start).count();
}

// CPU seconds of the whole process so far (every thread, the dynamic
// loader's work before main included).
inline double ProcessCpuSeconds() {
  timespec ts;
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Named stages and the CPU seconds spent in each, in the order first seen;
// a name added again accumulates (several runs, several passes).
struct StageProfile {
  std::vector<std::pair<std::string, double>> stages;

  void Add(const std::string& name, double cpu_s) {
    for (auto& [n, s] : stages) {
      if (n == name) {
        s += cpu_s;
        return;
      }
    }
    stages.emplace_back(name, cpu_s);
  }
  void Merge(const StageProfile& other) {
    for (const auto& [n, s] : other.stages) Add(n, s);
  }
  double Total() const {
    double sum = 0.0;
    for (const auto& stage : stages) sum += stage.second;
    return sum;
  }
};

// Adds the thread CPU time of its scope to a stage of profile (nothing when
// profile is null).
class StageTimer {
 public:
  StageTimer(StageProfile* profile, std::string name)
      : profile_(profile), name_(std::move(name)), start_(ThreadCpuClock::now()) {}
  ~StageTimer() {
    if (profile_ != nullptr) profile_->Add(name_, CpuSecondsSince(start_));
  }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

 private:
  StageProfile* profile_;
  std::string name_;
  ThreadCpuClock::time_point start_;
};

}  // namespace simucal
