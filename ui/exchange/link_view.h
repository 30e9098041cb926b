// What the robot-link panel exchanges with the link's loop (app/loops/link_loop.h), like
// Snapshot / Command with the simulation loop: the panel reads a LinkView and posts
// LinkCommands; the loop owns the port, the session and their threads. Plain data: no device,
// no thread, no engine/link header here.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "ui/exchange/snapshot.h"

namespace armlab::ui {

using LinkJoints = Eigen::Matrix<double, 6, 1>;      // the paper's six D-H joints (rad)
using RealLinkJoints = Eigen::Matrix<double, 7, 1>;  // the real r_shoulder_p .. r_wrist_r (rad)

enum class LinkCommandType : std::uint8_t {
  kConnect,  // device, tables_dir, rate_hz
  kDisconnect,
  kServoOn,
  kServoOff,
  kSetMode,  // mode
  kExecute,  // model, q_d, dt: the real arm: its last completed simulated run; else q_d
  kClearAlarm,
};
enum class LinkModeChoice : std::uint8_t { kMonitor, kMirror, kExecute };

struct LinkCommand {
  LinkCommandType type = LinkCommandType::kConnect;
  std::string device = "emu", tables_dir;
  double rate_hz = 50.0;
  LinkModeChoice mode = LinkModeChoice::kMonitor;
  std::shared_ptr<const ArmModel> model;                    // kExecute: SceneInfo::model
  std::shared_ptr<const std::vector<Eigen::VectorXd>> q_d;  // kExecute: SceneInfo::q_d, per dt
  double dt = 0.001;
};

struct LinkJointSample {
  double t = 0.0;  // s since connect
  LinkJoints q_desired = LinkJoints::Zero(), q_measured = LinkJoints::Zero();
  // While executing a simulated real arm (LinkView::real_arm): its joints sent this tick and
  // the measured real joints, and their tips (FK of the real model, m).
  bool real = false;
  RealLinkJoints q_sim = RealLinkJoints::Zero(), q_meas = RealLinkJoints::Zero();
  Eigen::Vector3d p_sim = Eigen::Vector3d::Zero(), p_meas = Eigen::Vector3d::Zero();
};

// The gap simulated - measured of a real-arm execute (engine/link/real_arm.h, RealGap): over
// the ticks with a fresh reply, against the simulated joints one tick earlier.
struct LinkGap {
  int ticks = 0;
  RealLinkJoints rms = RealLinkJoints::Zero(), max = RealLinkJoints::Zero();  // rad
  double tip_rms_m = 0.0, tip_max_m = 0.0, tip_rms_same_tick_m = 0.0;
};

struct LinkView {
  bool connected = false;              // port open (connected, enabled or alarm)
  std::string state = "disconnected";  // link::ToString(LinkState)
  std::string mode = "monitor";
  bool servo_on = false;
  bool alarm = false;
  std::string alarm_reason;
  bool busy = false;    // a command is being carried out (connect, servo on, ...)
  std::string message;  // outcome of the last command ("connect: done", or the error)
  std::string device;   // the port (the emulator's pty for "emu")
  std::uint64_t replies = 0, misses = 0;
  double rtt_p99_s = 0.0;
  bool measured_valid = false;
  LinkJoints q_measured = LinkJoints::Zero();  // for the ghost arm
  RealLinkJoints q_measured_real = RealLinkJoints::Zero();
  // The Execute source: the real arm's last completed simulated run ("" when there is none).
  std::string sim_run;
  std::string execute_source;  // what the last Execute streams
  bool real_arm = false;       // the last Execute streams a simulated real arm (no D-H mapping)
  std::string execute_phase = "idle";  // "idle", "approach", "running", "done"
  // Of the last Execute of a D-H q_d: how far it leaves the real joint limits, as `armlab link`
  // says it ("q_d leaves the real joint limits by up to X rad ..."); "" when it stays inside.
  std::string execute_note;
  LinkGap gap;  // of that execute, so far
  // Since the last copy (moved out by LinkChannel::CopyView).
  std::vector<LinkJointSample> samples;
  std::vector<std::string> events;  // "  1.23 s  text"
};

// Implemented by the app's link loop; the panel holds a pointer (null: no link in this build).
class LinkChannel {
 public:
  virtual ~LinkChannel() = default;
  virtual void Post(const LinkCommand& command) = 0;  // never blocks on the device
  // Copies the latest view into *out and moves the new samples and events into it.
  virtual void CopyView(LinkView* out) = 0;
};

}  // namespace armlab::ui
