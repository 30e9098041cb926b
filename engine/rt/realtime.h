// Real-time scheduling of the calling thread, shared by the loops that must keep a period: the
// robot link's thread, the board emulator's and the GUI's simulation loop. Like ros2_control's
// controller manager: SCHED_FIFO when the process may use it (CAP_SYS_NICE or an rtprio
// limit), normal scheduling otherwise; the caller says which it got.
#pragma once

#include <pthread.h>
#include <sched.h>

namespace armlab::rt {

// priority 1..99: SCHED_FIFO at that priority; 0: back to SCHED_OTHER. Returns 0 on success,
// else the error number (EPERM when not permitted, EINVAL for a bad priority).
inline int SetThreadPriority(int priority) {
  sched_param sp{};
  sp.sched_priority = priority > 0 ? priority : 0;
  return pthread_setschedparam(pthread_self(), priority > 0 ? SCHED_FIFO : SCHED_OTHER, &sp);
}

// A mutex with priority inheritance (PTHREAD_PRIO_INHERIT), for state that a SCHED_FIFO thread
// shares with normal threads: while a normal thread holds it and a real-time one waits, the
// holder runs at the waiter's priority, so a busy host cannot preempt it and stall the waiter
// for a whole time slice of other work (priority inversion; a std::mutex has no such rule).
// Lockable (std::lock_guard, std::unique_lock; std::condition_variable_any waits on it).
class PiMutex {
 public:
  PiMutex() {
    pthread_mutexattr_t a;
    pthread_mutexattr_init(&a);
    pthread_mutexattr_setprotocol(&a, PTHREAD_PRIO_INHERIT);
    pthread_mutex_init(&m_, &a);
    pthread_mutexattr_destroy(&a);
  }
  ~PiMutex() { pthread_mutex_destroy(&m_); }
  PiMutex(const PiMutex&) = delete;
  PiMutex& operator=(const PiMutex&) = delete;
  void lock() { pthread_mutex_lock(&m_); }
  bool try_lock() { return pthread_mutex_trylock(&m_) == 0; }
  void unlock() { pthread_mutex_unlock(&m_); }

 private:
  pthread_mutex_t m_;
};

}  // namespace armlab::rt
