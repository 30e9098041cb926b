#include "engine/link/link_session.h"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <thread>

#include "engine/link/emulator.h"
#include "engine/link/frame.h"
#include "engine/link/serial_port.h"
#include "engine/link/stroke.h"
#include "engine/model/r7_mapping.h"

namespace armlab::link {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::size_t kSampleCapacity = 1 << 14;
constexpr std::size_t kRttWindow = 4096;
constexpr double kRateMargin = 0.98;  // command steps at 98% of the velocity limits
constexpr double kReplyWindow = 0.9;  // of the period: time to wait for a reply

std::string RateText(double hz) {
  char b[32];
  std::snprintf(b, sizeof(b), "%g Hz", hz);
  return b;
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

bool AllFinite(const DhJoints& q) { return q.allFinite(); }

// Names the first alarming condition of a status word (bits 0-7 CAN2, 8-15 CAN1).
bool StatusAlarm(std::uint16_t word, bool servo_on, char* text, std::size_t cap) {
  const char* bus[2] = {"CAN2", "CAN1"};
  for (int b = 1; b >= 0; --b) {
    const unsigned v = (word >> (8 * b)) & 0xFFu;
    const char* what = nullptr;
    if ((v & kStatusConnection) && (v & kStatusCalibration)) {
      what = "emergency stop pressed";
    } else if (v & kStatusProtectiveStop) {
      what = "protective stop";
    } else if (v & kStatusPower) {
      what = "power failure";
    } else if (v & kStatusStepOut) {
      what = "step-out (a motor lost steps)";
    } else if (v & kStatusTemperature) {
      what = "over-temperature";
    } else if (v & kStatusResponse) {
      what = "actuator response error";
    } else if (v & kStatusConnection) {
      what = "actuator connection error";
    } else if (v & kStatusCalibration) {
      what = "calibration error";
    } else if (servo_on && (v & kStatusMotor)) {
      what = "motor status error (servo reported off)";
    }
    if (what != nullptr) {
      std::snprintf(text, cap, "board status: %s (%s, status word 0x%04X)", what, bus[b], word);
      return true;
    }
  }
  return false;
}

}  // namespace

const char* ToString(LinkMode mode) {
  switch (mode) {
    case LinkMode::kMonitor:
      return "monitor";
    case LinkMode::kMirror:
      return "mirror";
    case LinkMode::kExecute:
      return "execute";
  }
  return "?";
}

const char* ToString(LinkState state) {
  switch (state) {
    case LinkState::kDisconnected:
      return "disconnected";
    case LinkState::kConnected:
      return "connected";
    case LinkState::kEnabled:
      return "enabled";
    case LinkState::kAlarm:
      return "alarm";
    case LinkState::kHungUp:
      return "hung up";
  }
  return "?";
}

struct LinkSession::Impl {
  // --- configuration (set in Connect, read-only in the thread) ---
  LinkConfig config;
  StrokeModel model = StrokeModel::BuiltinLinear();
  SerialPort port;
  std::unique_ptr<BoardEmulator> emulator;
  double period = 0.02;
  std::uint16_t time_10ms = 2;
  Clock::time_point t_connect;
  std::thread thread;
  std::atomic<bool> stop{false};

  // --- shared with the callers, under mutex ---
  mutable std::mutex mutex;
  std::condition_variable changed;
  LinkSnapshot snap;
  bool req_enable = false, req_disable = false, req_clear = false, req_start = false;
  LinkMode mode = LinkMode::kMonitor;
  DhJoints mirror_target = DhJoints::Zero();
  bool have_mirror_target = false;
  DesiredTrajectory pending_trajectory;
  RealTrajectory pending_real;
  std::vector<LinkSample> samples;  // ring
  std::size_t sample_head = 0, sample_count = 0;
  std::vector<LinkEvent> events;

