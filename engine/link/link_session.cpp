#include "engine/link/link_session.h"

#include <pthread.h>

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
#include "engine/rt/realtime.h"

namespace armlab::link {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::size_t kSampleCapacity = 1 << 14;
constexpr std::size_t kRttWindow = 4096;
constexpr std::size_t kEventCapacity = 1024;  // undrained events kept (the newest)
constexpr double kRateMargin = 0.98;          // command steps at 98% of the velocity limits
constexpr double kReplyWindow = 0.9;          // of the period: time to wait for a reply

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

// "<what>: state hung up (port hung up: ...)": what happened, for people.
std::string StateText(const LinkSnapshot& snap, const char* what) {
  std::string text = std::string(what) + ": state " + ToString(snap.state);
  if (snap.alarm && !snap.alarm_reason.empty()) text += " (" + snap.alarm_reason + ")";
  return text;
}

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
  // Priority-inheriting: the link thread (SCHED_FIFO) shares it with the callers' threads.
  mutable rt::PiMutex mutex;
  std::condition_variable_any changed;
  LinkSnapshot snap;
  bool req_enable = false, req_disable = false, req_clear = false, req_start = false;
  // Enable() asks (enable_asked), the thread answers (enable_answered, enable_ok, enable_why);
  // a caller that gives up sets enable_cancel so that a late confirmation cannot turn the
  // servo on behind its back.
  std::uint64_t enable_asked = 0, enable_answered = 0;
  bool enable_ok = false, enable_cancel = false;
  std::string enable_why;
  LinkMode mode = LinkMode::kMonitor;
  DhJoints mirror_target = DhJoints::Zero();
  bool have_mirror_target = false;
  DesiredTrajectory pending_trajectory;
  RealTrajectory pending_real;
  std::vector<LinkSample> samples;  // ring
  std::size_t sample_head = 0, sample_count = 0;
  std::vector<LinkEvent> events;  // at most kEventCapacity, the newest
  std::uint64_t events_dropped = 0;

  // --- link thread only ---
  FrameParser parser{FrameParser::Side::kReplies};
  std::array<std::uint8_t, kMaxFrame> tx{};
  std::array<std::uint8_t, 512> rx{};
  LinkState state = LinkState::kDisconnected;
  bool servo_on = false;
  bool probe = false;             // after a missed reply: read (0x41) instead of moving
  bool servo_request_on = false;  // the last 0x21 sent
  bool servo_confirm = false;     // 0x21 unanswered: apply it on the next valid read
  bool enable_pending = false;    // servo on sent for Enable(), not yet confirmed
  bool send_servo_off = false;    // an abandoned enable: servo off at the next tick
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

  struct Requests {
    bool enable = false, disable = false, clear = false, start = false, cancel_enable = false;
  };
  struct Outgoing {  // this tick's frame, encoded in tx
    std::uint8_t cmd = kCmdReadPositions;
    std::size_t n = 0;
    bool motion = false;
  };

  double Now() const { return Seconds(Clock::now() - t_connect); }
  void Event(const std::string& text) {     // caller holds the mutex
    if (events.size() >= kEventCapacity) {  // nobody drains: drop the oldest, say how many
      events.erase(events.begin());
      ++events_dropped;
    }
    events.push_back({Now(), text});
  }
  void EventLocked(const std::string& text) {
    std::lock_guard<rt::PiMutex> lock(mutex);
    Event(text);
  }

  // One request/reply exchange. Returns true with *reply on a valid reply of the same
  // command; on failure *detail names what was seen. Sets hung_up on a port hang-up.
  bool Exchange(std::size_t n, std::uint8_t cmd, double window_s, Frame* reply, double* rtt,
                const char** detail, bool* hung_up);
  std::string OpenPort(const LinkConfig& c);
  void Run();
  void SetUpScheduling();
  void ServoOffOnExit();

