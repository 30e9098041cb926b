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

}  // namespace armlab::rt