  // --- link thread only ---
  FrameParser parser{FrameParser::Side::kReplies};
  std::array<std::uint8_t, kMaxFrame> tx{};
  std::array<std::uint8_t, 512> rx{};
  LinkState state = LinkState::kDisconnected;
  bool servo_on = false;
  bool probe = false;             // after a missed reply: read (0x41) instead of moving
  bool servo_request_on = false;  // the last 0x21 sent
  bool servo_confirm = false;     // 0x21 unanswered: apply it on the next valid read
  int consecutive_misses = 0;
  RealJoints q_meas{}, q_cmd{};
  bool meas_valid = false;
  double wrist_r_hold = 0.0;
  DesiredTrajectory trajectory;
  RealTrajectory real_trajectory;
  RealJoints q_des_real{};
  ExecutePhase phase = ExecutePhase::kIdle;
  std::int64_t run_ticks = 0;
  int settled_ticks = 0;
  DhJoints q_des_dh = DhJoints::Zero();
  bool warned_non_finite = false;
  Clock::time_point last_motion_send{};
  bool sent_motion_since_enable = false;
  std::array<double, kRttWindow> rtt_ring{};
  std::array<double, kRttWindow> rtt_scratch{};
  std::size_t rtt_count = 0;
  std::int64_t tick = 0;
  LinkStats stats;

  double Now() const { return Seconds(Clock::now() - t_connect); }
  void Event(const std::string& text) {  // caller holds the mutex
    events.push_back({Now(), text});
  }
  void EventLocked(const std::string& text) {
    std::lock_guard<std::mutex> lock(mutex);
    Event(text);
  }

  // One request/reply exchange. Returns true with *reply on a valid reply of the same
  // command; on failure *detail names what was seen. Sets hung_up on a port hang-up.
  bool Exchange(std::size_t n, std::uint8_t cmd, double window_s, Frame* reply, double* rtt,
                const char** detail, bool* hung_up);
  void Run();
  void Tick();
  bool ComputeTarget(RealJoints* q_target);
  void RaiseAlarm(const char* reason);
  void UpdateRttStats();
  void Publish(const LinkSample& s);
  DhJoints ToDh(const RealJoints& q) const {
    Eigen::Matrix<double, 6, 1> r;
    for (int j = 0; j < 6; ++j) r[j] = q[j];
    return R7Mapping::Fitted().ToDh(r);
  }
  RealJoints ToReal(const DhJoints& q_dh) const {
    const Eigen::Matrix<double, 6, 1> r = R7Mapping::Fitted().ToReal(q_dh);
    RealJoints q{};
    for (int j = 0; j < 6; ++j) q[j] = r[j];
    q[kWristR] = wrist_r_hold;
    return q;
  }
};

bool LinkSession::Impl::Exchange(std::size_t n, std::uint8_t cmd, double window_s, Frame* reply,
                                 double* rtt, const char** detail, bool* hung_up) {
  *hung_up = false;
  *detail = "nothing received";
  port.FlushInput();
  parser.Clear();
  const std::uint64_t rejected0 = parser.rejected();
  const std::uint64_t checksum0 = parser.checksum_errors();
  const std::uint64_t length0 = parser.length_errors();
  const std::uint64_t garbage0 = parser.garbage_bytes();
  const auto t_send = Clock::now();
  const IoStatus ws = port.Write(tx.data(), n, window_s);
  if (ws == IoStatus::kHangUp || ws == IoStatus::kError) {
    *hung_up = true;
    *detail = "write: the device went away (EIO)";
    return false;
  }
  if (ws == IoStatus::kTimeout) {
    *detail = "write timed out";
    return false;
  }
  const auto deadline =
      t_send + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(window_s));
  bool stale = false;
  for (;;) {
    while (parser.Next(reply)) {
      if (reply->cmd == cmd) {
        *rtt = Seconds(Clock::now() - t_send);
        stats.bad_frames += parser.rejected() - rejected0;
        return true;
      }
      stale = true;  // a verified frame answering another command: a late answer
    }
    const double left = Seconds(deadline - Clock::now());
    if (left <= 0.0) break;
    std::size_t got = 0;
    const IoStatus rs = port.Read(rx.data(), rx.size(), &got, left);
    if (rs == IoStatus::kHangUp || rs == IoStatus::kError) {
      *hung_up = true;
      *detail = "read: the device went away (POLLHUP/EIO)";
      return false;
    }
    if (got > 0) parser.Push(rx.data(), got);
  }
  stats.bad_frames += parser.rejected() - rejected0;
  if (stale) {
    *detail = "late reply (a reply to an earlier command arrived)";
  } else if (parser.checksum_errors() > checksum0) {
    *detail = "corrupt reply (checksum mismatch)";
  } else if (parser.length_errors() > length0) {
    *detail = "corrupt reply (wrong length)";
  } else if (parser.rejected() > rejected0) {
    *detail = "corrupt reply (unknown command)";
  } else if (parser.Buffered() > 0) {
    *detail = "truncated reply (incomplete frame)";
  } else if (parser.garbage_bytes() > garbage0) {
    *detail = "garbage bytes without a frame";
  }
  return false;
}