  // The steps of one tick, in order.
  void Tick();
  Requests TakeRequests();
  void StartExecuteIfAsked(const Requests& r);
  Outgoing ChooseCommand(const Requests& r, LinkSample* s);
  bool ComputeTarget(RealJoints* q_target);
  bool ExecuteTarget(RealJoints* q_real, DhJoints* q_dh);
  bool LimitCommand(RealJoints* q_target, double dt, SlotValues* slots);
  void AdvanceExecutePhase(bool saturated, LinkSample* s);
  void OnHangUp(const char* detail);
  void OnReply(const Frame& reply, double rtt, const Requests& r, LinkSample* s);
  bool ApplyServoAnswer();
  void OnMiss(const Outgoing& out, const char* detail);
  void Publish(LinkSample* s);

  void RaiseAlarm(const char* reason);
  void AbandonEnable(const std::string& why);
  void AnswerEnable(bool ok, const std::string& why);
  void UpdateRttStats();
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
        const std::uint64_t stray = parser.garbage_bytes() - garbage0;
        if (stray > 0) {  // accepted after resynchronising: counted and said once
          if (stats.resynced_replies == 0) {
            EventLocked("stray bytes before a reply (" + std::to_string(stray) +
                        "); the reader resynchronised and accepted it");
          }
          stats.stray_bytes += stray;
          ++stats.resynced_replies;
        }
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
  stats.stray_bytes += parser.garbage_bytes() - garbage0;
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

void LinkSession::Impl::AnswerEnable(bool ok, const std::string& why) {
  std::lock_guard<rt::PiMutex> lock(mutex);
  // The caller woken by this answer reads the snapshot next: it must show the state the
  // answer is about (enabled, or the alarm that failed it), not last tick's.
  snap.state = state;
  snap.servo_on = servo_on;
  enable_answered = enable_asked;
  enable_ok = ok;
  enable_why = why;
  changed.notify_all();
}

// An Enable() that cannot complete: forget the unconfirmed servo on (a later read must not
// turn the servo on), send servo off at the next tick, and answer the caller.
void LinkSession::Impl::AbandonEnable(const std::string& why) {
  if (!enable_pending) return;
  enable_pending = false;
  if (servo_request_on) {
    servo_confirm = false;
    send_servo_off = true;
  }
  AnswerEnable(false, why);
}

void LinkSession::Impl::RaiseAlarm(const char* reason) {
  state = LinkState::kAlarm;
  phase = phase == ExecutePhase::kIdle ? phase : ExecutePhase::kDone;
  {
    // The snapshot shows the alarm before a waiting Enable() is answered: a caller woken by
    // the answer must see the state that failed it.
    std::lock_guard<rt::PiMutex> lock(mutex);
    stats.alarm_tick = tick;
    snap.alarm = true;
    snap.alarm_reason = reason;
    snap.state = state;
    snap.execute_phase = phase;
    Event(std::string("alarm: ") + reason + "; streaming stopped, holding the last target");
    changed.notify_all();
  }
  AbandonEnable(std::string("alarm: ") + reason);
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

// The execute phase's desired joints at this tick, from the real-joint trajectory (the
// simulated real arm) or the D-H one (mapped to the real joints); false: nothing to move. The
// running phase ends, holding, when the trajectory does.
bool LinkSession::Impl::ExecuteTarget(RealJoints* q_real, DhJoints* q_dh) {
  if (phase != ExecutePhase::kApproach && phase != ExecutePhase::kRunning) return false;
  const double t = phase == ExecutePhase::kApproach ? 0.0 : static_cast<double>(run_ticks) * period;
  bool have = false;
  if (real_trajectory) {
    have = real_trajectory(t, q_real);
    if (have) *q_dh = ToDh(*q_real);
  } else {
    have = trajectory(t, q_dh);
    if (have) *q_real = ToReal(*q_dh);
  }
  if (!have && phase == ExecutePhase::kRunning) {
    phase = ExecutePhase::kDone;
    EventLocked("execute: trajectory finished; holding");
  }
  return have;
}

bool LinkSession::Impl::ComputeTarget(RealJoints* q_target) {
  // Desired joints for this tick (mirror target or execute trajectory); false: hold.
  DhJoints q_d = q_des_dh;
  RealJoints q_r = q_des_real;
  bool have = false;
  LinkMode m;
  {
    std::lock_guard<rt::PiMutex> lock(mutex);
    m = mode;
    if (m == LinkMode::kMirror && have_mirror_target) {
      q_d = mirror_target;
      have = true;
    }
  }
  if (have) q_r = ToReal(q_d);
  if (m == LinkMode::kExecute && (real_trajectory || trajectory)) have = ExecuteTarget(&q_r, &q_d);
  if (!have || m == LinkMode::kMonitor) return false;
  bool finite = AllFinite(q_d);
  for (double v : q_r) finite = finite && std::isfinite(v);
  if (!finite) {
    if (!warned_non_finite) EventLocked("non-finite desired joints ignored; holding");
    warned_non_finite = true;
    return false;
  }
  warned_non_finite = false;
  q_des_dh = q_d;
  q_des_real = q_r;
  *q_target = q_r;
  return true;
}

// Safety: clamps to the joint limits and limits each joint's step from the last command to
// kRateMargin v_max dt, checked on what the board will decode (after rounding to the wire), so
// that rounding never adds speed: a joint whose decoded step is too long is pulled back toward
// the last command and encoded again. Writes the slots; returns true when a joint was limited.
bool LinkSession::Impl::LimitCommand(RealJoints* q_target, double dt, SlotValues* slots) {
  RealJoints& q = *q_target;
  RealJoints step_max{};
  bool saturated = false;
  for (int j = 0; j < kRealJoints; ++j) {
    const double target = std::clamp(q[j], kRealLower[j], kRealUpper[j]);
    step_max[j] = kRateMargin * kRealVelocity[j] * dt;
    const double d = target - q_cmd[j];
    if (std::abs(d) > step_max[j]) saturated = true;
    q[j] = q_cmd[j] + std::clamp(d, -step_max[j], step_max[j]);
  }
  // A pull-back shorter than the wire's quantum changes nothing, so it grows from 1 % of the
  // step bound (plus the excess) to the whole step; the last pass only checks.
  constexpr int kPasses = 10;
  for (int pass = 0; pass <= kPasses; ++pass) {
    slots->fill(kSlotKeep);
    model.ToSlots(q, slots);
    const RealJoints got = model.FromSlots(*slots);
    bool fits = true;
    for (int j = 0; j < kRealJoints; ++j) {
      double excess = std::abs(got[j] - q_cmd[j]) - step_max[j];
      if (q_cmd[j] >= kRealLower[j] && q_cmd[j] <= kRealUpper[j])  // pulling back helps
        excess = std::max({excess, got[j] - kRealUpper[j], kRealLower[j] - got[j]});
      if (excess <= 0.0) continue;
      fits = false;
      if (pass == kPasses) break;
      const double back =
          std::min(std::abs(q[j] - q_cmd[j]), excess + 0.01 * step_max[j] * (1 << pass) + 1e-12);
      q[j] -= std::copysign(back, q[j] - q_cmd[j]);
    }
    if (fits) return saturated;
  }
  // Rounding could not be tamed (cannot happen with monotonic tables): hold the last command.
  q = q_cmd;
  slots->fill(kSlotKeep);
  model.ToSlots(q, slots);
  return true;
}

void LinkSession::Impl::AdvanceExecutePhase(bool saturated, LinkSample* s) {
  if (phase == ExecutePhase::kApproach) {
    settled_ticks = saturated ? 0 : settled_ticks + 1;
    if (settled_ticks >= 2) {
      phase = ExecutePhase::kRunning;
      run_ticks = 0;
      EventLocked("execute: running q_d(t)");
    }
  } else if (phase == ExecutePhase::kRunning) {
    s->execute_time_s = static_cast<double>(run_ticks) * period;
    ++run_ticks;
  }
}

LinkSession::Impl::Requests LinkSession::Impl::TakeRequests() {
  Requests r;
  std::lock_guard<rt::PiMutex> lock(mutex);
  r.enable = req_enable;
  r.disable = req_disable;
  r.clear = req_clear;
  r.start = req_start;
  r.cancel_enable = enable_cancel;
  req_enable = req_disable = req_clear = req_start = enable_cancel = false;
  if (r.start) {
    trajectory = pending_trajectory;
    real_trajectory = pending_real;
  }
  return r;
}

void LinkSession::Impl::StartExecuteIfAsked(const Requests& r) {
  if (r.start && state == LinkState::kEnabled && (trajectory || real_trajectory)) {
    phase = ExecutePhase::kApproach;
    settled_ticks = 0;
    run_ticks = 0;
    EventLocked("execute: approaching q_d(0)");
  }
}

LinkSession::Impl::Outgoing LinkSession::Impl::ChooseCommand(const Requests& r, LinkSample* s) {
  Outgoing out;
  if (r.cancel_enable) {
    // Enable() gave up waiting: whatever the board did, end with the servo off.
    if (servo_on) send_servo_off = true;
    AbandonEnable("cancelled: no confirmation in time");
  }
  if (r.disable && enable_pending) AbandonEnable("disabled before the servo came on");
  if ((r.disable && servo_on) || send_servo_off) {
    out.cmd = kCmdServo;
    out.n = EncodeArmServo(false, tx.data(), tx.size());
    servo_request_on = false;
    send_servo_off = false;
  } else if (r.enable && state == LinkState::kConnected && meas_valid) {
    out.cmd = kCmdServo;
    out.n = EncodeArmServo(true, tx.data(), tx.size());
    servo_request_on = true;
    enable_pending = true;
  } else if (r.enable) {
    if (state == LinkState::kEnabled) {
      AnswerEnable(true, "");
    } else {
      std::string why = std::string("state ") + ToString(state);
      if (state == LinkState::kAlarm) {
        std::lock_guard<rt::PiMutex> lock(mutex);
        why += ": " + snap.alarm_reason;
      } else if (!meas_valid) {
        why += ": no measured pose";
      }
      AnswerEnable(false, why);
    }
  } else if (r.clear) {
    out.cmd = kCmdStatus;
    out.n = EncodeRequest(out.cmd, 0xFF, tx.data(), tx.size());
  } else if (state == LinkState::kEnabled && !probe && !servo_confirm) {
    RealJoints q_target;
    if (ComputeTarget(&q_target)) {
      const double tau = 0.01 * time_10ms;
      const double since =
          sent_motion_since_enable ? Seconds(Clock::now() - last_motion_send) : tau;
      SlotValues slots;
      const bool saturated = LimitCommand(&q_target, std::max(0.0, std::min(tau, since)), &slots);
      out.cmd = kCmdMoveAll;
      out.n = EncodeMoveAll(slots, time_10ms, tx.data(), tx.size());
      out.motion = true;
      q_cmd = model.FromSlots(slots);  // what the board will decode
      last_motion_send = Clock::now();
      sent_motion_since_enable = true;
      AdvanceExecutePhase(saturated, s);
    }
  }
  if (out.n == 0) {
    out.cmd = kCmdReadPositions;
    out.n = EncodeRequest(out.cmd, 0, tx.data(), tx.size());
  }
  return out;
}

void LinkSession::Impl::OnHangUp(const char* detail) {
  char text[256];
  std::snprintf(text, sizeof(text), "port hung up: %s (%s); the session is over, reconnect",
                port.path().c_str(), detail);
  port.Close();
  state = LinkState::kHungUp;
  servo_on = false;
  if (phase != ExecutePhase::kIdle) phase = ExecutePhase::kDone;
  AbandonEnable(text);
  send_servo_off = false;
  std::lock_guard<rt::PiMutex> lock(mutex);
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
}

// Servo on/off takes effect on the 0x21 answer, or, for a board that does not answer 0x21, on
// the next valid read. Returns true when a servo on was confirmed.
bool LinkSession::Impl::ApplyServoAnswer() {
  servo_confirm = false;
  if (!servo_request_on) {
    servo_on = false;
    if (state == LinkState::kEnabled) state = LinkState::kConnected;
    phase = ExecutePhase::kIdle;
    EventLocked("servo off");
    return false;
  }
  servo_on = true;
  state = LinkState::kEnabled;
  q_cmd = q_meas;  // the first command starts from the measured pose
  q_des_dh = ToDh(q_meas);
  q_des_real = q_meas;
  wrist_r_hold = q_meas[kWristR];
  sent_motion_since_enable = false;
  phase = ExecutePhase::kIdle;
  EventLocked("servo on; streaming from the measured pose");
  return true;
}

void LinkSession::Impl::OnReply(const Frame& reply, double rtt, const Requests& r, LinkSample* s) {
  ++stats.replies;
  stats.last_reply_tick = tick;
  consecutive_misses = 0;
  probe = false;
  stats.rtt_last_s = rtt;
  stats.rtt_max_s = std::max(stats.rtt_max_s, rtt);
  rtt_ring[rtt_count % kRttWindow] = rtt;
  ++rtt_count;
  if (rtt_count % 16 == 1) UpdateRttStats();
  s->rtt_s = rtt;
  const std::uint16_t status = reply.Word(kSlots);
  s->status_word = status;
  if (reply.cmd == kCmdMoveAll || reply.cmd == kCmdReadPositions || reply.cmd == kCmdServo) {
    SlotValues slots;
    for (int i = 0; i < kSlots; ++i) slots[i] = static_cast<std::int16_t>(reply.Word(i));
    q_meas = model.FromSlots(slots);
    meas_valid = true;
  }
  bool servo_came_on = false;
  if (reply.cmd == kCmdServo || (servo_confirm && reply.cmd == kCmdReadPositions))
    servo_came_on = ApplyServoAnswer();
  if (reply.cmd == kCmdStatus && r.clear) {
    std::lock_guard<rt::PiMutex> lock(mutex);
    state = LinkState::kConnected;
    snap.alarm = false;
    snap.alarm_reason.clear();
    stats.alarm_tick = -1;
    Event("alarm cleared (board flags cleared with 0x52 NUM 0xFF); enable again to move");
  }
  char text[200];
  if (state != LinkState::kAlarm && StatusAlarm(status, servo_on, text, sizeof(text)))
    RaiseAlarm(text);
  if (servo_came_on && enable_pending) {
    enable_pending = false;
    if (state == LinkState::kEnabled) {
      AnswerEnable(true, "");
    } else {
      AnswerEnable(false, std::string("the servo came on with an alarm: ") + text);
    }
  }
}

void LinkSession::Impl::OnMiss(const Outgoing& out, const char* detail) {
  ++stats.misses;
  if (out.motion) probe = true;
  if (out.cmd == kCmdServo) {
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
                  out.motion ? "; next tick reads positions to resynchronise" : "");
    EventLocked(text);
  }
}

void LinkSession::Impl::Tick() {
  LinkSample s;
  s.tick = tick;
  s.time_s = Now();
  const Requests r = TakeRequests();
  StartExecuteIfAsked(r);
  const Outgoing out = ChooseCommand(r, &s);
  Frame reply;
  double rtt = 0.0;
  const char* detail = "";
  bool hung_up = false;
  const bool ok = Exchange(out.n, out.cmd, kReplyWindow * period, &reply, &rtt, &detail, &hung_up);
  ++stats.ticks;
  if (hung_up) {
    OnHangUp(detail);
    return;
  }
  if (ok) {
    OnReply(reply, rtt, r, &s);
  } else {
    OnMiss(out, detail);
  }
  s.sent_motion = out.motion;
  Publish(&s);
}

void LinkSession::Impl::Publish(LinkSample* s) {
  s->q_desired = q_des_dh;
  s->q_commanded = ToDh(q_cmd);
  s->q_measured = ToDh(q_meas);
  s->q_desired_real = q_des_real;
  s->q_commanded_real = q_cmd;
  s->q_measured_real = q_meas;
  s->measured_valid = meas_valid;
  std::lock_guard<rt::PiMutex> lock(mutex);
  samples[sample_head] = *s;
  sample_head = (sample_head + 1) % kSampleCapacity;
  sample_count = std::min(sample_count + 1, kSampleCapacity);
  snap.state = state;
  snap.execute_phase = phase;
  snap.execute_time_s = s->execute_time_s >= 0.0 ? s->execute_time_s : snap.execute_time_s;
  snap.time_s = s->time_s;
  snap.servo_on = servo_on;
  snap.measured_valid = meas_valid;
  snap.q_measured = s->q_measured;
  snap.q_commanded = s->q_commanded;
  snap.q_desired = s->q_desired;
  snap.q_measured_real = q_meas;
  if (s->rtt_s >= 0.0) snap.status_word = s->status_word;
  snap.stats = stats;
  changed.notify_all();
}

void LinkSession::Impl::SetUpScheduling() {
  pthread_setname_np(pthread_self(), "armlab-link");  // for top -H, perf, gdb
  if (config.realtime_priority <= 0) return;
  // Real-time scheduling when permitted, so that a busy machine does not starve the link (a
  // stall over 2 periods would trip the watchdog).
  const int rc = rt::SetThreadPriority(config.realtime_priority);
  char text[160];
  if (rc == 0) {
    std::snprintf(text, sizeof(text), "link thread: real-time priority (SCHED_FIFO %d)",
                  config.realtime_priority);
  } else {
    std::snprintf(text, sizeof(text), "link thread: normal priority (SCHED_FIFO not permitted: %s)",
                  std::strerror(rc));
  }
  EventLocked(text);
}

void LinkSession::Impl::ServoOffOnExit() {
  if (!(servo_on || send_servo_off) || !port.IsOpen()) return;
  send_servo_off = false;
  const std::size_t n = EncodeArmServo(false, tx.data(), tx.size());
  Frame reply;
  double rtt;
  const char* detail;
  bool hung;
  const bool ok = Exchange(n, kCmdServo, std::max(0.05, period), &reply, &rtt, &detail, &hung);
  servo_on = false;
  EventLocked(ok ? "servo off (disconnect)" : "servo off sent at disconnect, no reply");
}

void LinkSession::Impl::Run() {
  SetUpScheduling();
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
  AbandonEnable("disconnected");
  ServoOffOnExit();  // best effort
}

LinkSession::LinkSession() : impl_(std::make_unique<Impl>()) {}
LinkSession::LinkSession(const LinkConfig& config)
    : config_(config), impl_(std::make_unique<Impl>()) {}
LinkSession::~LinkSession() { Disconnect(); }

// The device: the given path, or the in-process emulator on its pty or socket pair. Returns the
// port's name. Throws LinkError (the emulator is gone again then).
std::string LinkSession::Impl::OpenPort(const LinkConfig& c) {
  std::string path = c.device;
  if (c.device == "emu") {
    EmulatorConfig ec;
    ec.faults = c.emu_faults;
    ec.tables_dir = c.tables_dir;
    ec.realtime_priority = c.realtime_priority;
    ec.log_capacity = c.emu_log_frames;
    ec.socket_pair = c.emu_socket_pair;
    emulator = std::make_unique<BoardEmulator>(ec);
    emulator->Start();
    path = emulator->device();
  }
  try {
    if (emulator && c.emu_socket_pair) {
      port.Adopt(emulator->TakeClientFd(), path);
    } else {
      port.Open(path);
    }
  } catch (...) {
    emulator.reset();
    throw;
  }
  return path;
}

void LinkSession::Connect(const LinkConfig& config) {
  Disconnect();
  config_ = config;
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
  const std::string path = m.OpenPort(config);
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
    std::lock_guard<rt::PiMutex> lock(m.mutex);
    m.samples.assign(kSampleCapacity, LinkSample{});
    m.sample_head = m.sample_count = 0;
    m.events.clear();
    m.events.reserve(256);
    m.events_dropped = 0;
    m.snap = LinkSnapshot{};
    m.snap.device = path;
    m.snap.tables = m.model.description();
    m.snap.rate_hz = config.rate_hz;
    // The mode stays what the caller chose (SetMode before or after Connect); no motion
    // without Enable() anyway.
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
      std::lock_guard<rt::PiMutex> lock(m.mutex);
      m.snap.state = m.state;
    }
    if (hung)
      throw LinkError("robot link: the port " + path + " hung up during the connect handshake (" +
                      detail + "); check the cable and the board, then connect again");
    throw LinkError("robot link: no valid reply from the board on " + path + " within " +
                    std::to_string(config.connect_timeout_s) + " s (" + detail +
                    "); is it the upper board, powered, at 1 Mbaud?");
  }
  {
    std::lock_guard<rt::PiMutex> lock(m.mutex);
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
  std::lock_guard<rt::PiMutex> lock(m.mutex);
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
  std::unique_lock<rt::PiMutex> lock(m.mutex);
  const auto fail = [&](const std::string& text) {
    if (why) *why = text;
    return false;
  };
  if (m.snap.state == LinkState::kEnabled) return true;
  if (m.snap.state == LinkState::kAlarm) return fail("alarm active: " + m.snap.alarm_reason);
  if (m.snap.state != LinkState::kConnected) return fail(StateText(m.snap, "not connected"));
  if (!m.snap.measured_valid) return fail("no measured pose yet");
  // The thread answers this very request (servo on confirmed, or why not); nothing else that
  // happens meanwhile (an alarm raised and cleared) counts as an answer.
  const std::uint64_t ask = ++m.enable_asked;
  m.req_enable = true;
  const bool answered = m.changed.wait_for(lock, std::chrono::seconds(2), [&] {
    return m.enable_answered >= ask || m.snap.state == LinkState::kDisconnected ||
           m.snap.state == LinkState::kHungUp;
  });
  if (m.enable_answered >= ask) {
    if (m.enable_ok) return true;
    return fail("enable failed: " + m.enable_why);
  }
  m.req_enable = false;
  m.enable_cancel = true;  // a late confirmation must not turn the servo on
  if (!answered) return fail("the board did not acknowledge servo on within 2 s (servo off sent)");
  return fail("enable failed: " + StateText(m.snap, "the link went away"));
}

