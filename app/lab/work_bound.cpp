// The work bound of one run (scenario.h CheckWorkBound), checked before the reference is
// built: a run that would take hours or more memory than the process may use is refused
// naming the fields that make it so, instead of running without end or ending in bad_alloc.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "app/lab/record.h"
#include "app/lab/scenario.h"

namespace armlab::sim {
namespace {

std::string G(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

// What this process may allocate: the machine's memory, or less under a ulimit -v / -d.
double MemoryLimitBytes() {
  double limit =
      static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGE_SIZE));
  for (int which : {RLIMIT_AS, RLIMIT_DATA}) {
    struct rlimit r {};
    if (getrlimit(which, &r) == 0 && r.rlim_cur != RLIM_INFINITY)
      limit = std::min(limit, static_cast<double>(r.rlim_cur));
  }
  return limit > 0 ? limit : 1e18;
}

}  // namespace

void CheckWorkBound(const Scenario& s, int dof) {
  const std::string file = s.path.empty() ? std::string("scenario") : s.path;
  if (dof > kMaxSessionJoints) {
    throw ScenarioError(file + ": field 'urdf': the chain of " + s.urdf + " has " +
                        std::to_string(dof) + " movable joints; a simulated run takes at most " +
                        std::to_string(kMaxSessionJoints) +
                        " (a controller's tick grows with the cube of the joints; choose a "
                        "shorter chain with base and tip)");
  }
  const double ticks = std::round(s.duration_s * s.rates.control_hz);
  const double work = ticks * s.rates.substeps * dof;
  const std::string fields = "duration_s " + G(s.duration_s) + " s x rates.control_hz " +
                             G(s.rates.control_hz) + " x rates.substeps " +
                             std::to_string(s.rates.substeps) + " x " + std::to_string(dof) +
                             " joints";
  if (work > s.max_work) {
    throw ScenarioError(file +
                        ": fields 'duration_s', 'rates.control_hz', 'rates.substeps': the run "
                        "needs " +
                        G(work) + " joint-steps (" + fields +
                        "), more than the bound max_work = " + G(s.max_work) +
                        " (about 2 us of CPU each); shorten duration_s, lower rates.control_hz "
                        "or rates.substeps, or raise the bound with --max-work N");
  }
  // Every tick's log row and reference sample are held in memory for the whole run.
  const double per_tick =
      8.0 * (static_cast<double>(RecordChannels(dof).size()) + 1.0 + 3.0 * dof + 7.0);
  const double bytes = ticks * per_tick;
  const double limit = MemoryLimitBytes();
  if (bytes > 0.5 * limit) {
    throw ScenarioError(file + ": fields 'duration_s', 'rates.control_hz': the run's " + G(ticks) +
                        " ticks (duration_s " + G(s.duration_s) + " s x rates.control_hz " +
                        G(s.rates.control_hz) + ") need " + G(bytes / 1e9) +
                        " GB for the log and the reference, more than half of the " +
                        G(limit / 1e9) +
                        " GB this process may use; shorten duration_s or lower "
                        "rates.control_hz");
  }
}

}  // namespace armlab::sim
