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
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "control/controller.h"
#include "engine/model/model.h"
#include "engine/sim/learning.h"
#include "engine/sim/record.h"
#include "engine/sim/scenario.h"

namespace armlab::sim {

// The desired joint trajectory at every control tick, computed once before running
// (warm-started IK along the Cartesian path; see reference.cpp).
struct Reference {
  double dt = 0.001;
  std::vector<double> t;                    // tick times, t[k] = k dt
  std::vector<Eigen::VectorXd> q, qd, qdd;  // q_d(t_k) and its derivatives
  std::vector<Eigen::Vector3d> p;           // desired tip position (FK of q_d), base frame
  std::vector<Eigen::Quaterniond> R;        // desired tip orientation
  // IK along the path (Cartesian trajectories): worst residuals, total iterations, time.
  double ik_max_position_error_m = 0.0;
  double ik_max_rotation_error_rad = 0.0;
  long ik_iterations = 0;
  double ik_time_s = 0.0;
  double outside_limits_rad = 0.0;  // how far q_d leaves the model's joint limits (0: inside)
  size_t size() const { return t.size(); }
  // Index of the tick at time t (clamped; wraps when the trajectory loops).
  size_t Index(double time, bool loop) const;
};
// The build stopped because *stop became true (a signal): not bad input, not a result; the
// command writes what exists, marked interrupted. what(): where the build was.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// *stop (when given) is checked at every IK sample: Interrupted within one sample of it. A
// path the IK cannot follow stops at its first unreachable sample (the error names it).
Reference BuildReference(const Scenario& scenario, const ArmModel& model,
                         const std::atomic<bool>* stop = nullptr);
// The reference a Session of this scenario builds (its URDF and gravity), to share between
// sessions that differ only in controller, gains, disturbances or model uncertainty.
std::shared_ptr<const Reference> BuildSharedReference(const Scenario& scenario,
                                                      const std::atomic<bool>* stop = nullptr);
// A reference on disk (engine/sim/reference_file.cpp), for runs in separate processes that
// share a trajectory (armlab sweep's points; `armlab run --reference`). ReferenceKey: every
// input BuildReference reads (the URDF's path and a digest of its contents, base, tip,
// gravity, trajectory, IK settings, rate, duration) as canonical text; two scenarios with the
// same key build bit-identical references. The file holds the key, then the arrays as this
// machine's doubles (a study's nodes share the architecture). ReadReferenceFile returns
// nullptr when the file was built for another key and throws ScenarioError naming the file
// when it is not one WriteReferenceFile wrote (or is truncated). The write is atomic.
std::string ReferenceKey(const Scenario& scenario);
std::string ReferenceFileName(const std::string& key);  // "reference_<digest of key>.bin"
void WriteReferenceFile(const std::string& path, const Reference& ref, const std::string& key);
std::shared_ptr<const Reference> ReadReferenceFile(const std::string& path, const std::string& key);

// Running figures since the last Reset(). Eq. 54: mse_a = sum_k e_a(k)^2 / n, e = p_d - p.
struct Metrics {
  long ticks = 0;
  double sim_time_s = 0.0;
  Eigen::Vector3d mse_m2 = Eigen::Vector3d::Zero();     // mse_x, mse_y, mse_z (m^2)
  Eigen::Vector3d rms_m = Eigen::Vector3d::Zero();      // rms_x, rms_y, rms_z (m)
  Eigen::Vector3d max_abs_m = Eigen::Vector3d::Zero();  // max |e| per axis (m)
  double max_error_m = 0.0;                             // max ||e|| (m)
  double rms_rotation_rad = 0.0;                        // RMS of ||log(R_d R^T)||
  Eigen::VectorXd joint_rms_rad;                        // per joint, e = q_d - q
  Eigen::VectorXd peak_torque_Nm;                       // per joint, max |tau|
  double peak_torque_max_Nm = 0.0;
  // Chattering index: mean over ticks of (1/n) sum_j |tau_j(k) - tau_j(k-1)| (N m per tick).
  double chatter_Nm = 0.0;
  double wall_time_s = 0.0;           // time spent in Step()
  double real_time_factor = 0.0;      // sim_time_s / wall_time_s
  double cpu_time_s = 0.0;            // thread CPU time spent in Step() (robust on a busy machine)
  double real_time_factor_cpu = 0.0;  // sim_time_s / cpu_time_s
  // The observer against the lumped disturbance it estimates (rho_lumped, see LogLayout), per
  // joint, over the ticks after the first kNdoSettle_s: RMS of rho_hat - rho_lumped and of
  // rho_lumped itself (N m). rho_hat is 0 when the controller's observer is off.
  static constexpr double kNdoSettle_s = 0.5;
  Eigen::VectorXd ndo_error_rms_Nm, rho_lumped_rms_Nm;
  bool diverged = false;
  std::string message;  // "diverged at t = ... (reason)" or empty
  // Every scalar figure under its metrics.json name (mse_x, rms_x, max_error, ...).
  std::vector<std::pair<std::string, double>> Named() const;
  // Units of those figures (per-axis ones once, without the axis: "mse", "rms", "max_abs").
  static std::vector<std::pair<std::string, std::string>> Units();
};

// Column layout of the log: one column per Channel of the tick record (engine/sim/record.h),
// SI units in the names. The ints are the first column of each block, for readers by index.
// Joint blocks (see Sample): rho the plant's own disturbance, rho_lumped what the observer
// estimates, f the true f(x) with the friction the plant applied.
struct LogLayout {
  std::vector<Channel> channels;   // the record's scalars, in column order
  std::vector<std::string> names;  // channels[i].name
  int time = 0;
  int q_d = -1, q = -1, qd_d = -1, qd = -1, e = -1;  // first column of each joint block
  int p_d = -1, p = -1, quat_d = -1, quat = -1, e_p = -1, e_rot = -1;                 // Cartesian
  int tau = -1, rho_hat = -1, rho_lumped = -1, rho = -1, f_hat = -1, f = -1, r = -1;  // joints
  int w_norm = -1;                            // 4 columns: M, C, G, F
  int f_ext = -1;                             // 3 columns: applied tip force (N), base frame
  int Column(const std::string& name) const;  // -1 when absent
};
LogLayout MakeLayout(int dof);

// Writes a header and rows of doubles as CSV (10 significant digits, number_format.h): the one
// CSV writer of the project (Log::WriteCsv and the GUI's recorder use it). Throws
// std::runtime_error naming the path.
void WriteCsvHeader(std::FILE* f, const std::vector<std::string>& names);
void WriteCsvRow(std::FILE* f, const double* row, int columns);

// A preallocated table of rows (row-major doubles). Ring buffer when `ring` (the GUI):
// the oldest rows are overwritten; otherwise full means further rows are dropped.
class Log {
 public:
  void Configure(int columns, size_t capacity, bool ring);
  void Clear();
  double* NewRow();  // nullptr when full and not a ring
  size_t rows() const { return count_; }
  int columns() const { return columns_; }
  const double* Row(size_t i) const;  // 0 = oldest kept row
  void WriteCsv(const std::string& path, const std::vector<std::string>& names) const;

