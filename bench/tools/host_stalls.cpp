// host_stalls [SECONDS] [BUSY]: how often this machine stops a CPU outright. Runs the link
// test's CpuStallProbe (tests/common/cpu_stall_probe.h: a SCHED_FIFO thread per CPU, sleeping
// 1 ms at a time) for SECONDS (60), with BUSY `yes > /dev/null` burners (0), and prints every
// wake-up more than 30 ms late: the CPU ran nothing at all meanwhile. With none of armlab
// running, such a stop is the host's (a virtual machine's vCPU descheduled), and a link whose
// watchdog is two periods (40 ms at 50 Hz) alarms through it whatever the program does.
// Needs SCHED_FIFO (root, or an rtprio limit); exit 2 without it.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "tests/common/cpu_stall_probe.h"

int main(int argc, char** argv) {
  using armlab::test::CpuStallProbe;
  const double seconds = argc > 1 ? std::atof(argv[1]) : 60.0;
  const int busy = argc > 2 ? std::atoi(argv[2]) : 0;
  if (!(seconds > 0.0 && seconds <= 3600.0) || busy < 0 || busy > 64) {
    std::fprintf(stderr, "usage: host_stalls [SECONDS (0, 3600]] [BUSY 0..64]\n");
    return 2;
  }
  std::vector<pid_t> burners;
  for (int i = 0; i < busy; ++i) {
    const pid_t p = fork();
    if (p == 0) {
      if (!std::freopen("/dev/null", "w", stdout)) _exit(1);
      execlp("yes", "yes", static_cast<char*>(nullptr));
      _exit(127);
    }
    burners.push_back(p);
  }
  int rc = 0;
  {
    CpuStallProbe probe;
    if (!probe.ok()) {
      std::fprintf(stderr, "host_stalls: needs SCHED_FIFO (root, or an rtprio limit)\n");
      rc = 2;
    } else {
      const auto t0 = CpuStallProbe::Clock::now();
      std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
      double longest = 0.0;
      const auto stalls = probe.stalls();
      for (const auto& s : stalls) {
        const double ms = 1e3 * std::chrono::duration<double>(s.to - s.from).count();
        longest = std::max(longest, ms);
        std::printf("  at %7.2f s  cpu %d  %6.1f ms\n",
                    std::chrono::duration<double>(s.from - t0).count(), s.cpu, ms);
      }
      std::printf(
          "host_stalls: %zu CPU stops over %.0f ms in %.0f s (%d busy), the longest %.1f ms\n",
          stalls.size(), 1e3 * CpuStallProbe::kStall, seconds, busy, longest);
    }
  }
  for (pid_t p : burners) {
    kill(p, SIGKILL);
    waitpid(p, nullptr, 0);
  }
  return rc;
}
