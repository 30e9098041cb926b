#include "app/loops/sim_loop.h"

#include <pthread.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "app/lab/lessons.h"
#include "app/lab/log_sink.h"
#include "app/lab/output_dir.h"
#include "app/lab/scenario.h"
#include "app/lab/session.h"
#include "app/lab/state_history.h"
#include "control/controller.h"
#include "engine/link/real_arm.h"
#include "engine/rt/realtime.h"

namespace armlab::gui {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

void CopyText(std::array<char, 160>& dst, const std::string& src) {
  dst.fill('\0');
  std::snprintf(dst.data(), dst.size(), "%s", src.c_str());
}

bool TrySetFifo(bool on) { return rt::SetThreadPriority(on ? 20 : 0) == 0; }

// This thread's nice value (Linux: per thread); false when not permitted.
bool TrySetNice(int nice) {
  return setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), nice) == 0;
}

// The measured real-time factors of a run: paced, as fast as possible, and over both.
void FillRtf(LoopStats* st) {
  const auto ratio = [](double sim, double wall) { return wall > 0 ? sim / wall : 0.0; };
  st->rtf_measured_paced = ratio(st->sim_time_run_s, st->wall_time_run_s);
  st->rtf_measured_fast = ratio(st->sim_time_fast_s, st->wall_time_fast_s);
  st->rtf_measured =
      ratio(st->sim_time_run_s + st->sim_time_fast_s, st->wall_time_run_s + st->wall_time_fast_s);
}

// The arm's pose and command of one record into the snapshot the UI draws.
void CopyArm(const sim::Sample& x, ui::Snapshot* s) {
  s->dof = x.dof();
  s->q = x.q;
  s->q_d = x.q_d;
  s->tau = x.tau;
  s->p = x.p;
  s->p_d = x.p_d;
  s->R = x.R.toRotationMatrix();
  s->R_d = x.R_d.toRotationMatrix();
}

// The moment of a record the 3D view draws: the arm, the tip force, the grab spring.
void CopyMoment(const sim::Sample& x, ui::Snapshot* s) {
  CopyArm(x, s);
  s->f_ext = x.f_ext_N;
  s->f_link = x.f_link_N;
  s->p_link = x.p_link_m;
  s->link_body = static_cast<int>(x.link_body);
}

// A disturbance event's response figures (app/lab/events.h) as the UI sees them.
void CopyEvent(const sim::ResponseEvent& e, ui::EventView* ev) {
  ev->kind.fill('\0');
  std::strncpy(ev->kind.data(), sim::ToString(e.kind), ev->kind.size() - 1);
  ev->t = e.t_s;
  ev->peak_m = e.peak_deviation_m;
  ev->time_to_peak_s = e.time_to_peak_s;
  ev->band_m = e.band_m;
  ev->settling_s = e.settling_time_s;
  ev->iae_m_s = e.iae_m_s;
  ev->itae_m_s2 = e.itae_m_s2;
  ev->peak_torque_Nm = e.peak_torque_Nm;
  ev->torque_rms_Nm = e.torque_rms_Nm;
  ev->open = e.open;
}

// The recording's format from its file name, as `armlab run --log-format`: NAME.h5 (or
// .hdf5) HDF5, NAME.mat MATLAB, anything else CSV.
std::string RecordingFormat(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".h5" || ext == ".hdf5") return "h5";
  if (ext == ".mat") return "mat";
  return "csv";
}
}  // namespace

// Rows of the tick record, written by their own thread so that the loop never waits on the
// disk, through the headless log's sinks (sim::MakeLogSink: CSV, or HDF5 / MATLAB by the
// file's extension, with the same header, rows, units and number format as `armlab run`'s
// log). The ring of rows is allocated when
// recording starts, sized for the session's columns. The file is written as a temporary file
// beside it (sim::OutputFile: .NAME.armlab-tmp, locked) and renamed over NAME when the
// recording stops, so that a recording cut short never leaves a half-written NAME.
struct SimLoop::Recorder {
  static constexpr size_t kRows = 4096;  // power of two
  int columns = 0;
  std::vector<double> slots;  // kRows x columns
  alignas(64) std::atomic<size_t> head{0};
  alignas(64) std::atomic<size_t> tail{0};
  std::atomic<uint64_t> dropped{0};
  std::thread writer;
  std::atomic<bool> done{false};
  std::atomic<int64_t> written{0};
  std::unique_ptr<sim::OutputFile> out;
  std::unique_ptr<sim::LogSink> sink;
  std::string error;  // the writer's first error (read after the join)
  bool finished = false;
  bool opened = false;  // the sink took the file

  // Loop side: a slot for the next row, or nullptr when the ring is full (the row is dropped).
  double* Claim() {
    const size_t h = head.load(std::memory_order_relaxed);
    if (h - tail.load(std::memory_order_acquire) >= kRows) {
      dropped.fetch_add(1, std::memory_order_relaxed);
      return nullptr;
    }
    return slots.data() + (h & (kRows - 1)) * static_cast<size_t>(columns);
  }
  void Commit() { head.store(head.load(std::memory_order_relaxed) + 1, std::memory_order_release); }

  // Writes every committed row; returns how many.
  size_t Drain() {
    size_t n = 0;
    size_t t = tail.load(std::memory_order_relaxed);
    while (t != head.load(std::memory_order_acquire)) {
      if (error.empty()) {
        try {
          sink->AppendRows(slots.data() + (t & (kRows - 1)) * static_cast<size_t>(columns), 1);
        } catch (const std::exception& e) {
          error = e.what();
        }
      }
      tail.store(++t, std::memory_order_release);
      written.fetch_add(1, std::memory_order_relaxed);
      ++n;
    }
    return n;
  }