void LinkSession::Disable() {
  Impl& m = *impl_;
  std::unique_lock<rt::PiMutex> lock(m.mutex);
  if (!m.snap.servo_on) return;
  m.req_disable = true;
  m.changed.wait_for(lock, std::chrono::seconds(1), [&] {
    return !m.snap.servo_on || m.snap.state == LinkState::kHungUp ||
           m.snap.state == LinkState::kDisconnected;
  });
}

bool LinkSession::ClearAlarm(std::string* why) {
  Impl& m = *impl_;
  std::unique_lock<rt::PiMutex> lock(m.mutex);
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
  std::lock_guard<rt::PiMutex> lock(impl_->mutex);
  impl_->mode = mode;
  impl_->snap.mode = mode;
}

void LinkSession::SetDesired(const DhJoints& q_d) {
  std::lock_guard<rt::PiMutex> lock(impl_->mutex);
  impl_->mirror_target = q_d;
  impl_->have_mirror_target = true;
}

void LinkSession::SetTrajectory(DesiredTrajectory q_d) {
  std::lock_guard<rt::PiMutex> lock(impl_->mutex);
  impl_->pending_trajectory = std::move(q_d);
  impl_->pending_real = nullptr;
}

void LinkSession::SetRealTrajectory(RealTrajectory q_d) {
  std::lock_guard<rt::PiMutex> lock(impl_->mutex);
  impl_->pending_real = std::move(q_d);
  impl_->pending_trajectory = nullptr;
}

