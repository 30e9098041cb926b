// The GUI's control and physics loop: one thread that owns a sim::Session and runs Step() at a
// fixed rate (the scenario's control rate, 1 kHz by default) paced to wall clock x real-time
// factor, or as fast as possible. The UI never blocks it:
//   - settings: the UI writes them under a mutex; the loop picks them up with try_lock at its
//     sync point (once per tick) when their version changed;
//   - commands: a lock-free SPSC ring, drained at the sync point;
//   - snapshot: published with try_lock (skipped for one tick if the UI holds the lock); as
//     fast as possible, once per batch of ticks (kFastBatch), not per tick;
//   - plot samples: a lock-free SPSC ring, one sample per tick (in batches too);
//   - CSV recording: rows go through another SPSC ring to a writer thread.
// No lock is ever held across Step().
#pragma once

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "app/loops/plot_decimator.h"
#include "ui/exchange/snapshot.h"

namespace armlab::sim {
class Session;
class StateHistory;
struct Scenario;
struct Sample;
}  // namespace armlab::sim

namespace armlab::gui {

// Whole-run pacing figures (written to --stats).
struct LoopStats {
  int64_t ticks = 0;       // ticks stepped while running
  int64_t late_ticks = 0;  // started more than one period after schedule
  int64_t resyncs = 0;     // schedule re-anchored after a stall > 50 ms
  double lateness_p50_ms = 0, lateness_p99_ms = 0, lateness_max_ms = 0;
  double compute_mean_ms = 0, compute_p99_ms = 0;  // Step() wall time
  double sim_time_run_s = 0;                       // sim seconds stepped while running and paced
  double wall_time_run_s = 0;                      // wall seconds spent running
  double sim_time_fast_s = 0;                      // the same as fast as possible
  double wall_time_fast_s = 0;
  double rtf_desired = 1.0;
  double rtf_measured = 0;        // (sim_time_run_s + sim_time_fast_s) / (wall of both)
  double rtf_measured_paced = 0;  // sim_time_run_s / wall_time_run_s
  double rtf_measured_fast = 0;   // sim_time_fast_s / wall_time_fast_s
  std::string scheduler;          // "SCHED_FIFO" or "SCHED_OTHER"
  double cpu_time_s = 0;          // CPU time of the loop thread
  double loop_reset_max_ms = 0;   // longest Session::Reset() at the end of a looped trajectory
  uint64_t plot_samples_dropped = 0;
  int plot_ticks_per_bucket_max = 1;  // as fast as possible: the scopes' min/max buckets
  uint64_t record_rows_dropped = 0;
};

// The joints the simulated arm followed over one whole run, q(t_k) at t_k = k dt from the
// start of the run: what the robot link executes for the real arm (published by the loop when
// a run reaches the end of its trajectory; immutable once published).
struct CompletedRun {
  uint64_t run_id = 0;  // Snapshot::run_id of that run
  std::string scenario, controller;
  std::shared_ptr<const ArmModel> model;  // the simulated (true) model
  double dt = 0.001;
  int dof = 0;
  std::vector<double> q;  // ticks() x dof, row by row
  size_t ticks() const { return dof > 0 ? q.size() / static_cast<size_t>(dof) : 0; }
};

class SimLoop {
 public:
  SimLoop();
  ~SimLoop();
  SimLoop(const SimLoop&) = delete;
  SimLoop& operator=(const SimLoop&) = delete;

  // Starts the loop thread, which loads `scenario_path` first. `realtime`: try SCHED_FIFO.
  void Start(const std::string& scenario_path, bool start_paused, bool realtime);
  void Stop();  // joins the thread, finishes any recording

  // --- UI side ---
  void SetSettings(const ui::Settings& s);
  bool Post(const ui::Command& c);  // false when the queue is full
  void CopySnapshot(ui::Snapshot* out);
  // Copies the scene description when its version differs from *version (updates it).
  bool CopyScene(uint64_t* version, ui::SceneInfo* out);
  bool PopSample(ui::PlotSample* out) { return samples_.Pop(*out); }
  LoopStats Stats();
  // Gains of the active controller by name, for the state dump (copied at the sync point).
  std::string StateJson();
  // The last run of the loaded scenario that reached the end of its trajectory (any thread);
  // null before one has.
  std::shared_ptr<const CompletedRun> LastCompletedRun();

 private:
  struct Histogram {
    static constexpr int kBins = 20000;  // 1 us bins up to 20 ms, then overflow
    std::array<int64_t, kBins + 1> n{};
    int64_t count = 0;
    double sum_ms = 0, max_ms = 0;
    void Add(double ms);
    double Percentile(double p) const;
  };
  struct Recorder;