void LinkSession::Impl::RaiseAlarm(const char* reason) {
  state = LinkState::kAlarm;
  phase = phase == ExecutePhase::kIdle ? phase : ExecutePhase::kDone;
  std::lock_guard<std::mutex> lock(mutex);
  stats.alarm_tick = tick;
  snap.alarm = true;
  snap.alarm_reason = reason;
  snap.state = state;
  snap.execute_phase = phase;
  Event(std::string("alarm: ") + reason + "; streaming stopped, holding the last target");
  changed.notify_all();
}

void LinkSession::Impl::UpdateRttStats() {
  const std::size_t n = std::min(rtt_count, kRttWindow);
  if (n == 0) return;
  std::copy(rtt_ring.begin(), rtt_ring.begin() + static_cast<long>(n), rtt_scratch.begin());
  auto* b = rtt_scratch.data();
  std::nth_element(b, b + n / 2, b + n);
  stats.rtt_median_s = b[n / 2];
  const std::size_t k99 = std::min(n - 1, static_cast<std::size_t>(std::ceil(0.99 * n)) - 1);
  std::nth_element(b, b + k99, b + n);
  stats.rtt_p99_s = b[k99];
}

bool LinkSession::Impl::ComputeTarget(RealJoints* q_target) {
  // Desired D-H joints for this tick; false: nothing to move (hold).
  DhJoints q_d = q_des_dh;
  bool have = false;
  LinkMode m;
  {
    std::lock_guard<std::mutex> lock(mutex);
    m = mode;
    if (m == LinkMode::kMirror && have_mirror_target) {
      q_d = mirror_target;
      have = true;
    }
  }
  if (m == LinkMode::kExecute && real_trajectory) {
    RealJoints q_r = q_des_real;
    bool have_r = false;
    if (phase == ExecutePhase::kApproach) {
      have_r = real_trajectory(0.0, &q_r);
    } else if (phase == ExecutePhase::kRunning) {
      have_r = real_trajectory(static_cast<double>(run_ticks) * period, &q_r);
      if (!have_r) {
        phase = ExecutePhase::kDone;
        EventLocked("execute: trajectory finished; holding");
      }
    }
    if (!have_r) return false;
    for (double v : q_r) {
      if (!std::isfinite(v)) {
        if (!warned_non_finite) EventLocked("non-finite desired joints ignored; holding");
        warned_non_finite = true;
        return false;
      }
    }
    warned_non_finite = false;
    q_des_real = q_r;
    q_des_dh = ToDh(q_r);
    *q_target = q_r;
    return true;
  }
  if (m == LinkMode::kExecute && trajectory) {
    if (phase == ExecutePhase::kApproach) {
      have = trajectory(0.0, &q_d);
    } else if (phase == ExecutePhase::kRunning) {
      if (trajectory(static_cast<double>(run_ticks) * period, &q_d)) {
        have = true;
      } else {
        phase = ExecutePhase::kDone;
        EventLocked("execute: trajectory finished; holding");
      }
    }
  }
  if (!have || m == LinkMode::kMonitor) return false;
  if (!AllFinite(q_d)) {
    if (!warned_non_finite) EventLocked("non-finite desired joints ignored; holding");
    warned_non_finite = true;
    return false;
  }
  warned_non_finite = false;
  q_des_dh = q_d;
  *q_target = ToReal(q_d);
  q_des_real = *q_target;
  return true;
}

