// The one thread of a background worker (TuneWorker, FreqWorker): it takes commands from a
// queue and runs them one at a time at nice 10 (below the render thread and a SCHED_OTHER
// simulation loop). The worker guards its view with mutex(), queues under it, and hands
// cancel() to what it runs (the optimiser's and the measurement's stop flag).
#pragma once

#include <pthread.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>

namespace armlab::gui {

template <typename Command>
class CommandThread {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr int kNice = 10;

  CommandThread() = default;
  ~CommandThread() { Stop(); }
  CommandThread(const CommandThread&) = delete;
  CommandThread& operator=(const CommandThread&) = delete;

  // `run` is called on the thread for each command, outside the lock; `name` names the thread
  // (top -H, perf, gdb; at most 15 characters).
  void Start(const char* name, std::function<void(const Command&)> run) {
    if (thread_.joinable()) return;
    quit_ = false;
    thread_ = std::thread([this, name, run = std::move(run)] {
      pthread_setname_np(pthread_self(), name);
      Loop(run);
    });
  }
  // Cancels the command under way and joins.
  void Stop() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      quit_ = true;
      cancel_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable()) thread_.join();
  }
  std::mutex& mutex() { return mu_; }
  // With mutex() held: queues a command (clearing a cancel); Wake() after unlocking.
  void PushLocked(const Command& c) {
    cancel_ = false;
    queue_.push_back(c);
  }
  void Wake() { wake_.notify_all(); }
  std::atomic<bool>& cancel() { return cancel_; }
  bool quitting() const { return quit_; }
  // With mutex() held, or on the thread: seconds since the command under way started.
  double ElapsedLocked() const {
    return std::chrono::duration<double>(Clock::now() - started_).count();
  }

 private:
  void Loop(const std::function<void(const Command&)>& run) {
    // This thread only (Linux: a thread's nice value is its own).
    setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), kNice);
    for (;;) {
      Command c;
      {
        std::unique_lock<std::mutex> lock(mu_);
        wake_.wait(lock, [this] { return quit_ || !queue_.empty(); });
        if (quit_) return;
        c = std::move(queue_.front());
        queue_.pop_front();
        started_ = Clock::now();
      }
      run(c);
    }
  }

  std::thread thread_;
  std::atomic<bool> quit_{false};
  std::atomic<bool> cancel_{false};
  std::mutex mu_;
  std::condition_variable wake_;
  std::deque<Command> queue_;
  Clock::time_point started_;  // of the command under way
};

}  // namespace armlab::gui