 private:
  std::vector<double> data_;
  int columns_ = 0;
  size_t capacity_ = 0, count_ = 0, head_ = 0;
  bool ring_ = false;
};

struct SessionOptions {
  size_t log_capacity = 0;  // rows; 0 = one per tick of the scenario's duration
  bool log_ring = false;    // overwrite the oldest rows when full (long GUI sessions)
  // Checked while the constructor builds the reference: Interrupted when it becomes true.
  const std::atomic<bool>* stop = nullptr;
};

// The settings of the disturbance state one GUI widget edits (Session::SetDisturbance). The
// interactive tip force (magnitude, direction, step duration, impulse, held) is the session's
// too: the GUI's buttons only say when.
enum class DisturbanceField : uint8_t {
  kCoulomb,            // N m, every joint
  kViscous,            // N m s/rad
  kSineAmplitude,      // N m: tau_d = A sin(w t + phase)
  kSineFrequency,      // rad/s
  kTorqueNoise,        // N m std
  kQNoise,             // rad std
  kForceMagnitude,     // N
  kForceAlongGravity,  // 0/1
  kForceDirX,
  kForceDirY,
  kForceDirZ,
  kForceDuration,  // s, of a step
  kImpulse,        // N s
  kForceHeld,      // 0/1: the held force is on
  kGrabStiffness,  // N/m, of the mouse perturbation's spring (SetGrab)
  kCount
};
const char* ToString(DisturbanceField field);  // "coulomb_Nm", ... (the state dump's names)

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
  // also when the trajectory loops.
  Status RunToEnd(const std::atomic<bool>* stop = nullptr);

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
  // What the networks learned since the last Reset() (engine/sim/learning.h).
  const Learning& learning() const { return learning_.result(); }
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
  // groups (control::DescribeParams). Rebuilt by SetController; params_version() then changes.
  const std::vector<control::ParamInfo>& Params() const { return params_; }
  uint64_t params_version() const { return params_version_; }
  int FindParam(const char* name) const;  // index in Params(), -1 when absent; no allocation
  // Sets one gain by name, strictly (headless --set): throws ScenarioError on an unknown name,
  // a value of the wrong kind or out of range. A needs-reset gain resets the controller.
  void SetParam(const std::string& name, double value);
  // The same from text: a bool takes 0/1/true/false, an int an integer, an enum a name or index.
  void SetParamText(const std::string& name, const std::string& text);
  // The GUI's path: never throws, allocates nothing. Clamps into the kind and range; a
  // needs-reset gain is held (kDeferred) until Reset() or ResetController() applies it.
  ParamResult ApplyParam(const char* name, double value);
  // The value a needs-reset gain will take at the next reset; false when none is pending.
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
  void Reset();

 private:
  struct Impl;
  void BuildController(const std::string& name, const std::string& gain_set,
                       const std::vector<std::pair<std::string, double>>* carry);
  void Diverge(const char* reason, int joint);
  void ApplyPendingParams();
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
    double stiffness_N_m = 200.0;
    Eigen::Vector3d point = Eigen::Vector3d::Zero();                                   // body frame
    Eigen::Vector3d origin = Eigen::Vector3d::Zero(), dir = Eigen::Vector3d::UnitX();  // base
  } grab_;
  void UpdateTipForce();
  Metrics metrics_;
  // Samples of the path for the learning block's path errors (learning.h).
  static constexpr int kLearningPathSamples = 100;
  LearningPath LearningPathOf(int count) const;
  LearningTracker learning_;
  std::vector<Pass> passes_;
  Sample sample_;
  LogLayout layout_;
  Log log_;
  Status status_ = Status::kRunning;
  double t_ = 0.0;
  long tick_ = 0;
  std::unique_ptr<Impl> impl_;  // plant, workspaces, RNG, accumulators
};

// metrics.json text for one run (metrics + scenario name + controller).
std::string MetricsJson(const Session& session);
// Checks the scenario's expect block; returns the violated ones ("mse_x = 6e-5 > 5.01e-5").
std::vector<std::string> CheckExpectations(const Scenario& scenario, const Metrics& metrics);

}  // namespace armlab::sim
