// Soak: LinkSession on the in-process board emulator (a real pseudo-terminal), faults off, for
// ARMLAB_SOAK_SECONDS (default 60): the first half in execute mode (a periodic trajectory that
// never ends), the second half in monitor mode (read only). Checks that the process's memory
// stays flat (RSS from /proc/self/statm after a warm-up and at the end), that the event list
// does not grow (no event in a steady window but a missed reply, the emulator's frame log within
// its bound while its audit counts every frame), that the ticks got their replies and that the
// round-trip times stay put (the p99 of the last third against the first third's). Its own
// figures take fixed memory (histograms of the round trips), so its RSS is the link's. It prints
// one line per window and a summary.
//
// A loaded host (the pty's data goes through a kernel worker at normal priority, whatever the
// link's and the emulator's SCHED_FIFO) can hold a reply past the 18 ms window: a missed reply,
// and two in a row trip the watchdog, which is the watchdog doing its job. The soak counts
// those, clears such an alarm and resumes (a window with a recovery is not steady), and fails
// only past 2 % of ticks missed (0.5-0.7 % at a load of 10 on 2 cores) or on any other alarm. For a
// night: ARMLAB_SOAK_SECONDS=28800 nice build/release/tests/link/link_soak_tests
// (ARMLAB_SOAK_SOCKET_PAIR=1: over the emulator's socket pair, the window's transport)
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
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
constexpr double kWarmUp = 6.0;             // s before the first RSS sample
constexpr std::size_t kEmuLogFrames = 256;  // full within the warm-up (5.1 s at 50 Hz)
constexpr long kRssSlackKiB = 256;          // a leak of 150 B per tick shows in 60 s
const RealJoints kHome = EmulatorConfig{}.initial_pose;