  // Throws (sim::OutputError, std::runtime_error) naming the file when it cannot be written.
  void Open(const std::string& path, const sim::LogLayout& layout) {
    out = std::make_unique<sim::OutputFile>(path, "the recording");
    sink = sim::MakeLogSink(RecordingFormat(path));
    sink->Open(out->staging(), sim::SinkColumns(layout), {});
    opened = true;  // else Finish() commits nothing: NAME stays as it was
    columns = static_cast<int>(layout.names.size());
    slots.assign(kRows * layout.names.size(), 0.0);
    writer = std::thread([this] {
      for (;;) {
        // Read `done` before draining: rows committed before it was set are all written by the
        // drain that follows (no exit between a failed drain and the flag).
        const bool last = done.load(std::memory_order_acquire);
        if (Drain() == 0) {
          if (last) break;
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
      }
      try {
        sink->Close();
      } catch (const std::exception& e) {
        if (error.empty()) error = e.what();
      }
    });
  }
  // Writes the rest, closes and renames the file into place; "" or the error (the temporary
  // file is then removed and NAME left as it was).
  std::string Finish() {
    if (finished) return error;
    finished = true;
    done.store(true, std::memory_order_release);
    if (writer.joinable()) writer.join();
    if (error.empty() && out && opened) {
      try {
        out->Commit();
      } catch (const std::exception& e) {
        error = e.what();
      }
    }
    return error;
  }
  ~Recorder() { Finish(); }
};

void SimLoop::Histogram::Add(double ms) {
  const int bin = std::clamp(static_cast<int>(ms * 1000.0), 0, kBins);
  ++n[static_cast<size_t>(bin)];
  ++count;
  sum_ms += ms;
  max_ms = std::max(max_ms, ms);
}

double SimLoop::Histogram::Percentile(double p) const {
  if (count == 0) return 0.0;
  const int64_t want = static_cast<int64_t>(std::ceil(p * static_cast<double>(count)));
  int64_t acc = 0;
  for (int i = 0; i <= kBins; ++i) {
    acc += n[static_cast<size_t>(i)];
    if (acc >= want) return i == kBins ? max_ms : (i + 1) / 1000.0;  // upper edge of the bin
  }
  return max_ms;
}

SimLoop::SimLoop() : controller_names_(control::ControllerNames()) {}
SimLoop::~SimLoop() { Stop(); }

void SimLoop::Start(const std::string& scenario_path, bool start_paused, bool realtime) {
  quit_ = false;
  thread_ = std::thread(&SimLoop::Run, this, scenario_path, start_paused, realtime);
}

void SimLoop::Stop() {
  quit_ = true;
  if (thread_.joinable()) thread_.join();
  recorder_.reset();
}

// Ends a recording: the rest written, the file renamed into place; a write error in the status.
void SimLoop::StopRecording() {
  if (!recorder_) return;
  const std::string error = recorder_->Finish();
  if (!error.empty()) CopyText(snap_.status, "recording failed: " + error);
  recorder_.reset();
}

void SimLoop::SetSettings(const ui::Settings& s) {
  std::lock_guard<std::mutex> lock(settings_mu_);
  settings_shared_ = s;
}

bool SimLoop::Post(const ui::Command& c) { return commands_.Push(c); }

void SimLoop::CopySnapshot(ui::Snapshot* out) {
  std::lock_guard<std::mutex> lock(snapshot_mu_);
  *out = snapshot_shared_;
}

bool SimLoop::CopyScene(uint64_t* version, ui::SceneInfo* out) {
  std::lock_guard<std::mutex> lock(scene_mu_);
  if (scene_shared_.version == *version) return false;
  *out = scene_shared_;
  *version = scene_shared_.version;
  return true;
}

LoopStats SimLoop::Stats() {
  std::lock_guard<std::mutex> lock(stats_mu_);
  return stats_shared_;
}

std::string SimLoop::StateJson() {
  std::lock_guard<std::mutex> lock(state_mu_);
  return state_json_;
}

std::shared_ptr<const CompletedRun> SimLoop::LastCompletedRun() {
  std::lock_guard<std::mutex> lock(run_mu_);
  return completed_run_;
}

bool SimLoop::Load(const std::string& path, const sim::Scenario* given) {
  snap_.loading = true;
  Publish();
  std::string error;
  std::unique_ptr<sim::Session> previous = std::move(session_);
  try {
    sim::Scenario sc = given ? *given : sim::LoadScenario(path);
    sim::SessionOptions opt;
    opt.log_capacity = 4096;  // the GUI needs only the latest rows; recording streams them
    opt.log_ring = true;
    auto s = std::make_unique<sim::Session>(sc, opt);
    if (s->dof() > ui::kMaxJoints) {
      throw sim::ScenarioError(path + ": the GUI draws arms of up to " +
                               std::to_string(ui::kMaxJoints) + " joints, this one has " +
                               std::to_string(s->dof()));
    }
    session_ = std::move(s);
    model_.reset();
  } catch (const std::exception& e) {
    error = e.what();
    session_ = std::move(previous);  // a failed reload keeps the previous session
  }
  snap_.loading = false;
  if (!error.empty()) {
    CopyText(snap_.status, error);
    std::lock_guard<std::mutex> lock(scene_mu_);
    scene_shared_.error = error;
    scene_shared_.version = ++scene_version_;
    return false;
  }
  previous.reset();
  if (!history_) history_ = std::make_unique<sim::StateHistory>();
  history_->Configure(*session_);  // allocates the ring (the previous one is freed first)
  StopRecording();
  pending_uncertainty_ = false;
  const uint64_t run_id = snap_.run_id;
  const ui::Snapshot before = snap_;
  snap_ = ui::Snapshot{};
  snap_.run_id = run_id;
  snap_.lesson_parked = parked_ != nullptr;
  KeepEndedRun(before);
  snap_.duration = session_->scenario().duration_s;
  // The record's scope channels, in the order PlotSample::v carries them.
  scope_channels_.clear();
  const auto& channels = session_->layout().channels;
  for (size_t i = 0; i < channels.size(); ++i) {
    if (channels[i].scope && scope_channels_.size() < size_t{ui::kMaxChannels}) {
      scope_channels_.push_back(static_cast<int>(i));
    }
  }
  scenario_path_ = path;
  run_q_.assign(session_->reference().size() * static_cast<size_t>(session_->dof()), 0.0);
  {
    std::lock_guard<std::mutex> lock(run_mu_);
    completed_run_.reset();  // a run of the previous scenario is not this one's
  }
  PublishScene();
  ShowInitialState();
  return true;
}

// After a reset or a load: the snapshot shows the new initial state at once (t = 0, the arm at
// q0 on the path, metrics empty), paused or not, and the UI starts a new run.
void SimLoop::ShowInitialState() {
  const sim::Sample& x = session_->last();
  shown_ = -1;
  KeepEndedRun(snap_);
  reset_after_ramps_ = false;  // the reset or load started the controller afresh
  ++snap_.run_id;
  run_ticks_ = 0;
  snap_.tick = 0;
  snap_.watch.fill('\0');  // the divergence watch warns once a run
  snap_.t = 0.0;
  CopyArm(x, &snap_);
  snap_.f_ext.setZero();
  snap_.f_link.setZero();
  snap_.link_body = -1;
  snap_.max_force_N = 0.0;
  snap_.metrics = ui::Metrics{};
  snap_.metrics.joint_rms = ui::JointVec::Zero(x.dof());
  snap_.lesson = lesson_;
  snap_.lesson_arm = lesson_arm_;
  Publish();
}

// The run that ends (a reset, a loop, a load, a lesson's arm) leaves its final metrics in the
// snapshot: the window keeps them even when the run was too short for it to draw one snapshot.
void SimLoop::KeepEndedRun(const ui::Snapshot& was) {
  const bool finished = ran_out_;
  ran_out_ = false;  // the run that follows has not
  if (was.tick == 0) return;
  auto& ended = snap_.ended;
  std::move_backward(ended.begin(), ended.end() - 1, ended.end());
  ended[0] = ui::EndedRun{was.run_id, was.metrics, was.t, finished};
}

// One arm of the running lesson: the lesson's scenario with its shared and arm overrides, not
// looped, running. A scenario that does not load ends the lesson (the status says why).
void SimLoop::LoadLessonArm() {
  const sim::Lesson& l = sim::Lessons()[static_cast<size_t>(lesson_)];
  try {
    sim::Scenario sc = sim::LessonScenario(l, lesson_path_, lesson_arm_ == 1);
    sc.trajectory.loop = false;
    if (!Load(lesson_path_, &sc)) {
      lesson_ = -1;
      if (!session_) RestoreUserSession(snap_.status.data());  // the first arm did not load
      return;
    }
    paused_ = false;
  } catch (const std::exception& e) {
    CopyText(snap_.status, e.what());
    lesson_ = -1;
    snap_.lesson = -1;
    if (!session_) RestoreUserSession(e.what());
  }
}

// What the loop holds of the user's session while a lesson runs.
struct SimLoop::Parked {
  std::unique_ptr<sim::Session> session;
  std::shared_ptr<const ArmModel> model;
  std::string scenario_path;
  ui::Snapshot snap;
  std::vector<int> scope_channels;
  std::vector<double> run_q;
  size_t run_ticks = 0;
  bool paused = false;
  std::shared_ptr<const CompletedRun> completed;
};

void SimLoop::ParkUserSession() {
  if (parked_ || !session_) return;  // a second lesson keeps the first one's parked session
  parked_ = std::make_unique<Parked>();
  Parked& p = *parked_;
  p.session = std::move(session_);
  p.model = model_;
  p.scenario_path = scenario_path_;
  p.snap = snap_;
  p.scope_channels = scope_channels_;
  p.run_q.swap(run_q_);
  p.run_ticks = run_ticks_;
  p.paused = paused_;
  std::lock_guard<std::mutex> lock(run_mu_);
  p.completed = completed_run_;
}

void SimLoop::RestoreUserSession(const std::string& status) {
  if (!parked_) return;
  Parked& p = *parked_;
  recorder_.reset();  // a recording of the lesson ends with it
  const ui::Snapshot was = snap_;
  session_ = std::move(p.session);
  model_ = p.model;
  scenario_path_ = p.scenario_path;
  snap_ = p.snap;
  snap_.run_id = was.run_id + 1;  // the window starts a new run entry for it
  KeepEndedRun(was);
  scope_channels_ = p.scope_channels;
  run_q_.swap(p.run_q);
  run_ticks_ = p.run_ticks;
  paused_ = p.paused;
  {
    std::lock_guard<std::mutex> lock(run_mu_);
    completed_run_ = p.completed;
  }
  parked_.reset();
  lesson_ = -1;
  snap_.lesson = -1;
  snap_.lesson_parked = false;
  CopyText(snap_.status, status);
  applied_version_ = ~uint64_t{0};  // the window's settings apply again
  PublishScene();
  Publish();
}

void SimLoop::PublishScene() {
  ui::SceneInfo info;
  if (!model_) model_ = std::make_shared<const ArmModel>(session_->true_model());
  runaway_bound_ = model_->EffortLimits();
  for (int j = 0; j < runaway_bound_.size(); ++j) {
    runaway_bound_[j] = std::isfinite(runaway_bound_[j]) && runaway_bound_[j] > 0
                            ? kRunawayFactor * runaway_bound_[j]
                            : 100.0;
  }
  info.model = model_;
  info.real_arm = link::IsRealArm(*model_);
  info.controller_names = controller_names_;
  const auto it =
      std::find(controller_names_.begin(), controller_names_.end(), session_->controller_name());
  controller_index_ = static_cast<int>(it - controller_names_.begin());
  info.dof = session_->dof();
  const auto& params = session_->Params();
  for (size_t i = 0; i < params.size() && i < size_t{ui::kMaxParams}; ++i) {
    const control::ParamInfo& p = params[i];
    ui::ParamView v;
    v.name = p.name;
    v.help = p.help;
    v.value = *p.value;
    v.min = p.min;
    v.max = p.max;
    v.log_scale = p.log_scale;
    v.needs_reset = p.needs_reset;
    v.kind = p.kind;
    v.unit = p.unit;
    v.group = control::ToString(p.group);
    v.choices = p.choices;
    v.pending = session_->PendingParam(static_cast<int>(i), &v.pending_value);
    info.params.push_back(v);
  }
  info.params_version = session_->params_version();
  for (int i : scope_channels_) {
    const sim::Channel& c = session_->layout().channels[static_cast<size_t>(i)];
    info.channels.push_back({c.name, c.key, c.unit, c.joint, c.axis});
  }
  for (const sim::Lesson& l : sim::Lessons()) {
    ui::LessonInfo li{l.name, l.title, l.caption, l.scenario, l.a.label, l.b.label, 0.0, 0.0};
    // The window the lesson's point is in (its first plot's: the step's 1.9-2.6 s for (d), a
    // few milliseconds for (c) and (e)), held still in the scopes; none: the usual window.
    if (!l.plots.empty() && l.plots.front().t1_s > l.plots.front().t0_s) {
      li.window_s = l.plots.front().t1_s - l.plots.front().t0_s;
      li.t_end_s = l.plots.front().t1_s;
    }
    info.lessons.push_back(li);
  }
  for (int i = 0; i < ui::kDisturbances; ++i) {
    info.disturbance_names.emplace_back(sim::ToString(static_cast<sim::DisturbanceField>(i)));
  }
  const sim::Reference& ref = session_->reference();
  info.dt = ref.dt;
  const size_t stride = std::max<size_t>(1, ref.size() / 4000);
  for (size_t k = 0; k < ref.size(); k += stride) info.path_d.push_back(ref.p[k]);
  info.q_d = ref.q;
  info.gain_set = session_->gain_set();
  info.loop_trajectory = session_->scenario().trajectory.loop;
  info.scenario_path = scenario_path_;
  std::lock_guard<std::mutex> lock(scene_mu_);
  info.version = ++scene_version_;
  scene_shared_ = std::move(info);
}

// The pacing the UI owns (everything else arrives as commands).
void SimLoop::ApplySettings(const ui::Settings& s) {
  rtf_ = std::clamp(s.rtf, 0.05, 20.0);  // 0.1x .. 20x (ui/gui_settings.h), then "as fast"
  fast_ = s.as_fast_as_possible;
  loop_trajectory_ = s.loop_trajectory;
  pause_on_runaway_ = s.pause_on_runaway;
}

// ui::Disturbance and sim::DisturbanceField are one enum (ui/exchange/disturbance.h).

// One function per group of commands; each says whether the command was its own.
void SimLoop::HandleCommand(const ui::Command& c) {
  if (HandleLessonCommand(c) || !session_) return;
  try {
    if (HandleRunCommand(c) || HandleTimelineCommand(c) || HandleControllerCommand(c) ||
        HandleDisturbanceCommand(c)) {
      return;
    }
    HandleRecordingCommand(c);
  } catch (const std::exception& e) {
    CopyText(snap_.status, e.what());
  }
}

// Loading a scenario and the lessons (they load sessions of their own).
bool SimLoop::HandleLessonCommand(const ui::Command& c) {
  using T = ui::CommandType;
  if (c.type == T::kLoadScenario) {
    if (parked_ && !session_) RestoreUserSession("");
    shown_ = -1;
    if (Load(c.path.data())) {
      lesson_ = -1;
      parked_.reset();  // a scenario the user chose: the session before the lesson is let go
      snap_.lesson_parked = false;
      Publish();
    }
    return true;
  }
  if (c.type == T::kCloseLesson) {
    shown_ = -1;
    RestoreUserSession(parked_ ? "lesson closed: your session is back as it was" : "");
    return true;
  }
  if (c.type == T::kRunLesson) {  // its A run now, its B run when A ends (AfterTick)
    if (c.index >= 0 && c.index < static_cast<int>(sim::Lessons().size())) {
      shown_ = -1;
      ParkUserSession();
      snap_.lesson_parked = parked_ != nullptr;
      lesson_ = c.index;
      lesson_arm_ = 0;
      lesson_path_ = c.path.data();
      LoadLessonArm();
    }
    return true;
  }
  return false;
}

// Pause, run, one tick, reset. Running or stepping leaves a snapshot shown for the live state.
bool SimLoop::HandleRunCommand(const ui::Command& c) {
  using T = ui::CommandType;
  switch (c.type) {
    case T::kPause:
      paused_ = true;
      return true;
    case T::kRun:
      if (session_->status() == sim::Session::Status::kRunning) paused_ = false;
      ShowLive();
      return true;
    case T::kStep:
      paused_ = true;
      step_once_ = session_->status() == sim::Session::Status::kRunning;
      ShowLive();
      return true;
    case T::kReset:
      shown_ = -1;
      if (parked_) {  // a lesson holds the window: Reset (Backspace) closes it
        RestoreUserSession("lesson closed: your session is back as it was");
        return true;
      }
      session_->Reset();
      if (snap_.diverged || snap_.finished) paused_ = false;
      snap_.diverged = snap_.finished = false;
      snap_.status.fill('\0');
      lesson_ = -1;  // a reset ends a running lesson: the run is the user's from here
      ShowInitialState();
      return true;
    default:
      return false;
  }
}

bool SimLoop::HandleTimelineCommand(const ui::Command& c) {
  using T = ui::CommandType;
  switch (c.type) {
    case T::kSeek:
      Seek(c.value);
      return true;
    case T::kSeekStep:
      SeekStep(c.index < 0 ? -1 : 1);
      return true;
    case T::kBranch:
      Branch();
      return true;
    default:
      return false;
  }
}

// Gains, the controller, its weights and its model.
bool SimLoop::HandleControllerCommand(const ui::Command& c) {
  using T = ui::CommandType;
  switch (c.type) {
    case T::kSetParam:
      SetParam(c);
      return true;
    case T::kSwitchController:
      if (c.index >= 0 && c.index < static_cast<int>(controller_names_.size())) {
        const std::string gain_set = c.name[0] ? c.name.data() : "default";
        session_->SetController(controller_names_[static_cast<size_t>(c.index)], gain_set);
        PublishScene();
      }
      return true;
    case T::kSetUncertainty:  // rebuilds the nominal model: applied once the slider rests
      if (std::isfinite(c.value) && c.value > -1.0) {
        pending_uncertainty_ = true;
        uncertainty_value_ = c.value;
        uncertainty_asked_ = Clock::now();
      }
      return true;
    case T::kResetWeights:  // with a gain ramp under way: once the gains are there (issue 21)
      reset_after_ramps_ = RampsRunning();
      if (!reset_after_ramps_) session_->ResetController();
      return true;
    default:
      return false;
  }
}

// The disturbance settings, the one-shot injections and the grab spring.
bool SimLoop::HandleDisturbanceCommand(const ui::Command& c) {
  using T = ui::CommandType;
  switch (c.type) {
    case T::kSetDisturbance:
      if (c.index >= 0 && c.index < ui::kDisturbances) {
        session_->SetDisturbance(static_cast<sim::DisturbanceField>(c.index), c.value);
      }
      return true;
    case T::kGrab: {
      const auto& v = c.vec;
      if (c.index < 0 || !session_->SetGrab(c.index, Eigen::Vector3d(v[0], v[1], v[2]),
                                            Eigen::Vector3d(v[3], v[4], v[5]),
                                            Eigen::Vector3d(v[6], v[7], v[8]))) {
        session_->ReleaseGrab();
      }
      return true;
    }
    case T::kForceStep:
      session_->InjectForceStep();
      ++snap_.force_steps;
      return true;
    case T::kImpulse:
      session_->InjectImpulse();
      ++snap_.impulses;
      return true;
    default:
      return false;
  }
}

bool SimLoop::HandleRecordingCommand(const ui::Command& c) {
  using T = ui::CommandType;
  if (c.type == T::kStopRecording) {
    StopRecording();
    return true;
  }
  if (c.type != T::kStartRecording) return false;
  StopRecording();
  auto r = std::make_unique<Recorder>();
  try {
    r->Open(c.path.data(), session_->layout());
    recorder_ = std::move(r);
  } catch (const std::exception& e) {
    CopyText(snap_.status, std::string("cannot record: ") + e.what());
  }
  return true;
}

// --- The timeline: the state ring's snapshots shown, stepped through and branched from. ---

// The snapshot nearest t (s), shown while paused; the session is not touched.
void SimLoop::Seek(double t) {
  if (!history_ || history_->count() == 0 || !std::isfinite(t)) return;
  paused_ = true;
  shown_ = static_cast<long>(history_->Nearest(t));
  ShowMoment();
}

// One snapshot left or right of the one shown; from the live state, left is the newest
// snapshot before it; right of the newest one is the live state again.
void SimLoop::SeekStep(int dir) {
  const long n = history_ ? static_cast<long>(history_->count()) : 0;
  if (n == 0) return;
  paused_ = true;
  if (shown_ < 0) {
    if (dir > 0) return;  // the live state is the newest moment
    long i = n - 1;
    if (history_->tick(static_cast<size_t>(i)) >= session_->tick() && i > 0) --i;
    shown_ = i;
  } else {
    shown_ = std::max(0L, shown_ + dir);
    if (shown_ >= n) shown_ = -1;
  }
  ShowMoment();
}

// The live state shown again (Space, a tick, a branch).
void SimLoop::ShowLive() {
  if (shown_ < 0) return;
  shown_ = -1;
  ShowMoment();
}

// Branch: the session restored at the snapshot shown, then running with the settings as they
// are now. A controller switched since the snapshot: the snapshot restores into its own
// controller, then the session switches to the chosen one with the gains it has now.
void SimLoop::Branch() {
  if (shown_ < 0 || !history_) {  // nothing shown back in time: resume
    if (session_->status() == sim::Session::Status::kRunning) paused_ = false;
    return;
  }
  const size_t i = static_cast<size_t>(shown_);
  const double t = history_->time(i);
  std::string why;
  bool ok = false;
  const std::string want = session_->controller_name();
  if (want != history_->controller()) {
    const std::string gain_set = session_->gain_set();
    std::vector<std::pair<std::string, double>> gains;
    for (const auto& p : session_->Params()) gains.emplace_back(p.name, *p.value);
    session_->SetController(history_->controller(), "default");
    ok = history_->Restore(i, session_.get(), &why);
    session_->SetController(want, gain_set);
    for (const auto& [name, v] : gains) session_->ApplyParam(name.c_str(), v);
    PublishScene();
  } else {
    ok = history_->Restore(i, session_.get(), &why);
  }
  ui::Timeline& tl = snap_.timeline;
  tl.branch_error.fill('\0');
  if (!ok) {
    std::snprintf(tl.branch_error.data(), tl.branch_error.size(), "cannot branch: %s", why.c_str());
    CopyText(snap_.status, tl.branch_error.data());
    return;
  }
  ++tl.branches;
  tl.branch_t = t;
  shown_ = -1;
  run_ticks_ = std::min(static_cast<size_t>(std::max(0L, session_->tick())),
                        run_q_.size() / static_cast<size_t>(std::max(1, session_->dof())));
  snap_.diverged = snap_.finished = false;
  snap_.status.fill('\0');
  paused_ = false;
  CopyTick();
  Publish();
}

// The moment shown into the snapshot: the snapshot's record, or the session's last one.
void SimLoop::ShowMoment() {
  const sim::Sample& x =
      shown_ >= 0 ? history_->sample(static_cast<size_t>(shown_)) : session_->last();
  CopyMoment(x, &snap_);
  Publish();
}

// The timeline's span and the moment shown (no allocation).
void SimLoop::FillTimeline() {
  ui::Timeline& tl = snap_.timeline;
  const size_t n = history_ && session_ ? history_->count() : 0;
  if (shown_ >= static_cast<long>(n)) shown_ = -1;
  tl.count = static_cast<int64_t>(n);
  tl.t_oldest = n ? history_->time(0) : 0.0;
  tl.t_newest = n ? history_->time(n - 1) : 0.0;
  tl.shown = shown_;
  tl.back = shown_ >= 0;
  tl.t_shown =
      tl.back ? history_->time(static_cast<size_t>(shown_)) : (session_ ? session_->time() : 0.0);
}

// A gain by name, into the table the UI drew; acknowledged in the snapshot.
// A real gain applied live (not one that waits for a reset) with ramp_s > 0: ramped from its
// value, one step a tick (StepRamps). False: set it at once.
bool SimLoop::StartRamp(const ui::Command& c) {
  if (c.ramp_s <= 0.0 || c.params_version != session_->params_version()) return false;
  const int i = session_->FindParam(c.name.data());
  if (i < 0) return false;
  const control::ParamInfo& info = session_->Params()[static_cast<size_t>(i)];
  if (info.kind != control::ParamKind::kReal || info.needs_reset || !std::isfinite(c.value))
    return false;
  if (ramps_version_ != session_->params_version()) {
    for (auto& r : ramps_) r.index = -1;
    ramps_version_ = session_->params_version();
  }
  GainRamp* slot = nullptr;
  for (auto& r : ramps_) {
    if (r.index == i || (!slot && r.index < 0)) slot = &r;
    if (r.index == i) break;
  }
  if (!slot) return false;
  const double dt = session_->reference().dt;
  *slot = {i, *info.value, std::clamp(c.value, info.min, info.max), 0,
           std::max(1L, std::lround(c.ramp_s / dt))};
  return true;
}

void SimLoop::StepRamps() {
  if (ramps_version_ != session_->params_version()) return;  // another controller: let go
  for (auto& r : ramps_) {
    if (r.index < 0) continue;
    ++r.done;
    const double v = r.done >= r.total ? r.to
                                       : r.from + (r.to - r.from) * static_cast<double>(r.done) /
                                                      static_cast<double>(r.total);
    session_->ApplyParam(session_->Params()[static_cast<size_t>(r.index)].name.c_str(), v);
    if (r.done >= r.total) r.index = -1;
  }
  // Weights reset with ramped gains restart learning under the new gains, not under the old
  // ones the ramp leaves behind (after kv 2000 / lambda 500 they ran away again in its 0.2 s).
  if (reset_after_ramps_ && !RampsRunning()) {
    reset_after_ramps_ = false;
    session_->ResetController();
  }
}

bool SimLoop::RampsRunning() const {
  if (ramps_version_ != session_->params_version()) return false;
  for (const auto& r : ramps_) {
    if (r.index >= 0) return true;
  }
  return false;
}

void SimLoop::SetParam(const ui::Command& c) {
  ui::Snapshot::ParamAck& ack = snap_.ack;
  ++ack.seq;
  ack.name = c.name;
  ack.name.back() = '\0';
  ack.requested = c.value;
  const char* status = nullptr;
  if (c.params_version != session_->params_version()) {
    status = "rejected: the controller changed";
    ack.value = 0.0;
  } else if (!c.at_reset && StartRamp(c)) {
    ack.value = c.value;
    status = "ramping";
  } else {
    const sim::ParamResult r = session_->ApplyParam(ack.name.data(), c.value, c.at_reset);
    ack.value = r.value;
    status = r.status == sim::ParamStatus::kRejected
                 ? (r.index < 0 ? "rejected: no such gain" : "rejected: not a number")
                 : sim::ToString(r.status);
  }
  ack.status.fill('\0');
  std::snprintf(ack.status.data(), ack.status.size(), "%s", status);
}

// q of the run's tick into the preallocated table; the whole trajectory done: published as
// the last completed run (one copy, at the end of a run only).
void SimLoop::RecordRunJoints(const sim::Sample& x) {
  const size_t dof = static_cast<size_t>(x.dof());
  if (dof == 0 || (run_ticks_ + 1) * dof > run_q_.size()) return;
  for (size_t j = 0; j < dof; ++j) run_q_[run_ticks_ * dof + j] = x.q[static_cast<Eigen::Index>(j)];
  if (++run_ticks_ * dof < run_q_.size()) return;
  auto run = std::make_shared<CompletedRun>();
  run->run_id = snap_.run_id;
  run->scenario = scenario_path_;
  run->controller = session_->controller_name();
  run->model = model_ ? model_ : std::make_shared<const ArmModel>(session_->true_model());
  run->dt = session_->reference().dt;
  run->dof = static_cast<int>(dof);
  run->q = run_q_;
  std::lock_guard<std::mutex> lock(run_mu_);
  completed_run_ = std::move(run);
}

// Everything the UI sees of one tick comes from the session's tick record: the scopes' sample,
// the run's joints and the recorded row every tick; the snapshot's fields when `snapshot`.
void SimLoop::AfterStep(bool snapshot) {
  const sim::Session& s = *session_;
  const sim::Sample& x = s.last();
  const auto& channels = s.layout().channels;
  ui::PlotSample ps;
  ps.run = snap_.run_id;
  ps.lesson = static_cast<int16_t>(snap_.lesson);
  ps.lesson_arm = static_cast<int16_t>(snap_.lesson_arm);
  ps.t = x.t;
  ps.n = static_cast<int>(scope_channels_.size());
  for (int i = 0; i < ps.n; ++i) {
    const sim::Channel& c = channels[static_cast<size_t>(scope_channels_[static_cast<size_t>(i)])];
    ps.v[static_cast<size_t>(i)] = static_cast<float>(c.Value(x));
  }
  const auto push = [this](const ui::PlotSample& v) { samples_.Push(v); };
  plot_decimator_.Add(ps, push);
  if (snapshot) plot_decimator_.Flush(push);  // a bucket never spans two batches
  RecordRunJoints(x);
  if (recorder_) {
    if (double* row = recorder_->Claim()) {
      sim::FillRow(channels, x, row);
      recorder_->Commit();
    }
  }

  snap_.max_force_N = std::max(snap_.max_force_N, x.f_ext_N.norm());
  shown_ = -1;            // a step shows the live state
  if (!snapshot) return;  // inside a batch: the UI sees the batch's last tick
  CopyTick();
}

// The session's tick into the snapshot: time, the arm, the metrics, the events.
void SimLoop::CopyTick() {
  const sim::Session& s = *session_;
  const sim::Sample& x = s.last();
  snap_.tick = static_cast<uint64_t>(s.tick());
  snap_.t = x.t;
  CopyMoment(x, &snap_);
  const sim::Metrics& m = s.metrics();
  for (int a = 0; a < 3; ++a) {
    const size_t u = static_cast<size_t>(a);
    snap_.metrics.rms[u] = m.rms_m[a];
    snap_.metrics.max[u] = m.max_abs_m[a];
    snap_.metrics.mse[u] = m.mse_m2[a];
  }
  snap_.metrics.joint_rms = m.joint_rms_rad;
  snap_.metrics.peak_torque = m.peak_torque_max_Nm;
  snap_.metrics.chattering = m.chatter_Nm;
  snap_.metrics.samples = m.ticks;
  const auto& events = s.events();
  ui::EventView& ev = snap_.last_event;
  ev.valid = !events.empty();
  ev.count = static_cast<int64_t>(events.size());
  if (ev.valid) CopyEvent(events.back(), &ev);
  const size_t n = std::min(events.size(), size_t{ui::kMaxEvents});
  snap_.n_events = static_cast<int>(n);
  for (size_t k = 0; k < n; ++k) {
    ui::EventView& e = snap_.events[k];
    CopyEvent(events[events.size() - n + k], &e);
    e.valid = true;
    e.count = ev.count;
  }
}

void SimLoop::Publish() {
  snap_.paused = paused_;
  FillTimeline();
  snap_.rtf_desired = fast_ ? 0.0 : rtf_;
  snap_.recording = recorder_ != nullptr;
  snap_.recorded_rows = recorder_ ? recorder_->written.load(std::memory_order_relaxed) : 0;
  if (session_) {  // no allocation: the table and the controller index are cached
    snap_.controller = controller_index_;
    snap_.params_version = session_->params_version();
    const auto& params = session_->Params();
    snap_.n_params = static_cast<int>(std::min(params.size(), size_t{ui::kMaxParams}));
    for (int i = 0; i < snap_.n_params; ++i) {
      const size_t u = static_cast<size_t>(i);
      snap_.param_value[u] = *params[u].value;
      snap_.param_is_pending[u] = session_->PendingParam(i, &snap_.param_pending[u]);
    }
    for (int i = 0; i < ui::kDisturbances; ++i) {
      snap_.disturbance[static_cast<size_t>(i)] =
          session_->Disturbance(static_cast<sim::DisturbanceField>(i));
    }
    snap_.uncertainty = session_->uncertainty();
    snap_.uncertainty_is_pending = pending_uncertainty_;
    snap_.uncertainty_pending = uncertainty_value_;
  }
  std::unique_lock<std::mutex> lock(snapshot_mu_, std::try_to_lock);
  if (lock.owns_lock()) snapshot_shared_ = snap_;
}

// The sync point: pacing settings (try_lock, never waits) and up to 32 commands.
void SimLoop::Sync() {
  {
    std::unique_lock<std::mutex> lock(settings_mu_, std::try_to_lock);
    if (lock.owns_lock() && settings_shared_.version != applied_version_) {
      const ui::Settings s = settings_shared_;
      lock.unlock();
      applied_version_ = s.version;
      ApplySettings(s);
    }
  }
  ui::Command c;
  int handled = 0;
  while (handled < 32 && commands_.Pop(c)) {
    HandleCommand(c);
    ++handled;
  }
  // The model uncertainty rebuilds the nominal model and the controller: once it rests 0.15 s.
  if (session_ && pending_uncertainty_ && Clock::now() - uncertainty_asked_ > kUncertaintyRest) {
    pending_uncertainty_ = false;
    try {
      session_->SetUncertainty(uncertainty_value_);
      PublishScene();
    } catch (const std::exception& e) {
      CopyText(snap_.status, e.what());
    }
  }
}

// Sleeps until tick n of the paced schedule; returns the tick's start time.
Clock::time_point SimLoop::Pace(Pacing& p, bool paced) {
  const double period_ms = 1000.0 * p.dt / rtf_;
  if (!paced) return Clock::now();
  const Clock::time_point target =
      p.anchor +
      std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double, std::milli>(period_ms * static_cast<double>(p.n)));
  std::this_thread::sleep_until(target);
  const Clock::time_point start = Clock::now();
  const double late_ms = Ms(start - target);
  lateness_.Add(late_ms);
  if (late_ms > period_ms) ++p.st.late_ticks;
  if (late_ms > 50.0) {  // a stall: re-anchor instead of racing to catch up
    p.anchor = start;
    p.n = 0;
    ++p.st.resyncs;
  }
  return start;
}

