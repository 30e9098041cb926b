// LinkSession against the board emulator over real pseudo-terminals.
#include "engine/link/link_session.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "engine/link/emulator.h"
#include "engine/link/serial_port.h"
#include "engine/model/r7_mapping.h"
#include "tests/common/robot_contract.h"

namespace armlab::link {
namespace {

constexpr double kPi = 3.14159265358979323846;
// The default link rate: a 18 ms reply window tolerates the scheduling delays of a loaded CI
// host better than 100 Hz (9 ms) would, at the same test duration.
constexpr double kRate = 50.0;
// A host stall longer than two link periods (possible on a loaded 2-core CI machine) makes the
// watchdog fire before any fault: that is the watchdog doing its job, not a link bug. Tests
// that need a clean run retry up to this many times when it happens, and say so.
constexpr int kStallRetries = 3;
const RealJoints kHome = EmulatorConfig{}.initial_pose;

DhJoints ToDh(const RealJoints& q) {
  Eigen::Matrix<double, 6, 1> r;
  for (int j = 0; j < 6; ++j) r[j] = q[j];
  return R7Mapping::Fitted().ToDh(r);
}

RealJoints ToReal(const DhJoints& q) {
  const Eigen::Matrix<double, 6, 1> r = R7Mapping::Fitted().ToReal(q);
  RealJoints out = kHome;
  for (int j = 0; j < 6; ++j) out[j] = r[j];
  return out;
}

// A spiral-like joint trajectory around the emulator's home pose: joint pairs trace circles of
// growing radius at 0.5 Hz, at most half of each velocity limit, within the joint limits
// (a joint spans at most [home - 2a, home + 2a]).
RealJoints Spiral(double t, double duration) {
  RealJoints q = kHome;
  const double w = kPi;  // rad/s
  const double grow = std::min(1.0, t / duration);
  for (int j = 0; j < 6; ++j) {
    const double room = std::min(kRealUpper[j] - kHome[j], kHome[j] - kRealLower[j]);
    const double a = std::min({0.5 * kRealVelocity[j] / w, 0.05, 0.5 * room}) * grow;
    q[j] += (j % 2 == 0) ? a * std::sin(w * t) : a * (std::cos(w * t) - 1.0);
  }
  return q;
}

DesiredTrajectory SpiralTrajectory(double duration) {
  return [duration](double t, DhJoints* q_d) {
    if (t > duration) return false;
    *q_d = ToDh(Spiral(t, duration));
    return true;
  };
}

template <class Pred>
bool WaitFor(LinkSession& s, Pred pred, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::milliseconds(static_cast<int>(timeout_s * 1000));
  while (std::chrono::steady_clock::now() < end) {
    if (pred(s.Snapshot())) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return pred(s.Snapshot());
}

// socket_pair: the in-process emulator on a socket pair (the window's emulated robot), else
// on a pty.
LinkConfig EmuConfig(const std::string& faults = "", bool socket_pair = false) {
  LinkConfig c;
  c.device = "emu";
  c.rate_hz = kRate;
  c.emu_faults = faults;
  c.emu_socket_pair = socket_pair;
  return c;
}

// The same session over the emulator's two transports: a pty (`armlab link --device emu`, any
// serial client) and a socket pair (the window's emulated robot).
class LinkTransport : public ::testing::TestWithParam<bool> {};

TEST_P(LinkTransport, EndToEndSpiral) {
  const bool socket_pair = GetParam();
  for (int attempt = 1; attempt <= kStallRetries; ++attempt) {
    LinkSession s;
    s.Connect(EmuConfig("", socket_pair));
    LinkSnapshot snap = s.Snapshot();
    EXPECT_EQ(snap.state, LinkState::kConnected);
    EXPECT_EQ(snap.board_version, "EMU 1.0");
    if (socket_pair) {
      EXPECT_EQ(snap.device, "emu (socket pair)");
    } else {
      EXPECT_EQ(snap.device.rfind("/dev/pts/", 0), 0u) << snap.device;
    }
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(snap.q_measured_real[j], kHome[j], 2e-3);

    s.SetMode(LinkMode::kExecute);
    s.SetTrajectory(SpiralTrajectory(2.0));
    std::string why;
    EXPECT_FALSE(s.StartExecute(&why));  // not enabled yet
    ASSERT_TRUE(s.Enable(&why)) << why;
    ASSERT_TRUE(s.StartExecute(&why)) << why;
    ASSERT_TRUE(WaitFor(
        s, [](const LinkSnapshot& x) { return x.execute_phase == ExecutePhase::kDone || x.alarm; },
        10.0));
    snap = s.Snapshot();
    if (snap.alarm && snap.alarm_reason.find("watchdog") != std::string::npos &&
        attempt < kStallRetries) {
      std::cerr << "note: spurious watchdog alarm (host stall), retrying: " << snap.alarm_reason
                << "\n";
      continue;
    }
    ASSERT_FALSE(snap.alarm) << snap.alarm_reason;
    std::vector<LinkSample> samples;
    s.DrainSamples(&samples);
    s.Disconnect();
    EXPECT_FALSE(s.Emulator()->ServoOn());  // servo off on disconnect

    // Measured (decoded from the emulator's replies) against desired. A 0x14 reply carries the
    // pose reached under the previous command, so the measured sample k follows q_d(t_{k-1}).
    int running = 0;
    double sq = 0.0, worst = 0.0, worst_raw = 0.0;
    for (std::size_t k = 1; k < samples.size(); ++k) {
      if (samples[k].execute_time_s < 0.0 || samples[k - 1].execute_time_s < 0.0) continue;
      ++running;
      const RealJoints meas = ToReal(samples[k].q_measured);
      const RealJoints prev = Spiral(samples[k - 1].execute_time_s, 2.0);
      const RealJoints now = Spiral(samples[k].execute_time_s, 2.0);
      for (int j = 0; j < 6; ++j) {
        const double e = meas[j] - prev[j];
        sq += e * e;
        worst = std::max(worst, std::abs(e));
        worst_raw = std::max(worst_raw, std::abs(meas[j] - now[j]));
      }
    }
    ASSERT_GT(running, 90);  // 2 s at 50 Hz
    const double rms = std::sqrt(sq / (6.0 * running));
    EXPECT_LT(rms, 2e-3) << "one-tick-lag RMS error";
    EXPECT_LT(worst, 1e-2);
    // Unshifted: bounded by one period of motion at half the velocity limits (+ quantisation).
    EXPECT_LT(worst_raw, 0.5 * 1.3 / kRate + 1e-2);

    const EmulatorAudit audit = s.Emulator()->Audit();
    EXPECT_TRUE(audit.ok()) << audit.first_violation;
    EXPECT_GT(audit.motion_commands, 90u);
    EXPECT_LE(audit.max_speed_ratio, 1.0 + 1e-9 + 2e-3 / (0.4 * 0.01));
    return;
  }
}

// True when a watchdog alarm from a host stall spoiled this attempt (see kStallRetries).
bool Stalled(LinkSession& s, int attempt) {
  const LinkSnapshot x = s.Snapshot();
  if (attempt < kStallRetries && x.alarm && x.alarm_reason.find("watchdog") != std::string::npos) {
    std::cerr << "note: spurious watchdog alarm (host stall), retrying: " << x.alarm_reason << "\n";
    return true;
  }
  return false;
}

TEST(LinkSession, NoMotionBeforeEnableThenClampedRateLimitedAndFinite) {
  for (int attempt = 1; attempt <= kStallRetries; ++attempt) {
    LinkSession s;
    s.Connect(EmuConfig());
    s.SetMode(LinkMode::kMirror);
    // A target far outside the joint limits, before enabling: nothing may move.
    RealJoints far = kHome;
    far[kShoulderP] = 2.5;
    far[kElbow] = 1.0;
    far[kWristP] = -0.6;
    s.SetDesired(ToDh(far));
    const std::uint64_t t0 = s.Snapshot().stats.ticks;
    ASSERT_TRUE(WaitFor(
        s, [t0](const LinkSnapshot& x) { return x.stats.ticks > t0 + 10; }, 2.0));
    EXPECT_EQ(s.Emulator()->Audit().motion_commands, 0u);
    std::string why;
    if (!s.Enable(&why)) {
      if (Stalled(s, attempt)) continue;
      FAIL() << why;
    }
    // Wait until the arm sits on the (clamped) limits.
    if (!WaitFor(
            s,
            [](const LinkSnapshot& x) {
              return std::abs(x.q_measured_real[kShoulderP] - kRealUpper[kShoulderP]) < 3e-3 &&
                     std::abs(x.q_measured_real[kElbow] - kRealUpper[kElbow]) < 3e-3;
            },
            5.0)) {
      if (Stalled(s, attempt)) continue;
      FAIL() << "never reached the limits: " << s.Snapshot().q_measured_real[kShoulderP];
    }
    // NaN and Inf targets are ignored (the arm holds).
    DhJoints bad = ToDh(kHome);
    bad[2] = std::nan("");
    s.SetDesired(bad);
    bad[2] = INFINITY;
    s.SetDesired(bad);
    const std::uint64_t t1 = s.Snapshot().stats.ticks;
    ASSERT_TRUE(WaitFor(
        s, [t1](const LinkSnapshot& x) { return x.stats.ticks > t1 + 5; }, 2.0));
    if (Stalled(s, attempt)) continue;
    EXPECT_FALSE(s.Snapshot().alarm) << s.Snapshot().alarm_reason;
    // Then back home: a 1+ rad move, rate limited.
    s.SetDesired(ToDh(kHome));
    if (!WaitFor(
            s,
            [](const LinkSnapshot& x) {
              return std::abs(x.q_measured_real[kShoulderP] - kHome[kShoulderP]) < 3e-3;
            },
            5.0)) {
      if (Stalled(s, attempt)) continue;
      FAIL() << "never came back home";
    }
    std::vector<LinkEvent> events;
    s.DrainEvents(&events);
    bool saw_non_finite = false;
    for (const LinkEvent& e : events)
      saw_non_finite |= e.text.find("non-finite") != std::string::npos;
    EXPECT_TRUE(saw_non_finite);
    s.Disable();
    EXPECT_FALSE(s.Emulator()->ServoOn());
    const EmulatorAudit audit = s.Emulator()->Audit();
    EXPECT_TRUE(audit.ok()) << audit.first_violation;
    EXPECT_GT(audit.motion_commands, 50u);
    // The rate limiter was active (steps close to the limit) yet never above it.
    EXPECT_GT(audit.max_speed_ratio, 0.9);
    return;
  }
}

INSTANTIATE_TEST_SUITE_P(Emulator, LinkTransport, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& p) {
                           return p.param ? std::string("SocketPair") : std::string("Pty");
                         });

struct FaultCase {
  const char* spec;
  const char* expect;  // in the alarm reason
  bool watchdog;       // detected by the watchdog (else by the status word / hang-up)
  int hangup = 0;
  bool socket_pair = false;  // over the emulator's socket pair instead of its pty
};

void PrintTo(const FaultCase& c, std::ostream* os) {
  *os << c.spec << (c.socket_pair ? " (socket pair)" : "");
}

class LinkFaults : public ::testing::TestWithParam<FaultCase> {};

TEST_P(LinkFaults, DetectedWithinTwoPeriodsStreamingStoppedClearMessage) {
  const FaultCase& fc = GetParam();
  const FaultKind kind = ParseFaultSpec(fc.spec).at(0).kind;
  for (int attempt = 1; attempt <= kStallRetries; ++attempt) {
    LinkSession s;
    s.Connect(EmuConfig(fc.spec, fc.socket_pair));
    s.SetMode(LinkMode::kExecute);
    s.SetTrajectory(SpiralTrajectory(3.0));
    std::string why;
    ASSERT_TRUE(s.Enable(&why)) << why;
    ASSERT_TRUE(s.StartExecute(&why)) << why;
    ASSERT_TRUE(WaitFor(
        s, [](const LinkSnapshot& x) { return x.alarm; }, 5.0))
        << "fault " << fc.spec << " not detected";
    const LinkSnapshot snap = s.Snapshot();
    if (s.Emulator()->FaultOnset(kind) < 0.0 && attempt < kStallRetries) {
      std::cerr << "note: alarm before the fault (host stall), retrying: " << snap.alarm_reason
                << "\n";
      continue;
    }
    EXPECT_NE(snap.alarm_reason.find(fc.expect), std::string::npos)
        << fc.spec << ": " << snap.alarm_reason;
    EXPECT_NE(snap.execute_phase, ExecutePhase::kRunning);
    // Within 2 link periods, counted in link ticks.
    ASSERT_GE(snap.stats.last_reply_tick, 0);
    // Watchdog: the tick after the first miss reads (0x41) to resynchronise, then alarms. Status
    // bits: the reply that carries them. Hang-up: the next read or write after it.
    EXPECT_LE(snap.stats.alarm_tick - snap.stats.last_reply_tick, fc.watchdog ? 2 : 2 * fc.hangup)
        << snap.alarm_reason;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // let more ticks pass
    s.Disconnect();

    BoardEmulator& emu = *s.Emulator();
    const std::vector<EmulatorFrame> log = emu.Log();
    if (fc.hangup) {  // the port is gone: nothing can arrive after the onset
      EXPECT_TRUE(emu.hung_up());
      EXPECT_GE(emu.FaultOnset(FaultKind::kHangUp), 0.4);
      EXPECT_EQ(snap.state, LinkState::kHungUp);
      EXPECT_GT(log.size(), 10u);
      EXPECT_TRUE(emu.Audit().ok()) << emu.Audit().first_violation;
      return;
    }
    // The first frame the fault affected, then: no motion command after it.
    std::size_t onset = log.size();
    for (std::size_t i = 0; i < log.size(); ++i)
      if (log[i].faults != 0) {
        onset = i;
        break;
      }
    ASSERT_LT(onset, log.size());
    std::size_t motion_after = 0;
    for (std::size_t i = onset + 1; i < log.size(); ++i) motion_after += log[i].motion;
    EXPECT_EQ(motion_after, 0u) << "streaming did not stop";
    EXPECT_GT(onset, 5u);  // the fault came while streaming
    const EmulatorAudit audit = emu.Audit();
    EXPECT_TRUE(audit.ok()) << audit.first_violation;
    return;
  }
}

std::string FaultCaseName(const ::testing::TestParamInfo<FaultCase>& p) {
  std::string n = p.param.spec;
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

INSTANTIATE_TEST_SUITE_P(
    Faults, LinkFaults,
    ::testing::Values(FaultCase{"no_reply@0.4", "no valid reply within 2 link periods", true},
                      FaultCase{"late_reply@0.4:0.05", "no valid reply", true},
                      FaultCase{"late_reply@0.4:0.03", "no valid reply", true},
                      FaultCase{"bad_checksum@0.4", "checksum mismatch", true},
                      FaultCase{"truncated@0.4", "truncated reply", true},
                      FaultCase{"estop@0.4", "emergency stop pressed", false},
                      FaultCase{"step_out@0.4", "step-out", false},
                      FaultCase{"temperature@0.4", "over-temperature", false},
                      FaultCase{"protective_stop@0.4", "protective stop", false},
                      FaultCase{"power@0.4", "power failure", false},
                      FaultCase{"hangup@0.4", "port hung up", false, 1}),
    FaultCaseName);
// The socket pair carries the same faults to the same alarms (the wire-level ones: silence,
// late, corrupt and cut replies, a status bit, the port going away).
INSTANTIATE_TEST_SUITE_P(
    FaultsOverASocketPair, LinkFaults,
    ::testing::Values(FaultCase{"no_reply@0.4", "no valid reply within 2 link periods", true, 0,
                                true},
                      FaultCase{"late_reply@0.4:0.05", "no valid reply", true, 0, true},
                      FaultCase{"bad_checksum@0.4", "checksum mismatch", true, 0, true},
                      FaultCase{"truncated@0.4", "truncated reply", true, 0, true},
                      FaultCase{"estop@0.4", "emergency stop pressed", false, 0, true},
                      FaultCase{"hangup@0.4", "port hung up", false, 1, true}),
    FaultCaseName);

TEST(LinkSession, HangUpEndsTheSessionAndReconnectWorks) {
  LinkSession s;
  s.Connect(EmuConfig("hangup@0.2"));
  ASSERT_TRUE(WaitFor(
      s, [](const LinkSnapshot& x) { return x.state == LinkState::kHungUp; }, 3.0));
  EXPECT_NE(s.Snapshot().alarm_reason.find("hung up"), std::string::npos);
  std::string why;
  EXPECT_FALSE(s.Enable(&why));
  s.Disconnect();
  s.Connect(EmuConfig());
  EXPECT_EQ(s.Snapshot().state, LinkState::kConnected);
  EXPECT_TRUE(s.Enable(&why)) << why;
}

TEST(LinkSession, GarbageIsResynchronisedWithoutAlarm) {
  for (int attempt = 1; attempt <= kStallRetries; ++attempt) {
    LinkSession s;
    s.Connect(EmuConfig("garbage@0"));
    s.SetMode(LinkMode::kMirror);
    s.SetDesired(ToDh(kHome));
    std::string why;
    if (!s.Enable(&why)) {
      if (Stalled(s, attempt)) continue;
      FAIL() << why;
    }
    const std::uint64_t t0 = s.Snapshot().stats.ticks;
    ASSERT_TRUE(WaitFor(
        s, [t0](const LinkSnapshot& x) { return x.stats.ticks > t0 + 30 || x.alarm; }, 3.0));
    if (Stalled(s, attempt)) continue;
    const LinkSnapshot snap = s.Snapshot();
    EXPECT_FALSE(snap.alarm) << snap.alarm_reason;
    // Every reply came behind 1..40 random bytes; all of them were found (a host stall may
    // cost a tick, which is not the parser's doing).
    EXPECT_GE(snap.stats.replies, 30u);
    EXPECT_LE(snap.stats.misses, snap.stats.ticks / 10);
    s.Disconnect();
    EXPECT_TRUE(s.Emulator()->Audit().ok());
    return;
  }
}

TEST(LinkSession, AlarmClearedWhenTheFaultIsGone) {
  LinkSession s;
  s.Connect(EmuConfig("estop@0+0.3"));
  ASSERT_TRUE(WaitFor(
      s, [](const LinkSnapshot& x) { return x.alarm; }, 2.0));
  std::string why;
  EXPECT_FALSE(s.Enable(&why));
  EXPECT_NE(why.find("emergency stop"), std::string::npos) << why;
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  ASSERT_TRUE(s.ClearAlarm(&why)) << why;
  EXPECT_TRUE(s.Enable(&why)) << why;
}

TEST(LinkSession, BoardThatDoesNotAnswerServoCommands) {
  for (int attempt = 1; attempt <= kStallRetries; ++attempt) {
    EmulatorConfig ec;
    ec.answers_servo = false;
    ec.realtime_priority = 40;
    BoardEmulator emu(ec);
    emu.Start();
    LinkSession s;
    LinkConfig c;
    c.device = emu.device();
    c.rate_hz = kRate;
    s.Connect(c);
    std::string why;
    if (!s.Enable(&why)) {
      if (Stalled(s, attempt)) continue;
      FAIL() << why;
    }
    EXPECT_TRUE(emu.ServoOn());
    s.SetMode(LinkMode::kMirror);
    RealJoints target = kHome;
    target[kShoulderY] += 0.05;
    s.SetDesired(ToDh(target));
    if (!WaitFor(
            s,
            [&](const LinkSnapshot& x) {
              return std::abs(x.q_measured_real[kShoulderY] - target[kShoulderY]) < 1e-3;
            },
            3.0)) {
      if (Stalled(s, attempt)) continue;
      FAIL() << "the arm did not move";
    }
    s.Disable();
    if (Stalled(s, attempt)) continue;
    EXPECT_FALSE(emu.ServoOn());
    EXPECT_EQ(s.Snapshot().state, LinkState::kConnected);
    EXPECT_FALSE(s.Snapshot().alarm) << s.Snapshot().alarm_reason;
    s.Disconnect();
    EXPECT_TRUE(emu.Audit().ok()) << emu.Audit().first_violation;
    emu.Stop();
    return;
  }
}

TEST(LinkSession, ConnectErrorsNameTheDevice) {
  LinkSession s;
  try {
    s.Connect([] {
      LinkConfig c;
      c.device = "/dev/armlab_no_such_port";
      return c;
    }());
    FAIL();
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/armlab_no_such_port"), std::string::npos);
  }
  // A pseudo-terminal nobody answers on.
  const int m = ::posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(m, 0);
  ASSERT_EQ(::grantpt(m), 0);
  ASSERT_EQ(::unlockpt(m), 0);
  LinkConfig c;
  c.device = ::ptsname(m);
  c.connect_timeout_s = 0.2;
  try {
    s.Connect(c);
    FAIL();
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("no valid reply"), std::string::npos) << e.what();
  }
  ::close(m);
  LinkConfig r = EmuConfig();
  r.rate_hz = 500;
  EXPECT_THROW(s.Connect(r), LinkError);
}

// Issue 14: an alarm during Enable() (here the watchdog, while a board that does not answer
// 0x21 is being confirmed with a read) fails that Enable() with the alarm named, and the
// abandoned request must not turn the servo on later, once the alarm is cleared.
TEST(LinkSession, EnableFailedByAnAlarmNeverTurnsTheServoOnLater) {
  for (int attempt = 1; attempt <= kStallRetries; ++attempt) {
    EmulatorConfig ec;
    ec.answers_servo = false;
    ec.faults = "no_reply@1+0.5";
    ec.realtime_priority = 40;
    BoardEmulator emu(ec);
    emu.Start();
    LinkSession s;
    LinkConfig c;
    c.device = emu.device();
    c.rate_hz = kRate;
    s.Connect(c);
    // Ask just before the fault (by the emulator's clock): the 0x21 goes out unanswered, the
    // reads that would confirm it are not answered either.
    const auto emu_time = [&] {
      const auto log = emu.Log();
      return log.empty() ? 0.0 : log.back().t_s;
    };
    while (emu_time() < 0.975) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (Stalled(s, attempt)) continue;  // a host stall before the fault
    std::string why;
    EXPECT_FALSE(s.Enable(&why));
    EXPECT_NE(why.find("watchdog"), std::string::npos) << why;
    EXPECT_EQ(s.Snapshot().state, LinkState::kAlarm);
    ASSERT_TRUE(WaitFor(
        s, [&](const LinkSnapshot&) { return emu_time() > 1.55; }, 3.0));
    ASSERT_TRUE(s.ClearAlarm(&why)) << why;
    const std::uint64_t t0 = s.Snapshot().stats.ticks;
    ASSERT_TRUE(WaitFor(
        s, [t0](const LinkSnapshot& x) { return x.stats.ticks > t0 + 10; }, 3.0));
    const LinkSnapshot snap = s.Snapshot();
    std::vector<LinkEvent> events;
    s.DrainEvents(&events);
    std::string log;
    for (const auto& e : events) log += std::to_string(e.time_s) + " " + e.text + "\n";
    // The old bug: the still-set request turned the servo on one tick after the clear.
    EXPECT_NE(snap.state, LinkState::kEnabled) << log;
    EXPECT_FALSE(snap.servo_on) << log;
    EXPECT_FALSE(emu.ServoOn()) << "the abandoned enable must end with the servo off\n" << log;
    if (Stalled(s, attempt)) continue;  // a host stall after the clear
    EXPECT_EQ(snap.state, LinkState::kConnected) << log;
    EXPECT_TRUE(s.Enable(&why)) << why;  // and a new request works
    s.Disconnect();
    EXPECT_TRUE(emu.Audit().ok()) << emu.Audit().first_violation;
    return;
  }
}

// An early hang-up: the failure says what happened.
TEST(LinkSession, HangUpDuringExecuteSaysSo) {
  LinkSession s;
  s.Connect(EmuConfig("hangup@0.3"));
  s.SetMode(LinkMode::kExecute);
  s.SetTrajectory(SpiralTrajectory(2.0));
  std::string why;
  ASSERT_TRUE(WaitFor(
      s, [](const LinkSnapshot& x) { return x.state == LinkState::kHungUp; }, 3.0));
  EXPECT_FALSE(s.StartExecute(&why));
  EXPECT_NE(why.find("hung up"), std::string::npos) << why;
  EXPECT_FALSE(s.Enable(&why));
  EXPECT_NE(why.find("hung up"), std::string::npos) << why;
}

// The hardware seam: the link keeps the same lifecycle as the plant (tests/plant), and its
// position commands reach the arm.
TEST(LinkSession, IsARobotInterface) {
  for (int attempt = 1; attempt <= kStallRetries; ++attempt) {
    LinkSession s(EmuConfig());
    RobotInterface& robot = s;
    EXPECT_EQ(robot.lifecycle(), RobotLifecycle::kUnconfigured);
    EXPECT_EQ(robot.command_kind(), CommandKind::kPosition);
    s.SetMode(LinkMode::kMirror);
    RealJoints target = kHome;
    target[kShoulderY] += 0.04;
    const DhJoints q_target = ToDh(target);
    const Eigen::VectorXd command = q_target;
    contract::ExpectLifecycleContract(robot, command);
    if (Stalled(s, attempt)) continue;
    std::string why;
    ASSERT_TRUE(robot.Activate(&why)) << why;
    ASSERT_TRUE(robot.Write(command));
    JointState js;
    const bool reached = WaitFor(
        s,
        [&](const LinkSnapshot&) {
          return robot.Read(&js) && (js.q - command).cwiseAbs().maxCoeff() < 2e-3;
        },
        3.0);
    if (!reached && Stalled(s, attempt)) continue;
    EXPECT_TRUE(reached) << robot.StatusText();
    robot.Deactivate();
    s.Disconnect();
    EXPECT_EQ(robot.lifecycle(), RobotLifecycle::kUnconfigured);
    EXPECT_TRUE(s.Emulator()->Audit().ok()) << s.Emulator()->Audit().first_violation;
    return;
  }
}

TEST(Emulator, FaultSpecErrorsNameTheToken) {
  EXPECT_EQ(ParseFaultSpec("no_reply@1.5, estop@3+0.5,late_reply@2:0.2").size(), 3u);
  const auto f = ParseFaultSpec("late_reply@2+1:0.2");
  ASSERT_EQ(f.size(), 1u);
  EXPECT_DOUBLE_EQ(f[0].at_s, 2.0);
  EXPECT_DOUBLE_EQ(f[0].duration_s, 1.0);
  EXPECT_DOUBLE_EQ(f[0].param, 0.2);
  EXPECT_TRUE(ParseFaultSpec("").empty());
  EXPECT_DOUBLE_EQ(ParseFaultSpec("estop@1e+1")[0].at_s, 10.0);
  // Issue 14 D15: empty parts, hex, underflow and empty items are errors.
  for (const char* bad : {"no_reply@1+", "late_reply@1:", "estop@0x10", "estop@1e-400", "estop@inf",
                          "estop@-1", "late_reply@1:1e9"}) {
    try {
      ParseFaultSpec(bad);
      ADD_FAILURE() << bad;
    } catch (const LinkError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("item 1 `") + bad + "`"), std::string::npos)
          << e.what();
    }
  }
  for (const char* bad : {",,,", "estop@1,", ",estop@1", "estop@1,,no_reply@2"}) {
    try {
      ParseFaultSpec(bad);
      ADD_FAILURE() << bad;
    } catch (const LinkError& e) {
      EXPECT_NE(std::string(e.what()).find("empty item"), std::string::npos) << e.what();
    }
  }
  for (const char* bad : {"nope@1", "estop", "estop@x", "estop@1:3", "late_reply@1:-1"}) {
    try {
      ParseFaultSpec(bad);
      ADD_FAILURE() << bad;
    } catch (const LinkError& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
}

TEST(Emulator, AnswersEveryCommandOverTheWire) {
  BoardEmulator emu(EmulatorConfig{"temperature@0:77", "", kHome, 1});
  emu.Start();
  SerialPort port;
  port.Open(emu.device());
  FrameParser parser(FrameParser::Side::kReplies);
  std::array<std::uint8_t, kMaxFrame> tx{};
  std::array<std::uint8_t, 256> rx{};
  const auto ask = [&](std::size_t n, Frame* f) {
    parser.Clear();
    EXPECT_EQ(port.Write(tx.data(), n, 0.5), IoStatus::kOk);
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
    while (std::chrono::steady_clock::now() < end) {
      std::size_t got = 0;
      port.Read(rx.data(), rx.size(), &got, 0.05);
      parser.Push(rx.data(), got);
      if (parser.Next(f)) return true;
    }
    return false;
  };
  Frame f;
  ASSERT_TRUE(ask(EncodeRequest(kCmdVersion, 0, tx.data(), tx.size()), &f));
  EXPECT_EQ(f.cmd, kCmdVersion);
  ASSERT_TRUE(ask(EncodeRequest(kCmdReadTempVolt, 0, tx.data(), tx.size()), &f));
  EXPECT_EQ(f.Word(kSlotElbow), 77);
  EXPECT_EQ(f.Word(kSlots), 2400);
  ASSERT_TRUE(ask(EncodeRequest(kCmdStatus, 0, tx.data(), tx.size()), &f));
  EXPECT_TRUE(f.Word(kSlots) & (kStatusTemperature << 8));
  ASSERT_TRUE(ask(EncodeRequest(kCmdReadCurrents, 0, tx.data(), tx.size()), &f));
  EXPECT_EQ(f.cmd, kCmdReadCurrents);
  // Motion while the servo is off is ignored (and flagged by the audit).
  SlotValues slots;
  slots.fill(kSlotKeep);
  RealJoints target = kHome;
  target[kShoulderY] = 0.3;
  emu.stroke_model().ToSlots(target, &slots);
  ASSERT_TRUE(ask(EncodeMoveAll(slots, 1, tx.data(), tx.size()), &f));
  EXPECT_EQ(f.cmd, kCmdMoveAll);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_NEAR(emu.Pose()[kShoulderY], kHome[kShoulderY], 1e-9);
  EXPECT_EQ(emu.Audit().while_servo_off, 1u);
  EXPECT_FALSE(emu.Audit().ok());
  // Servo on: the arm and a non-arm slot (0) move to their targets.
  std::array<std::uint16_t, kSlots + 1> on{};
  on.fill(1);
  ASSERT_TRUE(ask(EncodeWords(kCmdServo, 0, on.data(), kSlots + 1, tx.data(), tx.size()), &f));
  EXPECT_TRUE(emu.ServoOn());
  slots[0] = 1000;
  ASSERT_TRUE(ask(EncodeMoveAll(slots, 10, tx.data(), tx.size()), &f));
  bool reached = false;
  for (int i = 0; i < 200 && !reached; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ASSERT_TRUE(ask(EncodeRequest(kCmdReadPositions, 0, tx.data(), tx.size()), &f));
    reached = f.Word(0) == 1000 &&
              static_cast<std::int16_t>(f.Word(kSlotShoulderY)) == slots[kSlotShoulderY];
  }
  EXPECT_TRUE(reached);
  EXPECT_NEAR(emu.Pose()[kShoulderY], 0.3, 2e-4);  // 0.01 deg LSB
  emu.Stop();
}

// The frame log is a ring of log_capacity frames (a night-long session keeps flat memory), and
// the audit counts every frame received, also a violation whose frame the ring has dropped.
TEST(BoardEmulatorLog, KeepsTheNewestFramesWhileTheAuditCountsEveryFrame) {
  EmulatorConfig config;
  config.log_capacity = 8;
  BoardEmulator emu(config);
  emu.Start();
  SerialPort port;
  port.Open(emu.device());
  FrameParser parser(FrameParser::Side::kReplies);
  std::array<std::uint8_t, kMaxFrame> tx{};
  std::array<std::uint8_t, 256> rx{};
  const auto ask = [&](std::size_t n) {
    parser.Clear();
    EXPECT_EQ(port.Write(tx.data(), n, 0.5), IoStatus::kOk);
    Frame f;
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
    while (std::chrono::steady_clock::now() < end) {
      std::size_t got = 0;
      port.Read(rx.data(), rx.size(), &got, 0.05);
      parser.Push(rx.data(), got);
      if (parser.Next(&f)) return true;
    }
    return false;
  };
  // Frame 1: motion with the servo off (a violation); then 20 reads (0x41) and 3 versions.
  SlotValues slots;
  slots.fill(kSlotKeep);
  RealJoints target = kHome;
  target[kShoulderY] = 0.3;
  emu.stroke_model().ToSlots(target, &slots);
  ASSERT_TRUE(ask(EncodeMoveAll(slots, 1, tx.data(), tx.size())));
  for (int i = 0; i < 20; ++i)
    ASSERT_TRUE(ask(EncodeRequest(kCmdReadPositions, 0, tx.data(), tx.size())));
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(ask(EncodeRequest(kCmdVersion, 0, tx.data(), tx.size())));
  emu.Stop();
  EXPECT_EQ(emu.FramesReceived(), 24u);
  const std::vector<EmulatorFrame> log = emu.Log();
  ASSERT_EQ(log.size(), 8u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(log[i].cmd, kCmdReadPositions) << i;
  for (std::size_t i = 5; i < 8; ++i) EXPECT_EQ(log[i].cmd, kCmdVersion) << i;
  for (std::size_t i = 1; i < 8; ++i) EXPECT_GE(log[i].t_s, log[i - 1].t_s) << i;  // oldest first
  const EmulatorAudit audit = emu.Audit();
  EXPECT_EQ(audit.frames, 24u);
  EXPECT_EQ(audit.motion_commands, 1u);
  EXPECT_EQ(audit.while_servo_off, 1u);
  EXPECT_EQ(audit.first_violation, "motion command with the servo off");
  EXPECT_THROW(BoardEmulator(EmulatorConfig{"", "", kHome, 1, true, 0, 0}), LinkError);
}

}  // namespace
}  // namespace armlab::link
