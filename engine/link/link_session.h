// LinkSession: the armlab side of the serial link to the Seed Noid R7F upper controller board
// (or to its in-process emulator). Owns the port and a link thread that runs at the link rate
// (50 Hz default, 10..100 Hz): each tick it sends one 0x14 "move all slots within a time"
// frame (or a 0x41 read when not streaming) and reads the measured positions and status back.
//
// Safety rules, enforced inside the link thread, whatever the caller does:
//   - no motion command before Enable(); the first command starts from the measured pose;
//   - every command is clamped to the real joint limits and rate limited to the velocity
//     limits (real_limits.h); a command with NaN or Inf is never sent (the target is ignored);
//   - watchdog: no valid reply within 2 link periods stops streaming, holds the position and
//     raises an alarm naming the reason; so do the status bits (e-stop, protective stop,
//     step-out, temperature, power, ...). The servo stays on while alarmed (servo off would
//     drop the arm under gravity); the board holds the last target;
//   - a hang-up of the port (EIO, POLLHUP, device gone) ends the session (state kHungUp);
//     Connect() again to reconnect;
//   - servo off on Disable(), Disconnect() and destruction, best effort.
//
// Thread safety: every public method may be called from any thread (the GUI's loop, the
// command line); Snapshot(), DrainSamples(), DrainEvents(), SetMode(), SetDesired() and
// SetTrajectory() are cheap copies under a short lock and never block on I/O. Enable(),
// Disable(), ClearAlarm() and StartExecute() hand a request to the link thread and wait for
// its answer (normally one or two link periods, at most 2 s); Connect() does the handshake
// (at most connect_timeout_s); Disconnect() joins the link thread. Connect() and Disconnect()
// may run on a worker thread while another thread polls Snapshot(), but not concurrently with
// each other; Emulator() stays valid until the next Connect(). Joint vectors at this API are
// the paper's six D-H joints (rad); the mapping to r_shoulder_p .. r_wrist_p is R7Mapping::Fitted()
// (engine/r7_mapping.h); r_wrist_r is held.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "engine/link/link_error.h"
#include "engine/link/real_limits.h"
#include "engine/model/robot_interface.h"

namespace armlab::link {

class BoardEmulator;

using DhJoints = Eigen::Matrix<double, 6, 1>;

enum class LinkMode {
  kMonitor,  // read only: measured joints drive a ghost arm; never sends motion
  kMirror,   // follows the latest SetDesired() target at the link rate
  kExecute,  // streams the q_d(t) given to SetTrajectory(), after an approach to q_d(0)
};

enum class LinkState {
  kDisconnected,
  kConnected,  // port open, reading measured joints, servo off, no motion
  kEnabled,    // servo on; streams motion in Mirror / Execute
  kAlarm,      // streaming stopped after a fault (see alarm_reason), holding; ClearAlarm()
  kHungUp,     // the port went away; the session is over; Connect() again
};

const char* ToString(LinkMode mode);
const char* ToString(LinkState state);

struct LinkConfig {
  std::string device = "emu";  // serial device path, or "emu" for the in-process emulator
  std::string tables_dir;      // stroke-table CSV directory; empty: built-in linear model
  double rate_hz = 50.0;       // link rate, 10..100 Hz
  std::string emu_faults;      // fault spec for the in-process emulator (emulator.h)
  // Frames the in-process emulator's log keeps (EmulatorConfig::log_capacity; its audit counts
  // every frame whatever this is).
  std::size_t emu_log_frames = std::size_t{1} << 16;
  // The in-process emulator on a socket pair instead of a pty (EmulatorConfig::socket_pair):
  // the window's emulated robot, whose replies must not wait for the pty's kernel worker on a
  // busy host. `armlab link --device emu` and the link tests keep the pty.
  bool emu_socket_pair = false;
  double connect_timeout_s = 1.0;  // first valid reply at Connect()
  // SCHED_FIFO priority of the link thread (and of the in-process emulator's) when the
  // process may use it; 0: normal scheduling. Without it the link still works, but a host
  // stall longer than 2 link periods trips the watchdog.
  int realtime_priority = 40;
};

// Desired D-H joints at time t (s, from the start of execution). Returns false when the
// trajectory is over (the session then holds the last target; execute_phase becomes kDone).
// It is called from the link thread once per tick: it must be quick, must not block, and must
// only read data nobody else changes (capture an immutable copy of the trajectory).
using DesiredTrajectory = std::function<bool(double t, DhJoints* q_d)>;
// The same in the real joints r_shoulder_p .. r_wrist_r (rad), streamed without the D-H
// mapping (r_wrist_r included): for trajectories of the real arm's own model.
using RealTrajectory = std::function<bool(double t, RealJoints* q_d)>;

struct LinkStats {
  std::uint64_t ticks = 0;       // link periods run since Connect()
  std::uint64_t replies = 0;     // valid replies
  std::uint64_t misses = 0;      // ticks without a valid reply
  std::uint64_t bad_frames = 0;  // replies rejected (checksum, length, command, garbage)
  // Stray bytes the reader skipped to find a frame (line noise, the emulator's garbage
  // fault), also before replies it then accepted, and how many replies came after some.
  std::uint64_t stray_bytes = 0;
  std::uint64_t resynced_replies = 0;
  double rtt_last_s = 0.0;    // round trip of the last valid reply
  double rtt_median_s = 0.0;  // over the last 4096 valid replies
  double rtt_p99_s = 0.0;
  double rtt_max_s = 0.0;
  std::int64_t last_reply_tick = -1;  // tick index of the last valid reply
  std::int64_t alarm_tick = -1;       // tick index at which the alarm was raised
  std::uint64_t overruns = 0;         // ticks that started more than a period late
};

enum class ExecutePhase { kIdle, kApproach, kRunning, kDone };

struct LinkSnapshot {
  LinkState state = LinkState::kDisconnected;
  LinkMode mode = LinkMode::kMonitor;
  ExecutePhase execute_phase = ExecutePhase::kIdle;
  double time_s = 0.0;          // since Connect()
  double execute_time_s = 0.0;  // t of q_d(t) while running
  bool servo_on = false;
  bool measured_valid = false;
  DhJoints q_measured = DhJoints::Zero();   // D-H joints decoded from the last reply
  DhJoints q_commanded = DhJoints::Zero();  // last target sent (after clamp and rate limit)
  DhJoints q_desired = DhJoints::Zero();    // last desired target given by the caller
  RealJoints q_measured_real{};             // r_shoulder_p .. r_wrist_r
  std::uint16_t status_word = 0;            // of the last reply
  LinkStats stats;
  bool alarm = false;
  std::string alarm_reason;   // e.g. "watchdog: no valid reply for 2 link periods (checksum)"
  std::string device;         // the port path (the emulator's pty for "emu")
  std::string board_version;  // from 0x51 at Connect()
  std::string tables;         // which stroke conversion is in use
  double rate_hz = 0.0;
};

// One record per link tick, for plots and CSV logs.
struct LinkSample {
  std::int64_t tick = 0;
  double time_s = 0.0;           // since Connect()
  double execute_time_s = -1.0;  // t of q_d(t) while running, else -1
  DhJoints q_desired = DhJoints::Zero();
  DhJoints q_commanded = DhJoints::Zero();
  DhJoints q_measured = DhJoints::Zero();
  bool measured_valid = false;
  bool sent_motion = false;  // a 0x14 with new targets went out in this tick
  double rtt_s = -1.0;       // round trip of this tick's reply, -1 when none
  std::uint16_t status_word = 0;
  RealJoints q_desired_real{};  // the same three in the real joints r_shoulder_p .. r_wrist_r
  RealJoints q_commanded_real{};
  RealJoints q_measured_real{};
};

struct LinkEvent {
  double time_s = 0.0;
  std::string text;
};

// "<what>: state <state> (<alarm reason>)": what happened, for messages.
std::string StateText(const LinkSnapshot& snap, const char* what);

// The link is also a RobotInterface (engine/model/robot_interface.h) with position commands
// (the paper's six D-H joints): Configure() = Connect(config()), Activate() = Enable(),
// Deactivate() = Disable(), Read() = the measured joints (no velocity: qd is empty),
// Write(q) = SetDesired(q) while enabled in Mirror mode; alarm and hang-up are kFault.
class LinkSession final : public RobotInterface {
 public:
  LinkSession();
  explicit LinkSession(const LinkConfig& config);  // for Configure()
  ~LinkSession() override;                         // Disconnect(): servo off, best effort
  LinkSession(const LinkSession&) = delete;
  LinkSession& operator=(const LinkSession&) = delete;