// After a tick: a divergence pauses and says why; the end of the trajectory loops or pauses.
// In a lesson, the end of its A run (finished or diverged: a divergence is a result) starts B.
void SimLoop::WatchRunaway() {
  if (snap_.watch[0] || runaway_bound_.size() != session_->dof()) return;  // once a run
  const sim::Sample& x = session_->last();
  char text[160] = {0};
  for (int j = 0; j < x.f_hat.size() && j < runaway_bound_.size(); ++j) {
    if (std::abs(x.f_hat[j]) > runaway_bound_[j]) {
      std::snprintf(text, sizeof text,
                    "runaway at t = %.3f s: |f_hat_%d| = %.3g N m, over %.0fx joint %d's effort "
                    "limit",
                    x.t, j + 1, std::abs(x.f_hat[j]), kRunawayFactor, j + 1);
      break;
    }
  }
  const double w = std::max({x.w_norm_M, x.w_norm_C, x.w_norm_G, x.w_norm_F});
  if (!text[0] && w > kRunawayWeights) {
    std::snprintf(text, sizeof text, "runaway at t = %.3f s: a weight norm ||W|| = %.3g (> %.0g)",
                  x.t, w, kRunawayWeights);
  }
  if (!text[0]) return;
  CopyText(snap_.watch, text);
  if (pause_on_runaway_) {
    paused_ = true;
    CopyText(snap_.status, std::string(text) + " - paused (File > Pause on runaway)");
  }
}

