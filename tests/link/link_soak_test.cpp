// Soak: LinkSession on the in-process board emulator (a real pseudo-terminal), faults off, for
// ARMLAB_SOAK_SECONDS (default 60): the first half in execute mode (a periodic trajectory that
// never ends), the second half in monitor mode (read only). Checks that the process's memory
// stays flat (RSS from /proc/self/statm after a warm-up and at the end), that the event list
// does not grow (no event in a steady window but a missed reply, the emulator's frame log within
// its bound while its audit counts every frame), that the ticks got their replies and that the
// round-trip times stay put (the p99 of the last third against the first third's). It prints
// one line per window and a summary.
//
// A loaded host (the pty's data goes through a kernel worker at normal priority, whatever the
// link's and the emulator's SCHED_FIFO) can hold a reply past the 18 ms window: a missed reply,
// and two in a row trip the watchdog, which is the watchdog doing its job. The soak counts
// those, clears such an alarm and resumes (a window with a recovery is not steady), and fails
// only past 0.5 % of ticks missed or on any other alarm. For a night: ARMLAB_SOAK_SECONDS=28800 nice build/release/tests/link/link_soak_tests
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "engine/link/emulator.h"
#include "engine/link/link_session.h"

namespace armlab::link {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRate = 50.0;
constexpr double kWarmUp = 6.0;            // s before the first RSS sample
constexpr std::size_t kEmuLogFrames = 256;  // full within the warm-up (5.1 s at 50 Hz)
constexpr long kRssSlackKiB = 256;          // a leak of 150 B per tick shows in 60 s
const RealJoints kHome = EmulatorConfig{}.initial_pose;

double SoakSeconds() {
  const char* text = std::getenv("ARMLAB_SOAK_SECONDS");
  if (text == nullptr || *text == '\0') return 60.0;
  char* end = nullptr;
  const double s = std::strtod(text, &end);
  if (end == text || *end != '\0' || !(s >= 4.0 * kWarmUp && s <= 1e6)) {
    ADD_FAILURE() << "ARMLAB_SOAK_SECONDS=" << text << ": expected seconds in "
                  << 4.0 * kWarmUp << "..1e6";
    return -1.0;
  }
  return s;
}

long RssKiB() {
  std::ifstream statm("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  statm >> pages_total >> pages_resident;
  return pages_resident * (sysconf(_SC_PAGESIZE) / 1024);
}

// Joint pairs trace circles of 0.05 rad (at most a third of any velocity limit) around the
// emulator's home pose, period 2 s, for ever.
RealTrajectory Circles() {
  return [](double t, RealJoints* q) {
    *q = kHome;
    const double w = kPi;
    for (int j = 0; j < 6; ++j) {
      const double room = std::min(kRealUpper[j] - kHome[j], kHome[j] - kRealLower[j]);
      const double a = std::min({kRealVelocity[j] / (3.0 * w), 0.05, 0.4 * room});
      (*q)[j] += (j % 2 == 0) ? a * std::sin(w * t) : a * (std::cos(w * t) - 1.0);
    }
    return true;
  };
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return -1.0;
  const std::size_t k =
      std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))) -
                                 (p > 0.0 ? 1 : 0));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

struct Window {
  const char* mode = "";
  double t0 = 0.0, t1 = 0.0;
  std::vector<double> rtt;
  std::uint64_t misses = 0;
  std::size_t events = 0;  // other than missed replies
  bool steady = true;      // no mode change, no recovery inside: no event expected
  long rss_kib = 0;
};

class Soak {
 public:
  explicit Soak(double seconds) : seconds_(seconds) {
    window_s_ = std::min(60.0, std::max(5.0, seconds / 6.0));
  }

  // Drains samples and events into the current window until `until` s since the start.
  // Returns false on an alarm that is not a host stall's watchdog (or a failed recovery).
  bool RunUntil(LinkSession& s, double until, const char* mode) {
    while (Elapsed() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      Collect(s, mode);
      const LinkSnapshot snap = s.Snapshot();
      if (snap.state == LinkState::kHungUp) return false;
      if (snap.alarm && !Recover(s, snap, mode)) return false;
      if (rss_start_kib_ == 0 && Elapsed() >= kWarmUp) rss_start_kib_ = RssKiB();
    }
    return true;
  }

