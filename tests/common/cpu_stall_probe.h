// CpuStallProbe: is a CPU running anything at all? One SCHED_FIFO thread per CPU (priority 50,
// above the link's 40), pinned, sleeping 1 ms at a time: a wake-up more than kStall late means
// that CPU ran nothing meanwhile, not even a 1 ms timer (a host stop of the virtual CPU). Without
// SCHED_FIFO it records nothing (ok() false). Used by the link's window test (an alarm inside a
// host stop is not the window's) and by bench/tools/host_stalls (how often this host stops).
#pragma once

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

namespace armlab::test {

class CpuStallProbe {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr double kStall = 0.030;  // s
  struct Stall {
    Clock::time_point from, to;
    int cpu;
  };
  CpuStallProbe() {
    const int n = static_cast<int>(std::thread::hardware_concurrency());
    for (int cpu = 0; cpu < n; ++cpu) threads_.emplace_back([this, cpu] { Run(cpu); });
  }
  ~CpuStallProbe() {
    stop_ = true;
    for (auto& t : threads_) t.join();
  }
  // Every probe thread pinned and at SCHED_FIFO (waits for them to have tried).
  bool ok() {
    while (tried_.load() < static_cast<int>(threads_.size()))
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    std::lock_guard<std::mutex> lock(mu_);
    return fifo_ == static_cast<int>(threads_.size());
  }
  std::vector<Stall> stalls() {
    std::lock_guard<std::mutex> lock(mu_);
    return stalls_;
  }
  // A stall that overlaps [from, to].
  bool Within(Clock::time_point from, Clock::time_point to) {
    std::lock_guard<std::mutex> lock(mu_);
    return std::any_of(stalls_.begin(), stalls_.end(),
                       [&](const Stall& s) { return s.to >= from && s.from <= to; });
  }

 private:
  void Run(int cpu) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    sched_param sp{};
    sp.sched_priority = 50;
    const bool pinned = pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
    const bool fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
    {
      std::lock_guard<std::mutex> lock(mu_);
      fifo_ += pinned && fifo;
    }
    ++tried_;
    while (!stop_) {
      const auto t0 = Clock::now();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      const auto t1 = Clock::now();
      if (std::chrono::duration<double>(t1 - t0).count() > kStall) {
        std::lock_guard<std::mutex> lock(mu_);
        stalls_.push_back({t0, t1, cpu});
      }
    }
  }
  std::vector<std::thread> threads_;
  std::atomic<bool> stop_{false};
  std::atomic<int> tried_{0};
  std::mutex mu_;
  int fifo_ = 0;
  std::vector<Stall> stalls_;
};

}  // namespace armlab::test