void LinkSession::Impl::Tick() {
  LinkSample s;
  s.tick = tick;
  s.time_s = Now();
  // Requests from the callers.
  bool want_enable, want_disable, want_clear, want_start;
  {
    std::lock_guard<std::mutex> lock(mutex);
    want_enable = req_enable;
    want_disable = req_disable;
    want_clear = req_clear;
    want_start = req_start;
    req_enable = req_disable = req_clear = req_start = false;
    if (want_start) {
      trajectory = pending_trajectory;
      real_trajectory = pending_real;
    }
  }
  if (want_start && state == LinkState::kEnabled && (trajectory || real_trajectory)) {
    phase = ExecutePhase::kApproach;
    settled_ticks = 0;
    run_ticks = 0;
    EventLocked("execute: approaching q_d(0)");
  }

  std::uint8_t cmd = kCmdReadPositions;
  std::size_t n = 0;
  bool motion = false;
  if (want_disable && servo_on) {
    std::array<std::uint16_t, kSlots + 1> w{};
    w.fill(static_cast<std::uint16_t>(kSlotKeep));
    for (int i = kSlotShoulderP; i <= kSlotWrist2; ++i) w[i] = 0;
    cmd = kCmdServo;
    n = EncodeWords(cmd, 0, w.data(), kSlots + 1, tx.data(), tx.size());
    servo_request_on = false;
  } else if (want_enable && state == LinkState::kConnected && meas_valid) {
    std::array<std::uint16_t, kSlots + 1> w{};
    w.fill(static_cast<std::uint16_t>(kSlotKeep));
    for (int i = kSlotShoulderP; i <= kSlotWrist2; ++i) w[i] = 1;
    cmd = kCmdServo;
    n = EncodeWords(cmd, 0, w.data(), kSlots + 1, tx.data(), tx.size());
    servo_request_on = true;
  } else if (want_clear) {
    cmd = kCmdStatus;
    n = EncodeRequest(cmd, 0xFF, tx.data(), tx.size());
  } else if (state == LinkState::kEnabled && !probe && !servo_confirm) {
    RealJoints q_target;
    if (ComputeTarget(&q_target)) {
      // Safety: clamp to the joint limits, then rate limit from the last command sent.
      const double tau = 0.01 * time_10ms;
      const double since =
          sent_motion_since_enable ? Seconds(Clock::now() - last_motion_send) : tau;
      const double dt = std::max(0.0, std::min(tau, since));
      bool saturated = false;
      for (int j = 0; j < kRealJoints; ++j) {
        const double q = std::clamp(q_target[j], kRealLower[j], kRealUpper[j]);
        const double step_max = kRateMargin * kRealVelocity[j] * dt;
        const double d = q - q_cmd[j];
        if (std::abs(d) > step_max) saturated = true;
        q_target[j] = q_cmd[j] + std::clamp(d, -step_max, step_max);
      }
      SlotValues slots;
      slots.fill(kSlotKeep);
      model.ToSlots(q_target, &slots);
      cmd = kCmdMoveAll;
      n = EncodeMoveAll(slots, time_10ms, tx.data(), tx.size());
      q_cmd = model.FromSlots(slots);  // what the board will decode
      motion = true;
      if (phase == ExecutePhase::kApproach) {
        settled_ticks = saturated ? 0 : settled_ticks + 1;
        if (settled_ticks >= 2) {
          phase = ExecutePhase::kRunning;
          run_ticks = 0;
          EventLocked("execute: running q_d(t)");
        }
      } else if (phase == ExecutePhase::kRunning) {
        s.execute_time_s = static_cast<double>(run_ticks) * period;
        ++run_ticks;
      }
    }
  }
  if (n == 0) n = EncodeRequest(kCmdReadPositions, 0, tx.data(), tx.size());
  if (motion) {
    last_motion_send = Clock::now();
    sent_motion_since_enable = true;
  }

  Frame reply;
  double rtt = 0.0;
  const char* detail = "";
  bool hung_up = false;
  const bool ok = Exchange(n, cmd, kReplyWindow * period, &reply, &rtt, &detail, &hung_up);
  ++stats.ticks;
  if (hung_up) {
    char text[256];
    std::snprintf(text, sizeof(text), "port hung up: %s (%s); the session is over, reconnect",
                  port.path().c_str(), detail);
    port.Close();
    state = LinkState::kHungUp;
    servo_on = false;
    if (phase != ExecutePhase::kIdle) phase = ExecutePhase::kDone;
    std::lock_guard<std::mutex> lock(mutex);
    stats.alarm_tick = tick;
    snap.alarm = true;
    snap.alarm_reason = text;
    snap.state = state;
    snap.execute_phase = phase;
    snap.servo_on = false;
    snap.stats = stats;
    Event(text);
    changed.notify_all();
    stop = true;
    return;
  }
  if (ok) {
    ++stats.replies;
    stats.last_reply_tick = tick;
    consecutive_misses = 0;
    probe = false;
    stats.rtt_last_s = rtt;
    stats.rtt_max_s = std::max(stats.rtt_max_s, rtt);
    rtt_ring[rtt_count % kRttWindow] = rtt;
    ++rtt_count;
    if (rtt_count % 16 == 1) UpdateRttStats();
    s.rtt_s = rtt;
    const std::uint16_t status = reply.Word(kSlots);
    s.status_word = status;
    if (reply.cmd == kCmdMoveAll || reply.cmd == kCmdReadPositions || reply.cmd == kCmdServo) {
      SlotValues slots;
      for (int i = 0; i < kSlots; ++i) slots[i] = static_cast<std::int16_t>(reply.Word(i));
      q_meas = model.FromSlots(slots);
      meas_valid = true;
    }
    // Servo on/off takes effect on the 0x21 answer, or, for a board that does not answer
    // 0x21, on the next valid read.
    if (reply.cmd == kCmdServo || (servo_confirm && reply.cmd == kCmdReadPositions)) {
      servo_confirm = false;
      if (!servo_request_on) {
        servo_on = false;
        if (state == LinkState::kEnabled) state = LinkState::kConnected;
        phase = ExecutePhase::kIdle;
        EventLocked("servo off");
      } else {
        servo_on = true;
        state = LinkState::kEnabled;
        q_cmd = q_meas;  // the first command starts from the measured pose
        q_des_dh = ToDh(q_meas);
        q_des_real = q_meas;
        wrist_r_hold = q_meas[kWristR];
        sent_motion_since_enable = false;
        phase = ExecutePhase::kIdle;
        EventLocked("servo on; streaming from the measured pose");
      }
    }
    if (reply.cmd == kCmdStatus && want_clear) {
      std::lock_guard<std::mutex> lock(mutex);
      state = LinkState::kConnected;
      snap.alarm = false;
      snap.alarm_reason.clear();
      stats.alarm_tick = -1;
      Event("alarm cleared (board flags cleared with 0x52 NUM 0xFF); enable again to move");
    }
    char text[200];
    if (state != LinkState::kAlarm && StatusAlarm(status, servo_on, text, sizeof(text)))
      RaiseAlarm(text);
  } else {
    ++stats.misses;
    if (motion) probe = true;
    if (cmd == kCmdServo) {
      // Not a watchdog miss: a board may not answer 0x21. The next read decides.
      servo_confirm = true;
      EventLocked("no answer to servo on/off (0x21); confirming with the next read");
    } else {
      ++consecutive_misses;
    }
    if (consecutive_misses >= 2 && state != LinkState::kAlarm) {
      char text[256];
      std::snprintf(text, sizeof(text),
                    "watchdog: no valid reply within 2 link periods (%.0f ms): %s", 2e3 * period,
                    detail);
      RaiseAlarm(text);
    } else if (consecutive_misses == 1 && state != LinkState::kAlarm) {
      char text[200];
      std::snprintf(text, sizeof(text), "missed reply (%s)%s", detail,
                    motion ? "; next tick reads positions to resynchronise" : "");
      EventLocked(text);
    }
  }
  s.sent_motion = motion;
  s.q_desired = q_des_dh;
  s.q_commanded = ToDh(q_cmd);
  s.q_measured = ToDh(q_meas);
  s.q_desired_real = q_des_real;
  s.q_commanded_real = q_cmd;
  s.q_measured_real = q_meas;
  s.measured_valid = meas_valid;
  Publish(s);
}