  // A watchdog alarm (a host stall): clear it and carry on in the same mode.
  bool Recover(LinkSession& s, const LinkSnapshot& snap, const char* mode) {
    if (snap.alarm_reason.find("watchdog") == std::string::npos) return false;
    ++stall_alarms_;
    windows_.back().steady = false;
    unsteady_next_ = true;  // the alarm's and the recovery's events may come with the next drain
    std::string why;
    if (!s.ClearAlarm(&why)) return false;
    if (std::strcmp(mode, "execute") != 0) return true;
    s.SetRealTrajectory(Circles());
    return s.Enable(&why) && s.StartExecute(&why);
  }

  void Collect(LinkSession& s, const char* mode) {
    samples_.clear();
    events_.clear();
    s.DrainSamples(&samples_);
    s.DrainEvents(&events_);
    const double t = Elapsed();
    if (windows_.empty() || t >= windows_.back().t0 + window_s_ || std::strcmp(windows_.back().mode, mode) != 0) {
      if (!windows_.empty()) Close(s, t);
      Window w;
      w.mode = mode;
      w.t0 = t;
      w.steady = windows_.empty() || std::strcmp(windows_.back().mode, mode) == 0;
      w.rtt.reserve(static_cast<std::size_t>(kRate * window_s_ * 1.2));
      misses_at_open_ = s.Snapshot().stats.misses;
      windows_.push_back(std::move(w));
    }
    Window& w = windows_.back();
    if (unsteady_next_) w.steady = false;
    unsteady_next_ = false;
    for (const LinkSample& x : samples_)
      if (x.rtt_s >= 0.0) w.rtt.push_back(x.rtt_s);
    for (const LinkEvent& e : events_) {
      std::printf("soak: event [%9.3f s] %s\n", e.time_s, e.text.c_str());
      w.events += e.text.rfind("missed reply", 0) != 0;  // a miss is counted as a miss
    }
  }

  void Close(LinkSession& s, double t) {
    Window& w = windows_.back();
    w.t1 = t;
    w.misses = s.Snapshot().stats.misses - misses_at_open_;
    w.rss_kib = RssKiB();
    std::printf(
        "soak: %-7s %8.1f-%8.1f s: %6zu replies, %llu missed, rtt median %.3f ms p99 %.3f ms, "
        "%zu events, RSS %ld KiB\n",
        w.mode, w.t0, w.t1, w.rtt.size(), static_cast<unsigned long long>(w.misses),
        1e3 * Percentile(w.rtt, 0.5), 1e3 * Percentile(w.rtt, 0.99), w.events, w.rss_kib);
    std::fflush(stdout);
  }

  double Elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

  double seconds_, window_s_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::vector<LinkSample> samples_;
  std::vector<LinkEvent> events_;
  std::vector<Window> windows_;
  std::uint64_t misses_at_open_ = 0;
  long rss_start_kib_ = 0;
  int stall_alarms_ = 0;
  bool unsteady_next_ = false;
};

// Stable round trips: the p99 of the last third of a mode's windows within twice that of the
// first third plus 1 ms of scheduling noise (a trend, a queue that grows, shows there).
void ExpectStableRoundTrips(const std::vector<Window>& windows, const char* mode) {
  std::vector<double> first, last;
  const std::size_t n = windows.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (3 * i < n) first.insert(first.end(), windows[i].rtt.begin(), windows[i].rtt.end());
    if (3 * i >= 2 * n) last.insert(last.end(), windows[i].rtt.begin(), windows[i].rtt.end());
  }
  ASSERT_GT(first.size(), 50u) << mode;
  ASSERT_GT(last.size(), 50u) << mode;
  const double p99_first = Percentile(first, 0.99), p99_last = Percentile(last, 0.99);
  std::printf("soak: %s rtt p99 first third %.3f ms, last third %.3f ms\n", mode, 1e3 * p99_first,
              1e3 * p99_last);
  EXPECT_LE(p99_last, 2.0 * p99_first + 1e-3) << mode;
}