void SimLoop::AfterTick(Pacing& p) {
  WatchRunaway();
  const auto status = session_->status();
  ran_out_ = status == sim::Session::Status::kFinished;
  if (status == sim::Session::Status::kDiverged) {
    paused_ = true;
    snap_.diverged = true;
    CopyText(snap_.status, session_->message().empty() ? "diverged" : session_->message());
  }
  if (lesson_ >= 0 && status != sim::Session::Status::kRunning) {
    if (lesson_arm_ == 0) {
      const std::string a_end = status == sim::Session::Status::kDiverged
                                    ? "A " + session_->message() + "; B running"
                                    : std::string();
      snap_.diverged = false;
      lesson_arm_ = 1;
      LoadLessonArm();
      if (lesson_ >= 0) CopyText(snap_.status, a_end);  // B's snapshot says how A ended
    } else {
      lesson_ = -1;
      paused_ = true;
      snap_.lesson = -1;
      if (status == sim::Session::Status::kFinished) {
        snap_.finished = true;
        CopyText(snap_.status,
                 "lesson finished: A is pinned as the reference (Runs tab); Space, Backspace or "
                 "the caption's close brings your session back");
      }
    }
  } else if (status == sim::Session::Status::kFinished) {
    if (loop_trajectory_) {
      const Clock::time_point r0 = Clock::now();
      session_->Reset();
      ShowInitialState();
      p.st.loop_reset_max_ms = std::max(p.st.loop_reset_max_ms, Ms(Clock::now() - r0));
    } else {
      paused_ = true;
      snap_.finished = true;
      CopyText(snap_.status, "trajectory finished: Backspace resets");
    }
  }
}