void LinkSession::Impl::Publish(const LinkSample& s) {
  std::lock_guard<std::mutex> lock(mutex);
  samples[sample_head] = s;
  sample_head = (sample_head + 1) % kSampleCapacity;
  sample_count = std::min(sample_count + 1, kSampleCapacity);
  snap.state = state;
  snap.execute_phase = phase;
  snap.execute_time_s = s.execute_time_s >= 0.0 ? s.execute_time_s : snap.execute_time_s;
  snap.time_s = s.time_s;
  snap.servo_on = servo_on;
  snap.measured_valid = meas_valid;
  snap.q_measured = s.q_measured;
  snap.q_commanded = s.q_commanded;
  snap.q_desired = s.q_desired;
  snap.q_measured_real = q_meas;
  if (s.rtt_s >= 0.0) snap.status_word = s.status_word;
  snap.stats = stats;
  changed.notify_all();
}

void LinkSession::Impl::Run() {
  if (config.realtime_priority > 0) {
    // Like ros2_control's loops: real-time scheduling when permitted, so that a busy machine
    // does not starve the link (a stall over 2 periods would trip the watchdog).
    sched_param sp{};
    sp.sched_priority = config.realtime_priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    char text[160];
    if (rc == 0) {
      std::snprintf(text, sizeof(text), "link thread: real-time priority (SCHED_FIFO %d)",
                    sp.sched_priority);
    } else {
      std::snprintf(text, sizeof(text),
                    "link thread: normal priority (SCHED_FIFO not permitted: %s)",
                    std::strerror(rc));
    }
    EventLocked(text);
  }
  const auto dt =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period));
  auto next = Clock::now();
  while (!stop.load()) {
    Tick();
    ++tick;
    if (stop.load()) break;
    next += dt;
    const auto now = Clock::now();
    if (now > next + dt) {  // fell behind by more than a period: re-sync, do not burst
      ++stats.overruns;
      next = now;
    }
    std::this_thread::sleep_until(next);
  }
  // Servo off on the way out, best effort.
  if (servo_on && port.IsOpen()) {
    std::array<std::uint16_t, kSlots + 1> w{};
    w.fill(static_cast<std::uint16_t>(kSlotKeep));
    for (int i = kSlotShoulderP; i <= kSlotWrist2; ++i) w[i] = 0;
    const std::size_t n = EncodeWords(kCmdServo, 0, w.data(), kSlots + 1, tx.data(), tx.size());
    Frame reply;
    double rtt;
    const char* detail;
    bool hung;
    const bool ok = Exchange(n, kCmdServo, std::max(0.05, period), &reply, &rtt, &detail, &hung);
    servo_on = false;
    std::lock_guard<std::mutex> lock(mutex);
    Event(ok ? "servo off (disconnect)" : "servo off sent at disconnect, no reply");
  }
}