  void Run(std::string scenario_path, bool start_paused, bool realtime);
  // Loads `path` (or `given`, a scenario already built from it) as a new session.
  // false when it does not load (the status says why; the previous session stays).
  bool Load(const std::string& path, const sim::Scenario* given = nullptr);
  void ShowInitialState();
  void KeepEndedRun(const ui::Snapshot& was);
  void LoadLessonArm();
  // Lessons are transactions: the user's session is parked whole when a lesson starts and put
  // back, untouched, when it is closed (kCloseLesson, Reset, Space at its end).
  void ParkUserSession();
  void RestoreUserSession(const std::string& status);
  using Clock = std::chrono::steady_clock;
  // The paced schedule of the running loop.
  struct Pacing {
    Clock::time_point anchor, last_end, window_start;
    int64_t n = 0;  // ticks since the anchor
    double dt = 0.001, window_sim = 0.0, window_wall = 0.0;
    LoopStats st;
  };
  static constexpr Clock::duration kUncertaintyRest = std::chrono::milliseconds(150);
  // As fast as possible: ticks in batches of this much wall time, synced and published between
  // batches (about twice the frame rate), not per tick; the loop thread at nice kFastNice
  // (when permitted, like SCHED_FIFO for the paced loop).
  static constexpr Clock::duration kFastBatch = std::chrono::microseconds(8000);
  static constexpr int kFastNice = -5;
  // The named steps of Run().
  void Sync();
  Clock::time_point Pace(Pacing& p, bool paced);
  void AfterTick(Pacing& p);
  void UpdateFigures(Pacing& p, Clock::time_point end,
                     bool now = false);  // now: whatever the window
  void Finish(LoopStats st);
  void ApplySettings(const ui::Settings& s);
  void HandleCommand(const ui::Command& c);
  bool HandleLessonCommand(const ui::Command& c);
  bool HandleRunCommand(const ui::Command& c);
  bool HandleTimelineCommand(const ui::Command& c);
  bool HandleControllerCommand(const ui::Command& c);
  bool HandleDisturbanceCommand(const ui::Command& c);
  bool HandleRecordingCommand(const ui::Command& c);
  // The timeline (ui::Timeline): seek, step a snapshot, branch, and what the snapshot shows.
  void Seek(double t);
  void SeekStep(int dir);
  void ShowLive();
  void Branch();
  void ShowMoment();
  void FillTimeline();
  void CopyTick();
  void SetParam(const ui::Command& c);
  void AfterStep(bool snapshot);
  void RecordRunJoints(const sim::Sample& x);
  void StopRecording();
  void Publish();
  void PublishScene();

  std::thread thread_;
  std::atomic<bool> quit_{false};

  // UI -> loop
  std::mutex settings_mu_;
  ui::Settings settings_shared_;
  ui::SpscRing<ui::Command, 256> commands_;
  // loop -> UI
  std::mutex snapshot_mu_;
  ui::Snapshot snapshot_shared_;
  std::mutex scene_mu_;
  ui::SceneInfo scene_shared_;
  ui::SpscRing<ui::PlotSample, 4096> samples_;  // 4 s at 1 kHz
  std::mutex stats_mu_;
  LoopStats stats_shared_;
  std::mutex state_mu_;
  std::string state_json_;
  std::mutex run_mu_;
  std::shared_ptr<const CompletedRun> completed_run_;

  // Loop-thread state.
  std::unique_ptr<sim::Session> session_;
  std::shared_ptr<const ArmModel> model_;  // copy of the session's true model for drawing
  uint64_t applied_version_ = ~uint64_t{0};
  std::string scenario_path_;
  ui::Snapshot snap_;
  bool paused_ = false, step_once_ = false;
  int lesson_ = -1, lesson_arm_ = 0;  // the lesson running (sim::Lessons()), its arm (0: A)
  std::string lesson_path_;           // its scenario file
  uint64_t scene_version_ = 0;
  const std::vector<std::string> controller_names_;  // control::ControllerNames(), once
  int controller_index_ = 0;                         // of the session's controller in it
  std::vector<int> scope_channels_;                  // layout channel of each PlotSample value
  std::vector<double> run_q_;  // q of the current run, preallocated for the whole trajectory
  size_t run_ticks_ = 0;       // rows of run_q_ filled
  bool ran_out_ = false;       // the live run reached the end of its trajectory
  std::unique_ptr<Recorder> recorder_;
  PlotDecimator plot_decimator_;  // 1 tick per bucket but as fast as possible
  struct Parked;
  std::unique_ptr<Parked> parked_;  // the user's session while a lesson holds the window
  // The last 60 s of session states, one every 10 ms of simulated time (app/lab/
  // state_history.h), sized at each Load, pushed after a step: for a timeline (issue 20).
  std::unique_ptr<sim::StateHistory> history_;
  long shown_ = -1;  // the snapshot of history_ the timeline shows, -1: the live state
  Histogram lateness_, compute_;
  std::string scheduler_ = "SCHED_OTHER";
  double rtf_ = 1.0;
  bool fast_ = false, loop_trajectory_ = true;
  // The divergence watch: |f_hat_j| above kRunawayFactor x joint j's effort limit (100 N m where
  // it has none), or a weight norm ||W|| above kRunawayWeights, warns once a run in
  // Snapshot::watch, and pauses the run when Settings::pause_on_runaway. The estimate of a
  // healthy loop stays within the torques the arm can give; one of 5x its limits is the
  // runaway that high gains (kv = 2000, lambda = 500: 4e5 N m) drive with no other sign.
  static constexpr double kRunawayFactor = 5.0, kRunawayWeights = 1e4;
  void WatchRunaway();
  // Gains ramped to a new value (Command::ramp_s), one step a tick, allocation-free.
  struct GainRamp {
    int index = -1;  // in Session::Params(); -1: free
    double from = 0.0, to = 0.0;
    long done = 0, total = 0;
  };
  std::array<GainRamp, ui::kMaxParams> ramps_{};
  uint64_t ramps_version_ = 0;  // the parameter table they belong to
  bool StartRamp(const ui::Command& c);
  void StepRamps();
  bool RampsRunning() const;
  bool reset_after_ramps_ = false;  // kResetWeights came during a ramp: at its end
  Eigen::VectorXd runaway_bound_;
  bool pause_on_runaway_ = false;
  bool pending_uncertainty_ = false;  // any value > -1, negative ones too (a lighter model)
  double uncertainty_value_ = 0.0;
  Clock::time_point uncertainty_asked_;
};

}  // namespace armlab::gui