// Every 0.5 s: the measured real-time factor and the pacing figures.
void SimLoop::UpdateFigures(Pacing& p, Clock::time_point end, bool now) {
  if (!now && Ms(end - p.window_start) <= 500.0) return;
  LoopStats& st = p.st;
  if (p.window_wall > 0) snap_.rtf_measured = p.window_sim / p.window_wall;
  p.window_sim = p.window_wall = 0.0;
  p.window_start = end;
  snap_.lateness_p99_ms = lateness_.Percentile(0.99);
  snap_.tick_compute_ms = compute_.count ? compute_.sum_ms / compute_.count : 0.0;
  st.lateness_p50_ms = lateness_.Percentile(0.5);
  st.lateness_p99_ms = snap_.lateness_p99_ms;
  st.lateness_max_ms = lateness_.max_ms;
  st.compute_mean_ms = snap_.tick_compute_ms;
  st.compute_p99_ms = compute_.Percentile(0.99);
  st.rtf_desired = fast_ ? 0.0 : rtf_;
  FillRtf(&st);
  st.plot_samples_dropped = samples_.dropped();
  st.record_rows_dropped = recorder_ ? recorder_->dropped.load() : 0;
  std::lock_guard<std::mutex> lock(stats_mu_);
  stats_shared_ = st;
}

