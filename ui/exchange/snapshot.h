// What the loop thread and the UI exchange (MuJoCo simulate / Tracy style): the UI edits a plain
// Settings struct and queues one-shot Commands; the loop thread applies both at one sync point per
// tick and publishes a Snapshot plus one PlotSample per tick. Snapshot, Command and PlotSample are
// fixed-size (no allocation on the loop thread) for any joint count up to kMaxJoints; SceneInfo
// is published off the hot path. Eigen only.
#pragma once

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "control/param.h"
#include "engine/model/model.h"
#include "ui/exchange/disturbance.h"

namespace armlab::ui {

// Joint vectors carried by value across threads: up to kMaxJoints joints with the count n
// inside (Eigen's fixed-capacity dynamic vectors: resizing within the cap never allocates).
constexpr int kMaxJoints = 16;
using JointVec = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxJoints, 1>;
// Scope channels per PlotSample (the loop sends the record's scope channels, SceneInfo::channels).
constexpr int kMaxChannels = 256;  // >= the record's scope channels at kMaxJoints
// Gains per controller the snapshot reports back.
constexpr int kMaxParams = 64;

// The loop's pacing, which the UI owns; the loop copies it at its sync point when `version`
// changed. Everything the simulation owns (disturbances, uncertainty, gains) is edited through
// Commands and read back from the Snapshot.
struct Settings {
  uint64_t version = 0;
  double rtf = 1.0;  // desired real-time factor (0.1 .. 20)
  bool as_fast_as_possible = false;
  bool loop_trajectory = true;    // restart (reset) at the end of the trajectory
  bool pause_on_runaway = false;  // the divergence watch pauses the run (Snapshot::watch)
};

// The disturbance settings one widget edits: Disturbance, kDisturbances (disturbance.h).

enum class CommandType : uint8_t {
  kPause,
  kRun,
  kStep,  // one tick while paused
  kReset,
  kSetParam,          // name, value, params_version (of the table the UI drew)
  kSwitchController,  // index into SceneInfo::controller_names; name: gain set (or default)
  kResetWeights,      // the controller's state, after the pending needs-reset gains
  kSetDisturbance,    // index: Disturbance, value
  kSetUncertainty,    // value: nominal model = ScaleInertia(true, 1 + value), applied debounced
  kForceStep,         // the session's interactive force (magnitude, direction, duration)
  kImpulse,
  kLoadScenario,    // path
  kStartRecording,  // path
  kStopRecording,
  kRunLesson,  // index into SceneInfo::lessons, path: its scenario; its A run, then its B run
  // The lesson shown ends (running or finished): the user's session, parked whole when the
  // lesson started (scenario, controller, gains, disturbances, time), comes back as it was.
  kCloseLesson,
  // Ctrl + right-drag: index = body (model.bodies), vec = the grabbed point (body frame), the
  // cursor ray's origin and direction (base frame); index -1 releases.
  kGrab,
  // The timeline (the loop's state ring, app/lab/state_history.h; Snapshot::timeline): show
  // the snapshot nearest `value` (s) while paused, without restoring it (pauses).
  kSeek,
  // index -1 / +1: the snapshot before / after the one shown (pauses); past the newest: live.
  kSeekStep,
  // The session back at the snapshot shown (StateHistory::Restore), then running with the
  // gains, controller and disturbances as they are now; the newer snapshots are dropped.
  kBranch,
};

struct Command {
  CommandType type = CommandType::kPause;
  int index = 0;
  double value = 0.0;
  std::array<char, 48> name{};   // kSetParam: the gain's name
  uint64_t params_version = 0;   // kSetParam: applied only while this table is the active one
  std::array<char, 512> path{};  // for kLoadScenario / kStartRecording
  std::array<double, 9> vec{};   // kGrab: point (body frame), ray origin, ray direction
  // kSetParam: > 0 ramps a real gain linearly from its value to `value` over that much
  // simulated time (a gain set applied mid-run, not a step); 0 sets it at once.
  double ramp_s = 0.0;
  // kSetParam: held as pending (any gain, as a needs-reset one is) and applied by the loop's
  // next Reset, loop pass or Reset weights: "apply at the next reset".
  bool at_reset = false;