TEST(LinkSoak, ExecuteThenMonitorKeepsMemoryEventsAndRoundTripsFlat) {
  const double seconds = SoakSeconds();
  ASSERT_GT(seconds, 0.0);
  LinkConfig config;
  config.device = "emu";
  config.rate_hz = kRate;
  config.emu_log_frames = kEmuLogFrames;
  Soak soak(seconds);
  LinkSession s;
  s.Connect(config);
  s.SetMode(LinkMode::kExecute);
  s.SetRealTrajectory(Circles());
  std::string why;
  ASSERT_TRUE(s.Enable(&why)) << why;
  ASSERT_TRUE(s.StartExecute(&why)) << why;
  std::printf("soak: %.0f s at %.0f Hz, faults off: execute %.0f s, then monitor\n", seconds,
              kRate, 0.5 * seconds);
  const bool execute_ok = soak.RunUntil(s, 0.5 * seconds, "execute");
  LinkSnapshot snap = s.Snapshot();
  ASSERT_TRUE(execute_ok) << snap.alarm_reason;
  ASSERT_FALSE(snap.alarm) << snap.alarm_reason;
  EXPECT_EQ(snap.state, LinkState::kEnabled);
  EXPECT_TRUE(snap.execute_phase == ExecutePhase::kRunning ||
              (soak.stall_alarms_ > 0 && snap.execute_phase == ExecutePhase::kApproach));
  s.Disable();
  s.SetMode(LinkMode::kMonitor);
  const bool monitor_ok = soak.RunUntil(s, seconds, "monitor");
  soak.Collect(s, "monitor");
  soak.Close(s, soak.Elapsed());
  const long rss_end_kib = RssKiB();
  snap = s.Snapshot();
  BoardEmulator& emu = *s.Emulator();
  const std::size_t kept = emu.Log().size();
  const std::size_t received = emu.FramesReceived();
  const EmulatorAudit audit = emu.Audit();

  std::vector<double> all_rtt;
  std::size_t steady_events = 0;
  for (const Window& w : soak.windows_) {
    all_rtt.insert(all_rtt.end(), w.rtt.begin(), w.rtt.end());
    if (w.steady && &w != &soak.windows_.front()) steady_events += w.events;
  }
  std::printf(
      "soak: RSS start %ld KiB (at %.0f s), end %ld KiB (%+ld KiB); %llu ticks, %llu replies, "
      "%llu missed, %llu overruns, %d watchdog alarms cleared (host stalls); rtt median %.3f ms, "
      "p99 %.3f ms, max %.3f ms; %zu events in steady windows; emulator: %zu frames received, "
      "%zu kept, audit %s\n",
      soak.rss_start_kib_, kWarmUp, rss_end_kib, rss_end_kib - soak.rss_start_kib_,
      static_cast<unsigned long long>(snap.stats.ticks),
      static_cast<unsigned long long>(snap.stats.replies),
      static_cast<unsigned long long>(snap.stats.misses),
      static_cast<unsigned long long>(snap.stats.overruns), soak.stall_alarms_,
      1e3 * Percentile(all_rtt, 0.5),
      1e3 * Percentile(all_rtt, 0.99), 1e3 * Percentile(all_rtt, 1.0), steady_events, received,
      kept, audit.ok() ? "ok" : audit.first_violation.c_str());

  EXPECT_TRUE(monitor_ok) << snap.alarm_reason;
  EXPECT_EQ(snap.state, LinkState::kConnected);
  // Every tick ran and (but for host stalls) got its reply.
  EXPECT_GE(static_cast<double>(snap.stats.ticks), 0.97 * kRate * seconds);
  EXPECT_LE(snap.stats.misses, snap.stats.ticks / 200);
  EXPECT_EQ(snap.stats.replies + snap.stats.misses, snap.stats.ticks);
  // Memory flat after the warm-up; no event once a mode runs; the frame log bounded while the
  // audit saw every frame (the handshake's frames too).
  ASSERT_GT(soak.rss_start_kib_, 0);
  EXPECT_LE(rss_end_kib - soak.rss_start_kib_, kRssSlackKiB);
  EXPECT_EQ(steady_events, 0u);
  EXPECT_EQ(kept, kEmuLogFrames);
  EXPECT_EQ(audit.frames, received);
  EXPECT_GE(received, snap.stats.ticks);
  EXPECT_TRUE(audit.ok()) << audit.first_violation;
  EXPECT_GT(audit.motion_commands, static_cast<std::size_t>(0.4 * kRate * seconds));
  std::vector<Window> execute, monitor;
  for (const Window& w : soak.windows_)
    (std::string(w.mode) == "execute" ? execute : monitor).push_back(w);
  ExpectStableRoundTrips(execute, "execute");
  ExpectStableRoundTrips(monitor, "monitor");
  s.Disconnect();
}

}  // namespace
}  // namespace armlab::link