void SimLoop::Run(std::string scenario_path, bool start_paused, bool realtime) {
  pthread_setname_np(pthread_self(), "armlab-sim");  // for top -H, perf, gdb
  prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);            // wake within microseconds of the deadline
  const bool fifo = realtime && TrySetFifo(true);
  scheduler_ = fifo ? "SCHED_FIFO" : "SCHED_OTHER";
  paused_ = start_paused;
  Load(scenario_path);

  Pacing p;
  p.anchor = p.last_end = p.window_start = Clock::now();
  p.st.scheduler = scheduler_;
  double rtf_anchor = rtf_;
  bool fast_anchor = fast_, running_prev = false, fifo_now = fifo;
  bool in_batch = false;  // as fast as possible: inside a batch of ticks between two syncs
  Clock::time_point batch_start, batch_end;
  int64_t batch_ticks = 0;

  while (!quit_) {
    if (!in_batch) Sync();
    const bool can_step = session_ && session_->status() == sim::Session::Status::kRunning;
    if (!(can_step && (!paused_ || step_once_))) {
      // A run that stopped (paused, finished, a lesson's 20 ms arm) shows the figures of its
      // last stretch, however short, instead of those of an earlier one (or zeros).
      if (running_prev && p.window_wall > 0) UpdateFigures(p, Clock::now(), true);
      Publish();
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      running_prev = false;
      in_batch = false;
      continue;
    }
    p.dt = session_->reference().dt;
    // Paced: SCHED_FIFO (when allowed). As fast as possible: normal scheduling, so that the
    // window keeps drawing, at a raised weight when allowed (nice kFastNice: about 3x the share
    // of a nice-0 thread on a busy core; SCHED_FIFO starved the render and llvmpipe threads).
    if (fifo && fast_ == fifo_now) {
      fifo_now = TrySetFifo(!fast_) ? !fast_ : fifo_now;
      if (!fifo_now) TrySetNice(fast_ ? kFastNice : 0);
    }
    if (!running_prev || rtf_ != rtf_anchor || fast_ != fast_anchor) {  // a new schedule
      p.anchor = p.last_end = Clock::now();
      p.n = 0;
      if (!running_prev) {  // after a pause: the next figure measures running time only
        p.window_start = p.anchor;
        p.window_sim = p.window_wall = 0.0;
      }
      rtf_anchor = rtf_;
      fast_anchor = fast_;
    }
    const bool paced = !fast_ && !step_once_;
    const bool batched = fast_ && !step_once_;
    if (batched && !in_batch) {
      batch_start = Clock::now();
      // Until the buckets are sized (the first batch, or a slow arm), 1 ms batches.
      batch_end =
          batch_start + (plot_decimator_.ticks_per_bucket() > 1 ? kFastBatch : kFastBatch / 8);
      batch_ticks = 0;
    }
    if (!batched) plot_decimator_.SetTicksPerBucket(1);
    const Clock::time_point start = Pace(p, paced);
    StepRamps();
    session_->Step();
    const Clock::time_point end = Clock::now();
    compute_.Add(Ms(end - start));
    ++p.n;
    ++p.st.ticks;
    if (paced && running_prev) {
      p.st.sim_time_run_s += p.dt;
      p.st.wall_time_run_s += std::chrono::duration<double>(end - p.last_end).count();
    } else if (fast_ && running_prev && !step_once_) {
      p.st.sim_time_fast_s += p.dt;
      p.st.wall_time_fast_s += std::chrono::duration<double>(end - p.last_end).count();
    }
    if (running_prev) {  // single steps do not count: the measured RTF is frozen while paused
      p.window_sim += p.dt;
      p.window_wall += std::chrono::duration<double>(end - p.last_end).count();
    }
    p.last_end = end;
    running_prev = !step_once_;
    step_once_ = false;
    // A batch ends after kFastBatch of wall time, or with the run (finished, diverged).
    in_batch = batched && end < batch_end && session_->status() == sim::Session::Status::kRunning;
    batch_ticks += in_batch;
    AfterStep(!in_batch);
    if (history_ && history_->Due(*session_)) history_->Push(*session_);
    AfterTick(p);
    UpdateFigures(p, end);
    if (in_batch) continue;
    if (batched) {  // the scopes' buckets follow the stepping rate of the batch that ended
      const double wall = std::chrono::duration<double>(end - batch_start).count();
      int k = PlotDecimator::TicksPerBucket(wall > 0 ? (batch_ticks + 1) / wall : 0.0);
      // The window not draining (its first frames, a stall): coarser buckets, not drops.
      if (samples_.Size() > samples_.capacity() / 2)
        k = std::min(1000, std::max(k, 2 * plot_decimator_.ticks_per_bucket()));
      plot_decimator_.SetTicksPerBucket(k);
      p.st.plot_ticks_per_bucket_max = std::max(p.st.plot_ticks_per_bucket_max, k);
    }
    snap_.late_ticks = p.st.late_ticks;
    Publish();
  }
  Finish(p.st);
}