LinkSession::LinkSession() : impl_(std::make_unique<Impl>()) {}
LinkSession::~LinkSession() { Disconnect(); }

void LinkSession::Connect(const LinkConfig& config) {
  Disconnect();
  Impl& m = *impl_;
  if (!(config.rate_hz >= 10.0 && config.rate_hz <= 100.0))
    throw LinkError("link rate " + std::to_string(config.rate_hz) + " Hz is outside 10..100 Hz");
  m.config = config;
  m.model = config.tables_dir.empty() ? StrokeModel::BuiltinLinear()
                                      : StrokeModel::FromDirectory(config.tables_dir);
  m.period = 1.0 / config.rate_hz;
  m.time_10ms = static_cast<std::uint16_t>(std::max(1L, std::lround(m.period / 0.01)));
  if (0.01 * m.time_10ms > m.period + 1e-9)
    m.time_10ms =
        static_cast<std::uint16_t>(std::max(1L, static_cast<long>(std::floor(m.period / 0.01))));
  std::string path = config.device;
  if (config.device == "emu") {
    EmulatorConfig ec;
    ec.faults = config.emu_faults;
    ec.tables_dir = config.tables_dir;
    ec.realtime_priority = config.realtime_priority;
    m.emulator = std::make_unique<BoardEmulator>(ec);
    m.emulator->Start();
    path = m.emulator->device();
  }
  try {
    m.port.Open(path);
  } catch (...) {
    m.emulator.reset();
    throw;
  }
  m.t_connect = Clock::now();
  m.stats = LinkStats{};
  m.tick = 0;
  m.rtt_count = 0;
  m.state = LinkState::kConnected;
  m.servo_on = false;
  m.servo_confirm = false;
  m.probe = false;
  m.consecutive_misses = 0;
  m.meas_valid = false;
  m.phase = ExecutePhase::kIdle;
  m.stop = false;
  m.parser = FrameParser(FrameParser::Side::kReplies);
  {
    std::lock_guard<std::mutex> lock(m.mutex);
    m.samples.assign(kSampleCapacity, LinkSample{});
    m.sample_head = m.sample_count = 0;
    m.events.clear();
    m.events.reserve(256);
    m.snap = LinkSnapshot{};
    m.snap.device = path;
    m.snap.tables = m.model.description();
    m.snap.rate_hz = config.rate_hz;
    m.mode = LinkMode::kMonitor;
    m.have_mirror_target = false;
    m.req_enable = m.req_disable = m.req_clear = m.req_start = false;
  }
  // Handshake in the caller's thread: version, then positions, within connect_timeout_s.
  Frame reply;
  double rtt;
  const char* detail = "";
  bool hung = false;
  std::string version = "unknown";
  const auto give_up = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(config.connect_timeout_s));
  std::size_t n = EncodeRequest(kCmdVersion, 0, m.tx.data(), m.tx.size());
  if (m.Exchange(n, kCmdVersion, std::min(0.2, config.connect_timeout_s), &reply, &rtt, &detail,
                 &hung)) {
    char v[32];
    std::snprintf(v, sizeof(v), "%c%c%c %u.%u", reply.payload[0] >= 32 ? reply.payload[0] : '?',
                  reply.payload[1] >= 32 ? reply.payload[1] : '?',
                  reply.payload[2] >= 32 ? reply.payload[2] : '?', reply.payload[3],
                  reply.payload[4]);
    version = v;
  }
  bool have_pose = false;
  while (!hung && Clock::now() < give_up) {
    n = EncodeRequest(kCmdReadPositions, 0, m.tx.data(), m.tx.size());
    if (m.Exchange(n, kCmdReadPositions, 0.1, &reply, &rtt, &detail, &hung)) {
      SlotValues slots;
      for (int i = 0; i < kSlots; ++i) slots[i] = static_cast<std::int16_t>(reply.Word(i));
      m.q_meas = m.model.FromSlots(slots);
      m.meas_valid = true;
      m.q_des_dh = m.ToDh(m.q_meas);
      m.q_des_real = m.q_meas;
      m.q_cmd = m.q_meas;
      have_pose = true;
      break;
    }
  }
  if (!have_pose) {
    m.port.Close();
    m.emulator.reset();
    m.state = LinkState::kDisconnected;
    {
      std::lock_guard<std::mutex> lock(m.mutex);
      m.snap.state = m.state;
    }
    throw LinkError("robot link: no valid reply from the board on " + path + " within " +
                    std::to_string(config.connect_timeout_s) + " s (" + detail +
                    "); is it the upper board, powered, at 1 Mbaud?");
  }
  {
    std::lock_guard<std::mutex> lock(m.mutex);
    m.snap.board_version = version;
    m.snap.state = m.state;
    m.snap.measured_valid = true;
    m.snap.q_measured_real = m.q_meas;
    m.snap.q_measured = m.ToDh(m.q_meas);
    m.Event("connected to " + path + " (board " + version + ", " + m.model.description() + ", " +
            RateText(config.rate_hz) + ")");
  }
  m.thread = std::thread([&m] { m.Run(); });
}