bool LinkSession::StartExecute(std::string* why) {
  Impl& m = *impl_;
  std::unique_lock<rt::PiMutex> lock(m.mutex);
  const auto fail = [&](const std::string& text) {
    if (why) *why = text;
    return false;
  };
  if (m.snap.state != LinkState::kEnabled) return fail(StateText(m.snap, "not enabled"));
  if (m.mode != LinkMode::kExecute) return fail("mode is not execute");
  if (!m.pending_trajectory && !m.pending_real) return fail("no trajectory (SetTrajectory)");
  m.req_start = true;
  m.changed.wait_for(lock, std::chrono::seconds(1), [&] {
    return m.snap.execute_phase == ExecutePhase::kApproach ||
           m.snap.execute_phase == ExecutePhase::kRunning || m.snap.state != LinkState::kEnabled;
  });
  if (m.snap.state != LinkState::kEnabled)
    return fail("execute did not start: " + StateText(m.snap, "the link left the enabled state"));
  return true;
}

LinkSnapshot LinkSession::Snapshot() const {
  std::lock_guard<rt::PiMutex> lock(impl_->mutex);
  LinkSnapshot s = impl_->snap;
  s.mode = impl_->mode;
  return s;
}

void LinkSession::DrainSamples(std::vector<LinkSample>* out) {
  Impl& m = *impl_;
  std::lock_guard<rt::PiMutex> lock(m.mutex);
  const std::size_t start = (m.sample_head + kSampleCapacity - m.sample_count) % kSampleCapacity;
  for (std::size_t i = 0; i < m.sample_count; ++i)
    out->push_back(m.samples[(start + i) % kSampleCapacity]);
  m.sample_count = 0;
}