// Final figures and the state dump (off the hot path, the loop is over).
void SimLoop::Finish(LoopStats st) {
  timespec cpu{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu);
  st.cpu_time_s = static_cast<double>(cpu.tv_sec) + 1e-9 * static_cast<double>(cpu.tv_nsec);
  st.lateness_p50_ms = lateness_.Percentile(0.5);
  st.lateness_p99_ms = lateness_.Percentile(0.99);
  st.lateness_max_ms = lateness_.max_ms;
  st.compute_mean_ms = compute_.count ? compute_.sum_ms / compute_.count : 0.0;
  st.compute_p99_ms = compute_.Percentile(0.99);
  st.rtf_desired = fast_ ? 0.0 : rtf_;
  FillRtf(&st);
  st.plot_samples_dropped = samples_.dropped();
  {
    std::lock_guard<std::mutex> lock(stats_mu_);
    stats_shared_ = st;
  }
  nlohmann::json j;
  if (session_) {
    j["scenario"] = session_->scenario().path;
    j["controller"] = session_->controller_name();
    j["time_s"] = session_->time();
    j["tick"] = session_->tick();
    j["paused"] = paused_;
    j["diverged"] = session_->status() == sim::Session::Status::kDiverged;
    j["message"] = session_->message();
    j["uncertainty"] = session_->uncertainty();
    j["force_steps"] = snap_.force_steps;
    j["impulses"] = snap_.impulses;
    j["max_force_N"] = snap_.max_force_N;
    nlohmann::json gains;
    for (const auto& p : session_->Params()) gains[p.name] = *p.value;
    nlohmann::json pending;
    for (size_t i = 0; i < session_->Params().size(); ++i) {
      double v = 0.0;
      if (session_->PendingParam(static_cast<int>(i), &v)) pending[session_->Params()[i].name] = v;
    }
    if (!pending.empty()) j["gains_pending_reset"] = pending;
    j["gains"] = gains;
    nlohmann::json dist;
    for (int i = 0; i < ui::kDisturbances; ++i) {
      const auto f = static_cast<sim::DisturbanceField>(i);
      dist[sim::ToString(f)] = session_->Disturbance(f);
    }
    j["disturbances"] = dist;
    j["gain_set"] = session_->gain_set();
    nlohmann::json metrics;
    for (const auto& [k, v] : session_->metrics().Named()) metrics[k] = v;
    j["metrics"] = metrics;
    j["events"] = nlohmann::json::parse(
        sim::EventsJson(session_->events(), session_->event_tracker().settings()));
  }
  std::lock_guard<std::mutex> lock(state_mu_);
  state_json_ = j.dump(2);
}

}  // namespace armlab::gui