  void SetPath(const std::string& p) {
    path.fill('\0');
    std::strncpy(path.data(), p.c_str(), path.size() - 1);
  }
  void SetName(const std::string& n) {
    name.fill('\0');
    std::strncpy(name.data(), n.c_str(), name.size() - 1);
  }
};

// One scope channel: a scalar of the tick record (app/lab/record.h), as the UI sees it.
struct ChannelInfo {
  std::string name;  // "e_3_rad"
  std::string key;   // "e", "tau", "rho_hat", "e_p", ...
  std::string unit;  // "rad", "N m", ...
  int joint = -1;    // 0-based, -1 when not per joint
  int axis = -1;     // 0..2 for x, y, z, -1 otherwise
};

// One tick's scope values: v[i] is SceneInfo::channels[i] (the UI's scopes drain these).
struct PlotSample {
  uint64_t run = 0;                     // Snapshot::run_id of the run it belongs to
  int16_t lesson = -1, lesson_arm = 0;  // Snapshot::lesson, lesson_arm of that run
  double t = 0.0;
  int n = 0;  // channels used
  std::array<float, kMaxChannels> v{};
};

// Metrics since the last reset (Eq. 54 and friends).
struct Metrics {
  std::array<double, 3> rms{};             // Cartesian RMS error (m)
  std::array<double, 3> max{};             // Cartesian max |error| (m)
  std::array<double, 3> mse{};             // Eq. 54: sum(e^2) / n (m^2)
  JointVec joint_rms = JointVec::Zero(0);  // rad, per joint
  double peak_torque = 0.0;                // N m, max |tau_i|
  double chattering = 0.0;                 // mean |tau(k) - tau(k-1)| per joint and tick (N m)
  int64_t samples = 0;
};

// A run that ended (a reset, a loop's pass, a load, a lesson's arm): its final figures.
struct EndedRun {
  uint64_t run_id = 0;
  Metrics metrics;
  double t = 0.0;         // its last tick
  bool finished = false;  // it ran to the end of its trajectory (looped or not)
};
constexpr int kEndedRuns = 16;

// The response metrics of the latest disturbance event (app/lab/events.h), as the loop has
// them: provisional (open) while the event is still observed.
struct EventView {
  bool valid = false;           // there was an event since the reset
  std::array<char, 24> kind{};  // "force_step_on", "impulse", ...
  double t = 0.0;               // when it happened (s)
  double peak_m = 0.0, time_to_peak_s = 0.0, band_m = 0.0;
  double settling_s = 0.0;  // NaN: not (yet) settled
  double iae_m_s = 0.0, itae_m_s2 = 0.0, peak_torque_Nm = 0.0, torque_rms_Nm = 0.0;
  bool open = false;
  int64_t count = 0;  // events since the reset
};
// The run's latest events the snapshot carries (Snapshot::events), for the Runs tab.
constexpr int kMaxEvents = 8;

// The loop's state ring as a timeline: the span of its snapshots (one every 10 ms since the
// run's last reset) and the moment shown (kSeek, kSeekStep), which the UI draws in the 3D
// view (the snapshot's q, p, ... in Snapshot::q etc.) and as a cursor in the scopes.
struct Timeline {
  int64_t count = 0;                      // snapshots kept
  double t_oldest = 0.0, t_newest = 0.0;  // s
  int64_t shown = -1;                     // the snapshot shown (0: the oldest), -1: the live state
  double t_shown = 0.0;                   // its time (the live time when live)
  bool back = false;                      // a snapshot is shown, not the live state
  uint64_t branches = 0;                  // kBranch commands that restored a snapshot
  double branch_t = 0.0;                  // the time the last one restored (s)
  std::array<char, 96> branch_error{};    // why the last kBranch did not restore, or empty
};

// Latest state of the loop, copied out whole.
struct Snapshot {
  uint64_t tick = 0;
  double t = 0.0;         // sim time (s)
  double duration = 0.0;  // of the scenario's trajectory (s)
  bool paused = false;
  bool diverged = false;
  std::array<char, 160> status{};  // why it paused (divergence), or empty
  // The divergence watch (app/loops/sim_loop.h): what ran away in this run and when, or empty.
  std::array<char, 160> watch{};
  int dof = 0;
  JointVec q = JointVec::Zero(0), q_d = JointVec::Zero(0), tau = JointVec::Zero(0);
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), p_d = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity(), R_d = Eigen::Matrix3d::Identity();
  Eigen::Vector3d f_ext = Eigen::Vector3d::Zero();  // applied EE force, base frame (N)
  // The grab spring of the last tick (the record's f_ext_link): force (N), its point (base
  // frame), the body it pulls (-1: none).
  Eigen::Vector3d f_link = Eigen::Vector3d::Zero(), p_link = Eigen::Vector3d::Zero();
  int link_body = -1;
  int controller = 0;
  Metrics metrics;
  EventView last_event;
  // The run's events, oldest first: the last kMaxEvents of them (last_event is the newest).
  std::array<EventView, kMaxEvents> events{};
  int n_events = 0;
  Timeline timeline;
  bool finished = false;  // trajectory over (not looping)
  bool loading = false;   // building a session (IK of the reference)
  // Pacing.
  double rtf_desired = 1.0;
  double rtf_measured = 0.0;  // over the last second of running
  int64_t late_ticks = 0;     // ticks that started > 1 period after their schedule
  double lateness_p99_ms = 0.0;
  double tick_compute_ms = 0.0;           // mean physics+control time of one tick
  int64_t force_steps = 0, impulses = 0;  // one-shot injections since start
  double max_force_N = 0.0;               // largest |f_ext| applied since start
  bool recording = false;
  int64_t recorded_rows = 0;
  // The disturbance state as the session has it (index: Disturbance).
  std::array<double, kDisturbances> disturbance{};
  double uncertainty = 0.0;          // of the controller's nominal model now
  double uncertainty_pending = 0.0;  // asked for, applied after the slider rests
  bool uncertainty_is_pending = false;
  uint64_t params_version = 0;  // the active parameter table (changes on a switch or load)
  int lesson = -1;              // index into SceneInfo::lessons while one runs, else -1
  bool lesson_parked = false;   // a lesson (running or finished) holds the user's session aside
  int lesson_arm = 0;           // 0: its A run, 1: its B run
  uint64_t run_id = 0;          // changes whenever a new run starts (reset, load, loop, lesson arm)
  // The runs that ended last, newest first (run_id 0: none), with their final metrics and
  // time: as fast as possible several short passes can end between two frames the window draws.
  std::array<EndedRun, kEndedRuns> ended{};
  // The gains as the loop has them (SceneInfo::params order), and what a reset will apply.
  int n_params = 0;
  std::array<double, kMaxParams> param_value{};
  std::array<double, kMaxParams> param_pending{};  // valid where param_is_pending
  std::array<bool, kMaxParams> param_is_pending{};
  // The acknowledgement of the latest SetParam: what was applied, clamped or rejected.
  struct ParamAck {
    uint64_t seq = 0;  // counts SetParam commands handled
    std::array<char, 48> name{};
    double requested = 0.0, value = 0.0;
    std::array<char, 40> status{};  // "applied", "clamped", "at the next reset", "rejected: ..."
  } ack;
};