  // Opens the port (or starts the in-process emulator on a pseudo-terminal), waits for the
  // first valid reply, starts the link thread in kConnected (read only). Throws LinkError
  // with a message naming the device / file on failure (bad tables, no port, no reply).
  void Connect(const LinkConfig& config);
  // Servo off (best effort), stops the thread, closes the port. Safe to call at any time.
  void Disconnect();

  // Servo on; motion starts from the measured pose. Returns false (reason in *why) when not
  // connected, alarmed or without a measured pose.
  bool Enable(std::string* why = nullptr);
  // Stops streaming, holds the position, servo off. Stays connected.
  void Disable();
  // Clears the alarm (sends 0x52 NUM 0xFF to clear the board's flags) and returns to
  // kConnected; Enable() is needed again.
  bool ClearAlarm(std::string* why = nullptr);

  void SetMode(LinkMode mode);
  // Mirror target, typically from the GUI's loop each tick (the last one wins).
  void SetDesired(const DhJoints& q_d);
  // Execute trajectory; takes effect at the next StartExecute().
  void SetTrajectory(DesiredTrajectory q_d);
  // Execute trajectory in the real joints (no D-H mapping); replaces SetTrajectory's.
  void SetRealTrajectory(RealTrajectory q_d);
  // Approach q_d(0) under the velocity limits, then stream q_d(t). Needs kEnabled + kExecute.
  bool StartExecute(std::string* why = nullptr);

  LinkSnapshot Snapshot() const;
  // Moves the samples / events recorded since the last call into *out (appends). The buffer
  // holds the last 16384 samples (5.4 min at 50 Hz), the event list the last 1024 events;
  // older ones are dropped when nobody drains (DrainEvents then says how many, first).
  void DrainSamples(std::vector<LinkSample>* out);
  void DrainEvents(std::vector<LinkEvent>* out);

  // The in-process emulator when device == "emu", else nullptr (tests read its log).
  BoardEmulator* Emulator();

  // The configuration Configure() connects with (the last one given to Connect()).
  const LinkConfig& config() const { return config_; }
  void SetConfig(const LinkConfig& config) { config_ = config; }

  // RobotInterface.
  int dof() const override { return 6; }
  CommandKind command_kind() const override { return CommandKind::kPosition; }
  bool Configure(std::string* why) override;
  bool Activate(std::string* why) override { return Enable(why); }
  void Deactivate() override { Disable(); }
  bool Read(JointState* out) override;
  bool Write(const Eigen::VectorXd& q_d) override;
  RobotLifecycle lifecycle() const override;
  std::string StatusText() const override;

 private:
  LinkConfig config_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::link