double SoakSeconds() {
  const char* text = std::getenv("ARMLAB_SOAK_SECONDS");
  if (text == nullptr || *text == '\0') return 60.0;
  char* end = nullptr;
  const double s = std::strtod(text, &end);
  if (end == text || *end != '\0' || !(s >= 4.0 * kWarmUp && s <= 1e6)) {
    ADD_FAILURE() << "ARMLAB_SOAK_SECONDS=" << text << ": expected seconds in " << 4.0 * kWarmUp
                  << "..1e6";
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

// Round trips in 10 us bins up to 20 ms (fixed memory, whatever the run's length).
struct RttHistogram {
  static constexpr int kBins = 2000;
  static constexpr double kBin = 1e-5;
  std::array<std::uint64_t, kBins + 1> n{};
  std::uint64_t count = 0;
  double max = 0.0;
  void Add(double s) {
    ++n[static_cast<std::size_t>(std::clamp(static_cast<int>(s / kBin), 0, kBins))];
    ++count;
    max = std::max(max, s);
  }
  double Percentile(double p) const {  // the upper edge of the bin; -1 when empty
    if (count == 0) return -1.0;
    const auto want = static_cast<std::uint64_t>(std::ceil(p * static_cast<double>(count)));
    std::uint64_t acc = 0;
    for (int i = 0; i <= kBins; ++i) {
      acc += n[static_cast<std::size_t>(i)];
      if (acc >= want) return i == kBins ? max : std::min(max, (i + 1) * kBin);
    }
    return max;
  }
};

struct Window {
  const char* mode = "";
  double t0 = 0.0, t1 = 0.0;
  std::uint64_t replies = 0;
  double p50 = 0.0, p99 = 0.0;
  std::uint64_t misses = 0;
  std::size_t events = 0;  // other than missed replies
  bool steady = true;      // no mode change, no recovery inside: no event expected
  long rss_kib = 0;
};

class Soak {
 public:
  explicit Soak(double seconds) : seconds_(seconds) {
    window_s_ = std::min(60.0, std::max(5.0, seconds / 6.0));
    windows_.reserve(static_cast<std::size_t>(seconds / window_s_) + 8);
    // The drain buffer at the session's ring size and resident from the start: a drain after a
    // stall of this thread is larger, and must not count as the link's growth.
    samples_.resize(16384);
    samples_.clear();
    events_.reserve(1024);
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

  // A watchdog alarm (a host stall): clear it and carry on in the same mode. A stall may
  // last and raise it again while it is cleared: a few tries, 0.2 s apart.
  bool Recover(LinkSession& s, const LinkSnapshot& snap, const char* mode) {
    if (snap.alarm_reason.find("watchdog") == std::string::npos) return false;
    ++stall_alarms_;
    windows_.back().steady = false;
    unsteady_next_ = true;  // the alarm's and the recovery's events may come with the next drain
    std::string why;
    for (int attempt = 0; attempt < 10; ++attempt) {
      if (attempt > 0) std::this_thread::sleep_for(std::chrono::milliseconds(200));
      if (!s.ClearAlarm(&why)) continue;
      if (std::strcmp(mode, "execute") != 0) return true;
      s.SetRealTrajectory(Circles());
      if (s.Enable(&why) && s.StartExecute(&why)) return true;
    }
    std::printf("soak: recovery from a watchdog alarm failed: %s\n", why.c_str());
    return false;
  }

  void Collect(LinkSession& s, const char* mode) {
    samples_.clear();
    events_.clear();
    s.DrainSamples(&samples_);
    s.DrainEvents(&events_);
    const double t = Elapsed();
    if (windows_.empty() || t >= windows_.back().t0 + window_s_ ||
        std::strcmp(windows_.back().mode, mode) != 0) {
      if (!windows_.empty()) Close(s, t);
      Window w;
      w.mode = mode;
      w.t0 = t;
      w.steady = windows_.empty() || std::strcmp(windows_.back().mode, mode) == 0;
      current_ = RttHistogram{};
      misses_at_open_ = s.Snapshot().stats.misses;
      windows_.push_back(std::move(w));
    }
    Window& w = windows_.back();
    if (unsteady_next_) w.steady = false;
    unsteady_next_ = false;
    // Which third of its mode (each mode runs half the time): the first, the last or neither.
    const double mode_t0 = std::strcmp(mode, "execute") == 0 ? 0.0 : 0.5 * seconds_;
    const double f = (w.t0 - mode_t0) / (0.5 * seconds_);
    RttHistogram* third = f < 1.0 / 3.0    ? &thirds_[Mode(mode)][0]
                          : f >= 2.0 / 3.0 ? &thirds_[Mode(mode)][1]
                                           : nullptr;
    for (const LinkSample& x : samples_) {
      if (x.rtt_s < 0.0) continue;
      current_.Add(x.rtt_s);
      all_.Add(x.rtt_s);
      if (third) third->Add(x.rtt_s);
    }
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
    w.replies = current_.count;
    w.p50 = current_.Percentile(0.5);
    w.p99 = current_.Percentile(0.99);
    std::printf(
        "soak: %-7s %8.1f-%8.1f s: %6zu replies, %llu missed, rtt median %.3f ms p99 %.3f ms, "
        "%zu events, RSS %ld KiB\n",
        w.mode, w.t0, w.t1, static_cast<std::size_t>(w.replies),
        static_cast<unsigned long long>(w.misses), 1e3 * w.p50, 1e3 * w.p99, w.events, w.rss_kib);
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
  RttHistogram current_, all_;
  RttHistogram thirds_[2][2];  // [execute, monitor][first third, last third]
  static int Mode(const char* mode) { return std::strcmp(mode, "execute") == 0 ? 0 : 1; }
};

// Stable round trips, the last third of a mode against its first third: the median within
// twice plus 0.2 ms (a trend, a queue or a list that grows, moves it), the p99 within twice plus
// 1 ms or else under half the reply window (a loaded host's stalls move the p99 by milliseconds
// from one minute to the next; a reply later than the window is a miss, counted apart).
void ExpectStableRoundTrips(const RttHistogram& first, const RttHistogram& last, const char* mode) {
  ASSERT_GT(first.count, 50u) << mode;
  ASSERT_GT(last.count, 50u) << mode;
  const double p50_first = first.Percentile(0.5), p50_last = last.Percentile(0.5);
  const double p99_first = first.Percentile(0.99), p99_last = last.Percentile(0.99);
  std::printf(
      "soak: %s rtt first third median %.3f ms p99 %.3f ms, last third median %.3f ms p99 "
      "%.3f ms\n",
      mode, 1e3 * p50_first, 1e3 * p99_first, 1e3 * p50_last, 1e3 * p99_last);
  EXPECT_LE(p50_last, 2.0 * p50_first + 0.2e-3) << mode;
  EXPECT_LE(p99_last, std::max(2.0 * p99_first + 1e-3, 0.5 * 0.9 / kRate)) << mode;
}

TEST(LinkSoak, ExecuteThenMonitorKeepsMemoryEventsAndRoundTripsFlat) {
  const double seconds = SoakSeconds();
  ASSERT_GT(seconds, 0.0);
  LinkConfig config;
  config.device = "emu";
  config.rate_hz = kRate;
  config.emu_log_frames = kEmuLogFrames;
  // ARMLAB_SOAK_SOCKET_PAIR=1: the emulator on its socket pair (the window's), else its pty.
  const char* pair = std::getenv("ARMLAB_SOAK_SOCKET_PAIR");
  config.emu_socket_pair = pair && std::string(pair) == "1";
  Soak soak(seconds);
  LinkSession s;
  s.Connect(config);
  s.SetMode(LinkMode::kExecute);
  s.SetRealTrajectory(Circles());
  std::string why;
  ASSERT_TRUE(s.Enable(&why)) << why;
  ASSERT_TRUE(s.StartExecute(&why)) << why;
  std::printf("soak: %.0f s at %.0f Hz, faults off: execute %.0f s, then monitor\n", seconds, kRate,
              0.5 * seconds);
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

  std::size_t steady_events = 0;
  for (const Window& w : soak.windows_) {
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
      1e3 * soak.all_.Percentile(0.5), 1e3 * soak.all_.Percentile(0.99), 1e3 * soak.all_.max,
      steady_events, received, kept, audit.ok() ? "ok" : audit.first_violation.c_str());

  EXPECT_TRUE(monitor_ok) << snap.alarm_reason;
  EXPECT_EQ(snap.state, LinkState::kConnected);
  // Every tick ran and (but for host stalls) got its reply.
  EXPECT_GE(static_cast<double>(snap.stats.ticks), 0.97 * kRate * seconds);
  EXPECT_LE(snap.stats.misses, snap.stats.ticks / 50);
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
  ExpectStableRoundTrips(soak.thirds_[0][0], soak.thirds_[0][1], "execute");
  ExpectStableRoundTrips(soak.thirds_[1][0], soak.thirds_[1][1], "monitor");
  s.Disconnect();
}

}  // namespace
}  // namespace armlab::link
