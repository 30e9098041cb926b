// One simulated experiment: a Scenario turned into a precomputed joint reference (IK), a
// controller on the nominal model, the Bullet plant on the true model, a disturbance schedule,
// running metrics and a preallocated log. Used by the headless commands (armlab run, compare,
// sweep, reproduce) and by the GUI's 1 kHz loop thread.
//
// Threading: a Session is not thread-safe. Call everything from one thread (the loop thread);
// the setters are meant to be called between two Step() calls (the loop's sync point).
// Step() allocates nothing and throws nothing; the constructor, SetController(),
// SetUncertainty() and Reset() allocate and may throw ScenarioError / ModelError.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "app/lab/events.h"
#include "app/lab/learning.h"
#include "app/lab/log.h"
#include "app/lab/metrics.h"
#include "app/lab/record.h"
#include "app/lab/reference.h"
#include "app/lab/scenario.h"
#include "control/controller.h"
#include "engine/model/model.h"
#include "ui/exchange/disturbance.h"

namespace armlab::sim {

struct SessionOptions {
  size_t log_capacity = 0;  // rows; 0 = one per tick of the scenario's duration
  bool log_ring = false;    // overwrite the oldest rows when full (long GUI sessions)
  // Sees every row as it is recorded, and each Reset (a log streamed to disk: log_stream.h);
  // with it a log_capacity of a few rows keeps the session's memory independent of the run.
  LogObserver* log_observer = nullptr;
  // Checked while the constructor builds the reference: Interrupted when it becomes true.
  const std::atomic<bool>* stop = nullptr;
};

// The settings of the disturbance state one GUI widget edits (Session::SetDisturbance). The
// interactive tip force (magnitude, direction, step duration, impulse, held) is the session's
// too: the GUI's buttons only say when. Declared once, with names, units and ranges, in
// ui/exchange/disturbance.h (the types the session's loop and the window exchange).
using DisturbanceField = ui::Disturbance;
const char* ToString(DisturbanceField field);  // "coulomb_Nm", ... (the state dump's names)

// The Ctrl + right-drag spring's default stiffness (N/m). The controllers hold the arm on its
// path against a pull until the joints' torque (10 N m on the R7F) runs out: measured in the
// window (GuiGrab.PausedPullSaysItsForceAndTheForearmFollowsWhenRun, the forearm pulled 60 px
// sideways for 1.5 s on the spiral), the tip left its path by 0.007 mm at 200 N/m (8 N), 0.03
// mm at 1000 N/m (39 N) and 31 mm at 5000 N/m (87 N): only a spring that can pass the joints'
// torque moves the arm visibly, and then the arm follows the cursor closely.
inline constexpr double kDefaultGrabStiffness_N_m = 5000.0;

// What happened to one gain change (the GUI's acknowledgement).
enum class ParamStatus : uint8_t {
  kApplied,   // set as asked
  kClamped,   // set to the nearest value the gain takes (range, integer, switch)
  kDeferred,  // a gain that needs a reset: held until the next Reset()/ResetController()
  kRejected,  // unknown name, or a value that is not a number
};
const char* ToString(ParamStatus status);
struct ParamResult {
  ParamStatus status = ParamStatus::kRejected;
  double value = 0.0;  // the value the gain now has (or will have at the reset)
  int index = -1;      // in Params(), -1 when rejected for an unknown name
};

struct SessionState;  // app/lab/session_state.h

class Session {
 public:
  enum class Status { kRunning, kFinished, kDiverged };

  explicit Session(const Scenario& scenario, const SessionOptions& options = {});
  // With a reference built once and shared (compare, sweep: one IK per trajectory for many
  // runs); it must come from BuildSharedReference of a scenario with the same arm, trajectory,
  // rate and duration (arm, rate and length are checked: ScenarioError otherwise).
  Session(const Scenario& scenario, std::shared_ptr<const Reference> reference,
          const SessionOptions& options = {});
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // One control tick: reference, measurement (+noise), controller Update, plant substeps,
  // metrics, one log row. Returns false (and does nothing) once finished or diverged.
  bool Step();
  // Steps until finished or diverged, or until *stop becomes true (then the status stays
  // kRunning); measures wall time. Returns the final status. Headless runs last duration_s,
  // also when the trajectory loops. each_tick, when given, sees every tick's record.
  // max_ticks >= 0: at most that many ticks (the Python module's batches, between which it
  // checks for Ctrl+C); the wall and CPU times add up over the calls since the last Reset().
  Status RunToEnd(const std::atomic<bool>* stop = nullptr,
                  const std::function<void(const Sample&)>& each_tick = {}, long max_ticks = -1);

  Status status() const { return status_; }
  const std::string& message() const { return metrics_.message; }
  double time() const { return t_; }
  long tick() const { return tick_; }
  int dof() const;

