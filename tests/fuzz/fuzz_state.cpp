// State files (app/lab/session_state.h, `armlab run --from-state`): every input is refused
// with a ScenarioError or gives a state of the right shape holding finite numbers only (an
// unsettled event's settling time aside). Each input is tried as it is (the checksum almost
// always refuses it) and with its trailing CRC-32 made right, so that the parser behind the
// checksum is fuzzed too.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "app/lab/session_state.h"
#include "engine/model/input_file.h"
#include "with_crc.h"

namespace {

bool Finite(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

void Check(const std::string& bytes) {
  armlab::sim::StateIdentity id;
  armlab::sim::SessionState s;
  try {
    armlab::sim::ParseStateFile(bytes, "fuzz.bin", &id, &s);
  } catch (const armlab::sim::ScenarioError&) {
    return;
  }
  const int n = s.dof;
  if (n < 1 || n > armlab::sim::kMaxSessionJoints || !(s.dt > 0) || s.tick != id.tick) std::abort();
  if (!Finite(s.plant) || !Finite(s.controller_state) || !Finite(s.event_samples)) std::abort();
  if (s.sample.q.size() != n || !s.sample.q.allFinite() || !s.sample.tau.allFinite()) std::abort();
  if (s.metrics.joint_rms_rad.size() != n || !std::isfinite(s.metrics.sim_time_s)) std::abort();
  if (s.event_samples.size() != 3 * s.events.samples || s.event_list.size() != s.events.events)
    std::abort();
  for (const auto& e : s.event_list) {
    if (!std::isfinite(e.peak_deviation_m) || !std::isfinite(e.t_s)) std::abort();
  }
  if (s.inject_tau.size() != 0 && s.inject_tau.size() != n) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  armlab::fuzz::AsIsAndWithCrc(data, size, Check);
  return 0;
}