void LinkSession::DrainEvents(std::vector<LinkEvent>* out) {
  Impl& m = *impl_;
  std::lock_guard<rt::PiMutex> lock(m.mutex);
  if (m.events_dropped > 0 && !m.events.empty()) {
    out->push_back({m.events.front().time_s, std::to_string(m.events_dropped) +
                                                 " older events dropped (not drained in time)"});
    m.events_dropped = 0;
  }
  out->insert(out->end(), m.events.begin(), m.events.end());
  m.events.clear();
}

BoardEmulator* LinkSession::Emulator() { return impl_->emulator.get(); }

bool LinkSession::Configure(std::string* why) {
  try {
    Connect(config_);
    return true;
  } catch (const LinkError& e) {
    if (why) *why = e.what();
    return false;
  }
}

bool LinkSession::Read(JointState* out) {
  std::lock_guard<rt::PiMutex> lock(impl_->mutex);
  const LinkSnapshot& s = impl_->snap;
  const bool open = s.state != LinkState::kDisconnected && s.state != LinkState::kHungUp;
  if (!open || !s.measured_valid) return false;
  out->t = s.time_s;
  out->q = s.q_measured;
  out->qd.resize(0);
  out->valid = true;
  return true;
}

bool LinkSession::Write(const Eigen::VectorXd& q_d) {
  if (q_d.size() != 6 || !q_d.allFinite()) return false;
  std::lock_guard<rt::PiMutex> lock(impl_->mutex);
  if (impl_->snap.state != LinkState::kEnabled || impl_->mode != LinkMode::kMirror) return false;
  impl_->mirror_target = q_d;
  impl_->have_mirror_target = true;
  return true;
}

RobotLifecycle LinkSession::lifecycle() const {
  std::lock_guard<rt::PiMutex> lock(impl_->mutex);
  switch (impl_->snap.state) {
    case LinkState::kDisconnected:
      return RobotLifecycle::kUnconfigured;
    case LinkState::kConnected:
      return RobotLifecycle::kInactive;
    case LinkState::kEnabled:
      return RobotLifecycle::kActive;
    case LinkState::kAlarm:
    case LinkState::kHungUp:
      return RobotLifecycle::kFault;
  }
  return RobotLifecycle::kFault;
}

std::string LinkSession::StatusText() const {
  std::lock_guard<rt::PiMutex> lock(impl_->mutex);
  return StateText(impl_->snap, ToString(impl_->mode));
}

}  // namespace armlab::link