  const Scenario& scenario() const { return scenario_; }
  const ArmModel& true_model() const { return *true_model_; }
  const ArmModel& nominal_model() const { return *nominal_model_; }
  const Reference& reference() const { return *reference_; }
  const Metrics& metrics() const { return metrics_; }  // up to date after every Step()
  // What the networks learned since the last Reset() (app/lab/learning.h).
  const Learning& learning() const { return learning_.result(); }
  // The response metrics of every disturbance event since the last Reset() (events.h); the last
  // one is provisional while it is observed.
  const std::vector<ResponseEvent>& events() const { return events_.events(); }
  const EventTracker& event_tracker() const { return events_; }
  // The next tick starts an event of this kind (a branch point).
  void MarkEvent(EventKind kind) { events_.Mark(kind); }
  // An extra joint torque on the plant from the next tick on (a measurement's excitation,
  // armlab freqresp): added to tau_d, so part of the plant's rho; the controller does not see
  // it. Size dof (another size: none). No allocation.
  void SetInjectedTorque(const Eigen::VectorXd& tau_Nm);
  // An extra tip force (base frame) from the next tick on, added to the tip wrench.
  void SetInjectedTipForce(const Eigen::Vector3d& f_N);
  // A further pass of the task: the finished pass's metrics and learning are kept (passes()),
  // the controller keeps what it learned (gain carry = 1 where it has one), then Reset().
  struct Pass {
    Metrics metrics;
    Learning learning;
  };
  void StartNextPass();
  const std::vector<Pass>& passes() const { return passes_; }
  const Sample& last() const { return sample_; }
  const Log& log() const { return log_; }
  const LogLayout& layout() const { return layout_; }
  void WriteCsv(const std::string& path) const { log_.WriteCsv(path, layout_.names); }

  // --- live settings (between Steps) ---
  control::Controller& controller() { return *controller_; }
  const std::string& controller_name() const { return controller_name_; }
  const std::string& gain_set() const { return gain_set_; }
  // The current controller's parameter table (pointers into its live gains), with kinds and
  // groups as its Params() declares them (control/param.h). Rebuilt by SetController;
  // params_version() then changes.
  const std::vector<control::ParamInfo>& Params() const { return params_; }
  uint64_t params_version() const { return params_version_; }
  int FindParam(const char* name) const;  // index in Params(), -1 when absent; no allocation
  // Sets one gain by name, strictly (headless --set): throws ScenarioError on an unknown name,
  // a value of the wrong kind or out of range. A needs-reset gain resets the controller.
  void SetParam(const std::string& name, double value);
  // The same from text: a bool takes 0/1/true/false, an int an integer, an enum a name or index.
  void SetParamText(const std::string& name, const std::string& text);
  // The GUI's path: never throws, allocates nothing. Clamps into the kind and range; a
  // needs-reset gain is held (kDeferred) until Reset() or ResetController() applies it, and so
  // is any gain with at_reset (the window's "apply at the next reset").
  ParamResult ApplyParam(const char* name, double value, bool at_reset = false);
  // The value a held gain (needs-reset, or applied at_reset) will take at the next reset; false
  // when none is pending.
  bool PendingParam(int index, double* value) const;
  // Resets the controller's own state (weights, observer) at the last measured state, after
  // applying the pending needs-reset gains.
  void ResetController();
  // Switches the controller ("ctc", computed torque, always gets the true model). Kept: time, plant
  // state, reference, metrics, log, disturbances. New: the controller's own state (weights,
  // observer), Reset() on the current measured state; its gains are its gain set's plus the
  // scenario's overrides that name one of its gains.
  void SetController(const std::string& name, const std::string& gain_set = "default");
  // Rebuilds the nominal model as ScaleInertia(true, 1 + uncertainty) and the controller on it;
  // the current gains are carried over, the controller state is reset as in SetController.
  void SetUncertainty(double uncertainty);
  double uncertainty() const { return uncertainty_; }
  // The disturbance state: the one owner of friction, joint torque, noise and the interactive
  // tip force (the GUI edits it through SetDisturbance and draws what Disturbance() reads).
  const Disturbances& disturbances() const { return disturbances_; }
  // Replaces every disturbance parameter (per-joint vectors resized to dof as in a scenario).
  void SetDisturbances(const Disturbances& d);
  // One value for every joint (the GUI's sliders); no allocation. Friction reaches the plant
  // here, not by comparing copies every tick.
  void SetDisturbance(DisturbanceField field, double value);
  double Disturbance(DisturbanceField field) const;  // per-joint fields: the first joint's
  // The interactive force's unit direction (gravity, or its direction), computed on change.
  const Eigen::Vector3d& force_direction() const { return force_unit_; }
  // One-shot injections, relative to the current time.
  void InjectImpulse(const Eigen::Vector3d& impulse_Ns);  // over the next control period
  void InjectForceStep(const Eigen::Vector3d& force_N, double duration_s);
  // The same along force_direction(), with the interactive force's magnitude, duration, impulse.
  void InjectImpulse();
  void InjectForceStep();
  // The mouse perturbation (MuJoCo's Ctrl + right-drag): a spring of stiffness kGrabStiffness
  // (N/m) from the point `point` of body `body` (model.bodies index, body frame) to the nearest
  // point of the ray origin + s dir (base frame), applied every tick through the plant's
  // external wrench (so the plant's rho and rho_lumped include it) and logged in the record's
  // f_ext_link columns, until ReleaseGrab(). No allocation; false (nothing changes) on a body
  // out of range or a non-finite point or ray.
  bool SetGrab(int body, const Eigen::Vector3d& point, const Eigen::Vector3d& origin,
               const Eigen::Vector3d& dir);
  void ReleaseGrab() { grab_.body = -1; }
  int grab_body() const { return grab_.body; }
  // Back to t = 0: plant at q_d(0) + initial offset, controller Reset, metrics and log cleared,
  // noise reseeded, one-shot injections cleared. Gains and disturbance settings are kept.
  // Starts a new timeline().
  void Reset();