void LinkSession::Disconnect() {
  Impl& m = *impl_;
  m.stop = true;
  if (m.thread.joinable()) m.thread.join();
  m.port.Close();
  if (m.emulator) m.emulator->Stop();
  std::lock_guard<std::mutex> lock(m.mutex);
  if (m.state != LinkState::kDisconnected && m.state != LinkState::kHungUp) {
    m.Event("disconnected");
  }
  if (m.state != LinkState::kHungUp) m.state = LinkState::kDisconnected;
  m.servo_on = false;
  m.snap.state = m.state;
  m.snap.servo_on = false;
  m.changed.notify_all();
}

bool LinkSession::Enable(std::string* why) {
  Impl& m = *impl_;
  std::unique_lock<std::mutex> lock(m.mutex);
  const auto fail = [&](const std::string& text) {
    if (why) *why = text;
    return false;
  };
  if (m.snap.state == LinkState::kEnabled) return true;
  if (m.snap.state == LinkState::kAlarm) return fail("alarm active: " + m.snap.alarm_reason);
  if (m.snap.state != LinkState::kConnected) return fail("not connected");
  if (!m.snap.measured_valid) return fail("no measured pose yet");
  m.req_enable = true;
  const bool done = m.changed.wait_for(lock, std::chrono::seconds(2), [&] {
    return m.snap.state != LinkState::kConnected || m.snap.servo_on;
  });
  if (m.snap.state == LinkState::kEnabled) return true;
  if (!done) return fail("the board did not acknowledge servo on");
  return fail(std::string("enable failed: state ") + ToString(m.snap.state) +
              (m.snap.alarm ? " (" + m.snap.alarm_reason + ")" : std::string()));
}

