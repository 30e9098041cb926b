// BoardEmulator: the upper controller board of the Seed Noid R7F on a pseudo-terminal. A
// thread owns the pty master and answers the frames of frame.h like the board: 30 int16
// slots that move toward their 0x14 targets within the commanded time (the other slots
// linearly in wire units; the right arm's slots 3..9 in joint space under the real velocity
// limits, through the same StrokeModel as the link, so wire round trips are exact); status
// words; a log of every frame received, and an audit of that log (no target outside the
// joint limits, none faster than the velocity limits, no jump from the measured pose at the
// first command after servo on).
//
// Faults, at given times (s since the first frame received), in a spec such as
//   "no_reply@1.5,estop@3+0.5"     KIND@START[+DURATION][:PARAM], comma separated
// Without +DURATION a fault lasts to the end. Kinds:
//   no_reply          the board stops answering
//   late_reply[:s]    answers PARAM s late (default 0.1)
//   bad_checksum      answers with a corrupt SUM byte
//   truncated         sends only the first half of each answer
//   garbage           prefixes each answer with random bytes (the reader must resynchronise)
//   estop             status: connection + calibration bits (emergency stop pressed)
//   step_out          status: step-out bit (latched until 0x52 NUM 0xFF)
//   temperature[:C]   status: temperature bit; 0x43 reports PARAM deg C (default 80)
//   protective_stop   status: protective-stop bit
//   power             status: power bit
//   hangup            closes the pty (the port disappears)
#pragma once

#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "engine/link/frame.h"
#include "engine/link/real_limits.h"
#include "engine/link/stroke.h"
#include "engine/rt/realtime.h"

namespace armlab::link {

enum class FaultKind : std::uint8_t {
  kNoReply,
  kLateReply,
  kBadChecksum,
  kTruncated,
  kGarbage,
  kEstop,
  kStepOut,
  kTemperature,
  kProtectiveStop,
  kPower,
  kHangUp,
};
constexpr int kFaultKinds = 11;
const char* ToString(FaultKind kind);

struct Fault {
  FaultKind kind = FaultKind::kNoReply;
  double at_s = 0.0;
  double duration_s = std::numeric_limits<double>::infinity();
  double param = 0.0;  // late_reply: delay (s); temperature: deg C
};
// Throws LinkError naming the bad token.
std::vector<Fault> ParseFaultSpec(const std::string& spec);

struct EmulatorConfig {
  std::string faults;      // fault spec (above)
  std::string tables_dir;  // empty: StrokeModel::BuiltinLinear()
  // Power-on pose of the right arm (rad): arm slightly abducted, elbow bent.
  RealJoints initial_pose = {0.0, -0.2, 0.0, -0.8, 0.0, 0.0, 0.0};
  std::uint64_t seed = 1;     // for the garbage fault
  bool answers_servo = true;  // false: a board that does not answer 0x21 (the link copes)
  int realtime_priority = 0;  // SCHED_FIFO priority of the emulator thread when permitted
  // Frames the log keeps (the newest; older ones are dropped, a ring). The audit counts every
  // frame received whatever this is, so a night-long session's memory stays flat. 65536
  // frames: 22 min at 50 Hz, about 9 MB at most; memory grows only as frames arrive.
  std::size_t log_capacity = 1 << 16;
  // The link's end: false, a pseudo-terminal (device() is its path, for any serial client);
  // true, one end of a socket pair for a link in this process (TakeClientFd()). A pty's bytes
  // go through a kernel worker thread at normal priority, whatever the two ends' SCHED_FIFO: on
  // a host with both cores busy it held replies up to 78 ms (measured), past the link's 2-period
  // watchdog. A socket pair's write reaches the reader directly, in the writer's context.
  bool socket_pair = false;
};

// One record per frame received.
struct EmulatorFrame {
  double t_s = 0.0;  // since the first frame received
  std::uint8_t cmd = 0;
  std::uint8_t num = 0;
  bool servo_on = false;        // arm servo state when the frame arrived
  bool motion = false;          // a 0x14 that set new arm targets
  bool first_motion = false;    // the first motion command since the servo went on
  std::uint16_t time_10ms = 0;  // 0x14 move time
  RealJoints target{};          // 0x14 arm targets, decoded
  RealJoints measured{};        // the emulated arm's pose when the frame arrived
  std::uint32_t faults = 0;     // bit i: FaultKind i active for the answer
};

struct EmulatorAudit {
  std::size_t frames = 0;
  std::size_t motion_commands = 0;
  std::size_t outside_limits = 0;   // targets beyond the joint limits
  std::size_t too_fast = 0;         // |target - previous target| > v_max * move time
  std::size_t jumps = 0;            // first target after servo on too far from the pose
  std::size_t while_servo_off = 0;  // motion commands with the servo off
  std::size_t non_finite = 0;       // (cannot happen on the wire; kept for completeness)
  double max_speed_ratio = 0.0;     // max over commands and joints of step / (v_max * time)
                                    // (rate-limited steps only: not the first after servo on)
  double max_jump_ratio = 0.0;      // the same for the first step from the measured pose
  std::string first_violation;      // empty when none
  bool ok() const {
    return outside_limits == 0 && too_fast == 0 && jumps == 0 && while_servo_off == 0;
  }
};

class BoardEmulator {
 public:
  explicit BoardEmulator(EmulatorConfig config = {});  // throws LinkError (spec, tables)
  ~BoardEmulator();
  BoardEmulator(const BoardEmulator&) = delete;
  BoardEmulator& operator=(const BoardEmulator&) = delete;