  // --- state snapshots (app/lab/session_state.h: what a SessionState holds) ---
  // Saves everything the next Step() reads that is not a setting. with_history = false (the
  // GUI's ring, every 10 ms): the event list and the learning series are kept as their
  // lengths (they only grow), and the open event's samples are left out (the ring keeps them
  // in pieces, SnapshotRing); then no allocation once `out` has been sized by a first save.
  // with_history = true: a self-contained state (a state file, the Python module).
  void SaveState(SessionState* out, bool with_history = false) const;
  // Restores a saved state: the next Step() is bit-identical to the one the saved session
  // would have taken, with this session's settings (gains, disturbance parameters, pacing).
  // Not restored: settings, passes(), the pending needs-reset gains. The log: on the state's
  // own timeline (a rewind of this session) it is cut back to the restored tick's rows;
  // otherwise (a state from a file, another session) it is cleared, and its first row is the
  // next tick's. False, with the reason in *why and nothing changed, for a state of another
  // controller, joint count or rate, of a controller with another state size (a needs-reset
  // gain changed), or without history and not of this timeline. Allocation-free for a state
  // without history.
  bool RestoreState(const SessionState& in, std::string* why = nullptr);
  // Changes at every Reset(), and differs between sessions: snapshots of one timeline share
  // their event and learning histories.
  uint64_t timeline() const { return timeline_; }

 private:
  struct Impl;
  void BuildController(const std::string& name, const std::string& gain_set,
                       const std::vector<std::pair<std::string, double>>* carry);
  void Diverge(const char* reason, int joint);
  void ApplyPendingParams();
  bool ControllerModelIsScaledTruth() const;
  bool SharesPlantKinematics() const;
  // The named steps of one tick (Step() calls them in this order).
  size_t ReferenceIndex() const;
  void Measure(size_t k);
  bool Control();
  // after_control: the controller's diagnostics are this tick's (Step), not last run's (Reset).
  void Truth(size_t k, bool after_control);
  Eigen::Vector3d TipWrench() const;
  void ApplyWrenches(const Eigen::Vector3d& f_tip);
  bool Actuate(const Eigen::Vector3d& f_tip);
  void Score();
  void Record();
  bool CheckState(bool stepped);

  Scenario scenario_;
  SessionOptions options_;
  std::unique_ptr<ArmModel> true_model_, nominal_model_;
  std::shared_ptr<const Reference> reference_;  // read-only, may be shared between sessions
  std::unique_ptr<control::Controller> controller_;
  std::string controller_name_, gain_set_;
  std::vector<control::ParamInfo> params_;
  std::vector<double> pending_value_;  // per param (needs-reset gains held until a reset)
  std::vector<char> pending_;
  uint64_t params_version_ = 0;
  double uncertainty_ = 0.0;
  Disturbances disturbances_;
  struct TipForce {
    double magnitude_N = 10.0, duration_s = 0.5, impulse_Ns = 0.5;
    bool along_gravity = true, held = false;
    Eigen::Vector3d direction{0.0, 0.0, -1.0};
  } tip_force_;
  Eigen::Vector3d force_unit_ = Eigen::Vector3d(0.0, 0.0, -1.0);
  struct GrabSpring {
    int body = -1;  // -1: released
    double stiffness_N_m = kDefaultGrabStiffness_N_m;
    Eigen::Vector3d point = Eigen::Vector3d::Zero();                                   // body frame
    Eigen::Vector3d origin = Eigen::Vector3d::Zero(), dir = Eigen::Vector3d::UnitX();  // base
  } grab_;
  void UpdateTipForce();
  Metrics metrics_;
  // Samples of the path for the learning block's path errors (learning.h).
  static constexpr int kLearningPathSamples = 100;
  LearningPath LearningPathOf(int count) const;
  LearningTracker learning_;
  EventTracker events_;
  std::vector<Pass> passes_;
  Sample sample_;
  LogLayout layout_;
  Log log_;
  Status status_ = Status::kRunning;
  double t_ = 0.0;
  long tick_ = 0;
  uint64_t timeline_ = 0;
  std::unique_ptr<Impl> impl_;  // plant, workspaces, RNG, accumulators
};

}  // namespace armlab::sim