void LinkSession::Disable() {
  Impl& m = *impl_;
  std::unique_lock<std::mutex> lock(m.mutex);
  if (!m.snap.servo_on) return;
  m.req_disable = true;
  m.changed.wait_for(lock, std::chrono::seconds(1), [&] {
    return !m.snap.servo_on || m.snap.state == LinkState::kHungUp ||
           m.snap.state == LinkState::kDisconnected;
  });
}

bool LinkSession::ClearAlarm(std::string* why) {
  Impl& m = *impl_;
  std::unique_lock<std::mutex> lock(m.mutex);
  if (m.snap.state == LinkState::kHungUp) {
    if (why) *why = "the port hung up: connect again";
    return false;
  }
  if (m.snap.state != LinkState::kAlarm) return true;
  m.req_clear = true;
  m.changed.wait_for(lock, std::chrono::seconds(1), [&] { return !m.snap.alarm; });
  // The board may still report the fault: give the thread a tick to re-raise it.
  const std::uint64_t t0 = m.snap.stats.ticks;
  m.changed.wait_for(lock, std::chrono::seconds(1), [&] { return m.snap.stats.ticks > t0 + 1; });
  if (m.snap.alarm) {
    if (why) *why = m.snap.alarm_reason;
    return false;
  }
  return true;
}

void LinkSession::SetMode(LinkMode mode) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->mode = mode;
  impl_->snap.mode = mode;
}

void LinkSession::SetDesired(const DhJoints& q_d) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->mirror_target = q_d;
  impl_->have_mirror_target = true;
}

void LinkSession::SetTrajectory(DesiredTrajectory q_d) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->pending_trajectory = std::move(q_d);
  impl_->pending_real = nullptr;
}

void LinkSession::SetRealTrajectory(RealTrajectory q_d) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->pending_real = std::move(q_d);
  impl_->pending_trajectory = nullptr;
}

bool LinkSession::StartExecute(std::string* why) {
  Impl& m = *impl_;
  std::unique_lock<std::mutex> lock(m.mutex);
  const auto fail = [&](const char* text) {
    if (why) *why = text;
    return false;
  };
  if (m.snap.state != LinkState::kEnabled) return fail("not enabled");
  if (m.mode != LinkMode::kExecute) return fail("mode is not execute");
  if (!m.pending_trajectory && !m.pending_real) return fail("no trajectory (SetTrajectory)");
  m.req_start = true;
  m.changed.wait_for(lock, std::chrono::seconds(1), [&] {
    return m.snap.execute_phase == ExecutePhase::kApproach ||
           m.snap.execute_phase == ExecutePhase::kRunning || m.snap.state != LinkState::kEnabled;
  });
  if (m.snap.state != LinkState::kEnabled) return fail("the link left the enabled state");
  return true;
}

LinkSnapshot LinkSession::Snapshot() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  LinkSnapshot s = impl_->snap;
  s.mode = impl_->mode;
  return s;
}

void LinkSession::DrainSamples(std::vector<LinkSample>* out) {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.mutex);
  const std::size_t start = (m.sample_head + kSampleCapacity - m.sample_count) % kSampleCapacity;
  for (std::size_t i = 0; i < m.sample_count; ++i)
    out->push_back(m.samples[(start + i) % kSampleCapacity]);
  m.sample_count = 0;
}

void LinkSession::DrainEvents(std::vector<LinkEvent>* out) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  out->insert(out->end(), impl_->events.begin(), impl_->events.end());
  impl_->events.clear();
}

BoardEmulator* LinkSession::Emulator() { return impl_->emulator.get(); }

}  // namespace armlab::link