  // Opens the pty (or the socket pair) and starts the thread. Throws LinkError.
  void Start();
  void Stop();
  // The pty's path, or "emu (socket pair)".
  const std::string& device() const { return slave_path_; }
  // With EmulatorConfig::socket_pair: the link's end of the pair, once (the caller closes it);
  // -1 otherwise.
  int TakeClientFd() {
    const int fd = client_fd_;
    client_fd_ = -1;
    return fd;
  }
  bool hung_up() const { return hung_up_.load(); }

  // The frames kept (the last log_capacity received), oldest first.
  std::vector<EmulatorFrame> Log() const;
  // Every frame received since Start (also those the log no longer keeps).
  std::size_t FramesReceived() const;
  // The audit covers every frame received (kept up as they arrive, not read from the log).
  // Every bound is exact up to one wire LSB of rounding (StrokeModel::WireLsb at the target):
  // a step beyond v_max * move time + 1 LSB counts as too fast.
  EmulatorAudit Audit() const;
  RealJoints Pose() const;
  bool ServoOn() const;
  // When the fault first affected an answer (s since the first frame), or -1.
  double FaultOnset(FaultKind kind) const;
  // Writes the log (the frames kept) as CSV (time, cmd, targets, measured, faults). Returns
  // false on I/O error.
  bool WriteLogCsv(const std::string& path) const;
  const StrokeModel& stroke_model() const { return model_; }

 private:
  struct Pending {
    double due_s;
    std::size_t size;
    std::array<std::uint8_t, kMaxFrame + 64> bytes;
  };
  void OpenSocketPair();
  void OpenPty();
  void Run();
  void Advance(double t);
  void Handle(const Frame& f, double t);
  std::size_t BuildReply(const Frame& f, std::uint8_t* out, std::size_t cap) const;
  std::uint16_t StatusWord() const;
  bool Active(FaultKind k, double t) const;
  void Transmit(const std::uint8_t* data, std::size_t n);
  void HangUp();
  void Keep(const EmulatorFrame& rec);  // into the log ring and the audit
  void AuditFrame(const EmulatorFrame& r);

  EmulatorConfig config_;
  std::vector<Fault> faults_;
  StrokeModel model_;
  int master_fd_ = -1;
  int slave_keep_fd_ = -1;  // keeps the slave side open so the master never sees EIO
  int client_fd_ = -1;      // the socket pair's other end, until TakeClientFd()
  std::string slave_path_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> hung_up_{false};

  // Guards everything below (shared with the accessors); priority-inheriting, as the emulator
  // thread runs SCHED_FIFO.
  mutable rt::PiMutex mutex_;
  bool started_clock_ = false;
  double t0_ = 0.0;
  SlotValues slots_{};  // raw slot positions (arm slots derived from pose_)
  std::array<double, kSlots> slot_pos_{}, slot_target_{}, slot_speed_{};  // non-arm slots
  RealJoints pose_{};
  RealJoints target_{};
  RealJoints speed_{};  // rad/s toward target_
  bool servo_on_ = false;
  bool armed_since_servo_on_ = false;  // a motion command was received since servo on
  bool step_out_latched_ = false;
  std::vector<EmulatorFrame> log_;  // a ring of at most log_capacity frames
  std::size_t log_head_ = 0;        // the oldest frame once the ring is full
  std::size_t frames_received_ = 0;
  EmulatorAudit audit_;
  bool audit_have_prev_ = false;  // a motion target since the last servo command
  RealJoints audit_prev_target_{};
  std::vector<Pending> pending_;
  std::array<double, kFaultKinds> onset_{};
  std::uint64_t rng_;
  double last_advance_ = 0.0;
};

}  // namespace armlab::link