// Single-producer single-consumer lock-free ring (the loop pushes, the UI pops).
template <typename T, size_t N>
class SpscRing {
  static_assert((N & (N - 1)) == 0, "N must be a power of two");

 public:
  bool Push(const T& v) {  // producer; false when full (the item is dropped)
    const size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= N) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    buf_[head & (N - 1)] = v;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }
  bool Pop(T& v) {  // consumer
    const size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    v = buf_[tail & (N - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }
  uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  // Items waiting (exact for the producer; the consumer may have taken some meanwhile).
  size_t Size() const {
    return head_.load(std::memory_order_relaxed) - tail_.load(std::memory_order_acquire);
  }
  static constexpr size_t capacity() { return N; }

 private:
  std::array<T, N> buf_{};
  alignas(64) std::atomic<size_t> head_{0};
  alignas(64) std::atomic<size_t> tail_{0};
  std::atomic<uint64_t> dropped_{0};
};

// A controller tunable as the UI sees it: its declaration (control/param.h) without the
// pointer, and its value.
using ParamKind = control::ParamKind;
struct ParamView {
  std::string name, help, unit;
  double value = 0.0, min = 0.0, max = 1.0;
  bool log_scale = false, needs_reset = false;
  ParamKind kind = ParamKind::kReal;
  std::string group;                 // "sliding surface", "robust term", "observer", ...
  std::vector<std::string> choices;  // kEnum: names of 0, 1, ...
  bool pending = false;              // a value waiting for Reset (needs-reset, or at_reset)
  double pending_value = 0.0;
};

// A guided experiment as the UI shows it (app/lab/lessons.h).
struct LessonInfo {
  std::string name, title, caption;  // caption: two lines
  std::string scenario;              // below assets/ (Command::path carries the full path)
  std::string label_a, label_b;
  double window_s = 0.0, t_end_s = 0.0;  // a millisecond view to show (0: the usual window)
};

// Slow-changing description the loop publishes when it changes (under a mutex, off the hot path).
struct SceneInfo {
  uint64_t version = 0;
  std::string scenario_path;
  std::shared_ptr<const ArmModel> model;  // the simulated (true) model, gravity set
  bool real_arm = false;  // the real 7-joint right arm (link::IsRealArm): Execute streams its run
  std::vector<std::string> controller_names;
  int dof = 0;
  std::vector<ParamView> params;               // of the active controller
  uint64_t params_version = 0;                 // of that table (Command::params_version)
  std::vector<ChannelInfo> channels;           // what PlotSample::v carries
  std::vector<LessonInfo> lessons;             // the Lessons menu
  std::vector<std::string> disturbance_names;  // Snapshot::disturbance's, as the state dump's
  std::vector<Eigen::Vector3d> path_d;         // desired Cartesian path, base frame
  std::vector<Eigen::VectorXd> q_d;            // desired joints per tick (for the robot link)
  double dt = 0.001;
  std::string gain_set;          // of the active controller: "default", "paper"
  bool loop_trajectory = false;  // the scenario asks for a looped trajectory
  std::string error;             // last load error (the previous session keeps running)
};

}  // namespace armlab::ui
