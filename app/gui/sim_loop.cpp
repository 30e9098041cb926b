#include "app/gui/sim_loop.h"

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "app/command.h"
#include "control/controller.h"
#include "engine/sim/lessons.h"
#include "engine/sim/scenario.h"
#include "engine/sim/session.h"

namespace armlab::gui {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

void CopyText(std::array<char, 160>& dst, const std::string& src) {
  dst.fill('\0');
  std::snprintf(dst.data(), dst.size(), "%s", src.c_str());
}

bool TrySetFifo(bool on) {
  sched_param sp{};
  sp.sched_priority = on ? 20 : 0;
  return pthread_setschedparam(pthread_self(), on ? SCHED_FIFO : SCHED_OTHER, &sp) == 0;
}

}  // namespace

// CSV rows of the tick record, written by their own thread so that the loop never waits on
// the disk. Same header and number format as the headless logs (sim::WriteCsvRow). The ring of
// rows is allocated when recording starts, sized for the session's columns.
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
  FILE* file = nullptr;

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
      sim::WriteCsvRow(file, slots.data() + (t & (kRows - 1)) * static_cast<size_t>(columns),
                       columns);
      tail.store(++t, std::memory_order_release);
      written.fetch_add(1, std::memory_order_relaxed);
      ++n;
    }
    return n;
  }

  bool Open(const std::string& path, const std::vector<std::string>& names) {
    file = std::fopen(path.c_str(), "w");
    if (!file) return false;
    columns = static_cast<int>(names.size());
    slots.assign(kRows * names.size(), 0.0);
    sim::WriteCsvHeader(file, names);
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
      std::fclose(file);
    });
    return true;
  }
  ~Recorder() {
    done.store(true, std::memory_order_release);
    if (writer.joinable()) writer.join();
  }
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

void SimLoop::Load(const std::string& path, const sim::Scenario* given) {
  snap_.loading = true;
  Publish();
  std::string error;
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
  }
  snap_.loading = false;
  if (!session_) {
    CopyText(snap_.status, error);
    std::lock_guard<std::mutex> lock(scene_mu_);
    scene_shared_.error = error;
    scene_shared_.version = ++scene_version_;
    return;
  }
  if (!error.empty()) {  // a failed reload keeps the previous session
    std::lock_guard<std::mutex> lock(scene_mu_);
    scene_shared_.error = error;
    scene_shared_.version = ++scene_version_;
    return;
  }
  recorder_.reset();
  const sim::Disturbances& d = session_->disturbances();
  ui::Settings init = applied_;
  auto first = [](const Eigen::VectorXd& v, double def) { return v.size() ? v[0] : def; };
  init.coulomb = first(d.coulomb_Nm, 0.0);
  init.viscous = first(d.viscous_Nms, 0.0);
  init.sine_amplitude = first(d.tau_amp_Nm, 0.0);
  init.sine_frequency = first(d.tau_freq_rad_s, 1.0);
  init.torque_noise = d.torque_noise_Nm;
  init.q_noise = d.q_noise_rad;
  init.uncertainty = session_->uncertainty();
  if (d.force_step.magnitude_N > 0) init.force_magnitude = d.force_step.magnitude_N;
  init.force_along_gravity = d.force_step.along_gravity;
  const Eigen::Vector3d g = session_->true_model().gravity;
  init.force_direction = d.force_step.along_gravity || d.force_step.direction.norm() < 1e-9
                             ? Eigen::Vector3d(g.normalized())
                             : Eigen::Vector3d(d.force_step.direction.normalized());
  if (std::isfinite(d.force_step.duration_s) && d.force_step.duration_s > 0) {
    init.force_duration = d.force_step.duration_s;
  }
  init.loop_trajectory = applied_.loop_trajectory || session_->scenario().trajectory.loop;
  init.force_held = false;
  applied_ = init;
  const uint64_t run_id = snap_.run_id;
  snap_ = ui::Snapshot{};
  snap_.run_id = run_id;
  snap_.duration = session_->scenario().duration_s;
  // The record's scope channels, in the order PlotSample::v carries them.
  scope_channels_.clear();
  const auto& channels = session_->layout().channels;
  for (size_t i = 0; i < channels.size(); ++i) {
    if (channels[i].scope && scope_channels_.size() < size_t{ui::kMaxChannels}) {
      scope_channels_.push_back(static_cast<int>(i));
    }
  }
  PublishScene();
  ShowInitialState();
  std::lock_guard<std::mutex> lock(scene_mu_);
  scene_shared_.initial = init;
  scene_shared_.scenario_path = path;
  scene_shared_.error.clear();
}

// After a reset or a load: the snapshot shows the new initial state at once (t = 0, the arm at
// q0 on the path, metrics empty), paused or not, and the UI starts a new run.
void SimLoop::ShowInitialState() {
  const sim::Sample& x = session_->last();
  ++snap_.run_id;
  snap_.tick = 0;
  snap_.t = 0.0;
  snap_.dof = x.dof();
  snap_.q = x.q;
  snap_.q_d = x.q_d;
  snap_.tau = x.tau;
  snap_.p = x.p;
  snap_.p_d = x.p_d;
  snap_.R = x.R.toRotationMatrix();
  snap_.R_d = x.R_d.toRotationMatrix();
  snap_.f_ext.setZero();
  snap_.metrics = ui::Metrics{};
  snap_.metrics.joint_rms = ui::JointVec::Zero(x.dof());
  snap_.lesson = lesson_;
  snap_.lesson_arm = lesson_arm_;
  Publish();
}

// One arm of the running lesson: its scenario (the lesson's file, shared and arm overrides),
// not looped, running.
void SimLoop::LoadLessonArm() {
  const sim::Lesson& l = sim::Lessons()[static_cast<size_t>(lesson_)];
  const std::string path = app::AssetPath(l.scenario);
  try {
    sim::Scenario sc = sim::LessonScenario(l, path, lesson_arm_ == 1);
    sc.trajectory.loop = false;
    Load(path, &sc);
    paused_ = false;
  } catch (const std::exception& e) {
    CopyText(snap_.status, e.what());
    lesson_ = -1;
  }
}

void SimLoop::PublishScene() {
  ui::SceneInfo info;
  if (!model_) model_ = std::make_shared<const ArmModel>(session_->true_model());
  info.model = model_;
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
    v.kind = static_cast<ui::ParamKind>(p.kind);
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
    ui::LessonInfo li{l.name, l.title, l.caption, l.a.label, l.b.label, 0.0, 0.0};
    for (const sim::LessonPlot& p : l.plots) {
      if (p.milliseconds()) {
        li.window_s = p.t1_s - p.t0_s;
        li.t_end_s = p.t1_s;
      }
    }
    info.lessons.push_back(li);
  }
  const sim::Reference& ref = session_->reference();
  info.dt = ref.dt;
  const size_t stride = std::max<size_t>(1, ref.size() / 4000);
  for (size_t k = 0; k < ref.size(); k += stride) info.path_d.push_back(ref.p[k]);
  info.q_d = ref.q;
  std::lock_guard<std::mutex> lock(scene_mu_);
  info.initial = scene_shared_.initial;
  info.scenario_path = scene_shared_.scenario_path;
  info.version = ++scene_version_;
  scene_shared_ = std::move(info);
}

void SimLoop::ApplySettings(const ui::Settings& s, bool force) {
  if (!session_) return;
  sim::Disturbances& d = session_->disturbances();
  const ui::Settings& a = applied_;
  if (force || s.coulomb != a.coulomb) d.coulomb_Nm.setConstant(s.coulomb);
  if (force || s.viscous != a.viscous) d.viscous_Nms.setConstant(s.viscous);
  if (force || s.sine_amplitude != a.sine_amplitude) d.tau_amp_Nm.setConstant(s.sine_amplitude);
  if (force || s.sine_frequency != a.sine_frequency) d.tau_freq_rad_s.setConstant(s.sine_frequency);
  d.torque_noise_Nm = s.torque_noise;
  d.q_noise_rad = s.q_noise;
  const Eigen::Vector3d g = session_->true_model().gravity;
  const Eigen::Vector3d dir = s.force_along_gravity || s.force_direction.norm() < 1e-9
                                  ? Eigen::Vector3d(g.normalized())
                                  : Eigen::Vector3d(s.force_direction.normalized());
  d.held_force_N =
      s.force_held ? Eigen::Vector3d(dir * s.force_magnitude) : Eigen::Vector3d::Zero();
  if (s.uncertainty != session_->uncertainty()) pending_uncertainty_ = s.uncertainty;
  if (s.rtf != a.rtf || s.as_fast_as_possible != a.as_fast_as_possible) {
    rtf_ = std::clamp(s.rtf, 0.05, 1.0);
    fast_ = s.as_fast_as_possible;
  }
  applied_ = s;
}

void SimLoop::HandleCommand(const ui::Command& c) {
  using T = ui::CommandType;
  if (c.type == T::kLoadScenario) {
    Load(c.path.data());
    return;
  }
  if (!session_) return;
  const ui::Settings& s = applied_;
  const Eigen::Vector3d g = session_->true_model().gravity;
  const Eigen::Vector3d dir = s.force_along_gravity || s.force_direction.norm() < 1e-9
                                  ? Eigen::Vector3d(g.normalized())
                                  : Eigen::Vector3d(s.force_direction.normalized());
  try {
    switch (c.type) {
      case T::kPause:
        paused_ = true;
        break;
      case T::kRun:
        if (session_->status() == sim::Session::Status::kRunning) paused_ = false;
        break;
      case T::kStep:
        paused_ = true;
        step_once_ = session_->status() == sim::Session::Status::kRunning;
        break;
      case T::kReset:
        session_->Reset();
        if (snap_.diverged || snap_.finished) paused_ = false;
        snap_.diverged = snap_.finished = false;
        snap_.status.fill('\0');
        lesson_ = -1;
        ShowInitialState();
        break;
      case T::kRunLesson:
        if (c.index >= 0 && c.index < static_cast<int>(sim::Lessons().size())) {
          lesson_ = c.index;
          lesson_arm_ = 0;
          LoadLessonArm();
        }
        break;
      case T::kSetParam:
        SetParam(c);
        break;
      case T::kSwitchController:
        if (c.index >= 0 && c.index < static_cast<int>(controller_names_.size())) {
          session_->SetController(controller_names_[static_cast<size_t>(c.index)]);
          PublishScene();
        }
        break;
      case T::kResetWeights:
        session_->ResetController();
        break;
      case T::kForceStep:
        session_->InjectForceStep(dir * s.force_magnitude, s.force_duration);
        ++snap_.force_steps;
        break;
      case T::kImpulse:
        session_->InjectImpulse(dir * s.impulse);
        ++snap_.impulses;
        break;
      case T::kStartRecording: {
        recorder_.reset();
        auto r = std::make_unique<Recorder>();
        if (r->Open(c.path.data(), session_->layout().names)) {
          recorder_ = std::move(r);
        } else {
          CopyText(snap_.status, std::string("cannot record to ") + c.path.data());
        }
        break;
      }
      case T::kStopRecording:
        recorder_.reset();
        break;
      case T::kLoadScenario:
        break;
    }
    if (c.type == T::kLoadScenario) lesson_ = -1;
  } catch (const std::exception& e) {
    CopyText(snap_.status, e.what());
  }
}

// A gain by name, into the table the UI drew; acknowledged in the snapshot.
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
  } else {
    const sim::ParamResult r = session_->ApplyParam(ack.name.data(), c.value);
    ack.value = r.value;
    status = r.status == sim::ParamStatus::kRejected
                 ? (r.index < 0 ? "rejected: no such gain" : "rejected: not a number")
                 : sim::ToString(r.status);
  }
  ack.status.fill('\0');
  std::snprintf(ack.status.data(), ack.status.size(), "%s", status);
}

// Everything the UI sees of one tick comes from the session's tick record.
void SimLoop::AfterStep() {
  const sim::Session& s = *session_;
  const sim::Sample& x = s.last();
  const auto& channels = s.layout().channels;
  ui::PlotSample ps;
  ps.t = x.t;
  ps.n = static_cast<int>(scope_channels_.size());
  for (int i = 0; i < ps.n; ++i) {
    const sim::Channel& c = channels[static_cast<size_t>(scope_channels_[static_cast<size_t>(i)])];
    ps.v[static_cast<size_t>(i)] = static_cast<float>(c.Value(x));
  }
  samples_.Push(ps);
  if (recorder_) {
    if (double* row = recorder_->Claim()) {
      sim::FillRow(channels, x, row);
      recorder_->Commit();
    }
  }

  snap_.tick = static_cast<uint64_t>(s.tick());
  snap_.t = x.t;
  snap_.dof = x.dof();
  snap_.q = x.q;
  snap_.q_d = x.q_d;
  snap_.tau = x.tau;
  snap_.p = x.p;
  snap_.p_d = x.p_d;
  snap_.R = x.R.toRotationMatrix();
  snap_.R_d = x.R_d.toRotationMatrix();
  snap_.f_ext = x.f_ext_N;
  snap_.max_force_N = std::max(snap_.max_force_N, x.f_ext_N.norm());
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
}

void SimLoop::Publish() {
  snap_.paused = paused_;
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
  }
  std::unique_lock<std::mutex> lock(snapshot_mu_, std::try_to_lock);
  if (lock.owns_lock()) snapshot_shared_ = snap_;
}

void SimLoop::Run(std::string scenario_path, bool start_paused, bool realtime) {
  prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);  // wake within microseconds of the deadline
  const bool fifo = realtime && TrySetFifo(true);
  scheduler_ = fifo ? "SCHED_FIFO" : "SCHED_OTHER";
  paused_ = start_paused;
  Load(scenario_path);
  ApplySettings(applied_, true);

  Clock::time_point anchor = Clock::now(), last_end = anchor, window_start = anchor;
  int64_t n = 0;  // ticks since the anchor
  double window_sim = 0.0, window_wall = 0.0;
  double dt = 0.001, rtf_anchor = rtf_;
  bool fast_anchor = fast_, running_prev = false, fifo_now = fifo;
  LoopStats st;
  st.scheduler = scheduler_;

  while (!quit_) {
    // --- sync point: settings and commands ---
    {
      std::unique_lock<std::mutex> lock(settings_mu_, std::try_to_lock);
      if (lock.owns_lock() && settings_shared_.version != applied_version_) {
        const ui::Settings s = settings_shared_;
        lock.unlock();
        applied_version_ = s.version;
        ApplySettings(s, false);
      }
    }
    ui::Command c;
    int handled = 0;
    while (handled < 32 && commands_.Pop(c)) {
      HandleCommand(c);
      ++handled;
    }
    if (session_ && pending_uncertainty_ >= 0.0) {  // rebuilds the nominal model: debounce
      const double now_s = std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
      if (last_uncertainty_change_ < 0) last_uncertainty_change_ = now_s;
      if (now_s - last_uncertainty_change_ > 0.15) {
        try {
          session_->SetUncertainty(pending_uncertainty_);
          PublishScene();
        } catch (const std::exception& e) {
          CopyText(snap_.status, e.what());
        }
        pending_uncertainty_ = -1.0;
        last_uncertainty_change_ = -1.0;
      }
    }

    const bool can_step = session_ && session_->status() == sim::Session::Status::kRunning;
    const bool run = can_step && (!paused_ || step_once_);
    if (!run) {
      Publish();
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      running_prev = false;
      continue;
    }
    dt = session_->reference().dt;
    if (fifo && fast_ == fifo_now) fifo_now = TrySetFifo(!fast_) ? !fast_ : fifo_now;
    const double period_ms = 1000.0 * dt / rtf_;
    if (!running_prev || rtf_ != rtf_anchor || fast_ != fast_anchor) {
      anchor = Clock::now();
      last_end = anchor;
      n = 0;
      rtf_anchor = rtf_;
      fast_anchor = fast_;
    }
    const bool paced = !fast_ && !step_once_;
    Clock::time_point start;
    if (paced) {
      const Clock::time_point target =
          anchor +
          std::chrono::duration_cast<Clock::duration>(
              std::chrono::duration<double, std::milli>(period_ms * static_cast<double>(n)));
      std::this_thread::sleep_until(target);
      start = Clock::now();
      const double late_ms = Ms(start - target);
      lateness_.Add(late_ms);
      if (late_ms > period_ms) ++st.late_ticks;
      if (late_ms > 50.0) {  // a stall: re-anchor instead of racing to catch up
        anchor = start;
        n = 0;
        ++st.resyncs;
      }
    } else {
      start = Clock::now();
    }
    session_->Step();
    const Clock::time_point end = Clock::now();
    compute_.Add(Ms(end - start));
    ++n;
    ++st.ticks;
    if (paced && running_prev) {
      st.sim_time_run_s += dt;
      st.wall_time_run_s += std::chrono::duration<double>(end - last_end).count();
    }
    if (paced && running_prev) {  // single steps and restarts do not count: frozen while paused
      window_sim += dt;
      window_wall += std::chrono::duration<double>(end - last_end).count();
    }
    last_end = end;
    running_prev = !step_once_;
    step_once_ = false;
    AfterStep();

    const auto status = session_->status();
    if (status == sim::Session::Status::kDiverged) {
      paused_ = true;
      snap_.diverged = true;
      CopyText(snap_.status, session_->message().empty() ? "diverged" : session_->message());
    }
    if (lesson_ >= 0 && status != sim::Session::Status::kRunning) {
      // A lesson's arm ended (a divergence is a result): B follows A, back to back.
      if (lesson_arm_ == 0) {
        snap_.diverged = false;
        snap_.status.fill('\0');
        lesson_arm_ = 1;
        LoadLessonArm();
      } else {
        lesson_ = -1;
        paused_ = true;
        snap_.lesson = -1;
        if (status == sim::Session::Status::kFinished) {
          snap_.finished = true;
          CopyText(snap_.status, "lesson finished: A is pinned as the reference");
        }
      }
    } else if (status == sim::Session::Status::kFinished) {
      if (applied_.loop_trajectory) {
        const Clock::time_point r0 = Clock::now();
        session_->Reset();
        ShowInitialState();
        st.loop_reset_max_ms = std::max(st.loop_reset_max_ms, Ms(Clock::now() - r0));
      } else {
        paused_ = true;
        snap_.finished = true;
        CopyText(snap_.status, "trajectory finished: Backspace resets");
      }
    }
    if (Ms(end - window_start) > 500.0) {
      snap_.rtf_measured = window_wall > 0 ? window_sim / window_wall : 0.0;
      window_sim = window_wall = 0.0;
      window_start = end;
      snap_.lateness_p99_ms = lateness_.Percentile(0.99);
      snap_.tick_compute_ms = compute_.count ? compute_.sum_ms / compute_.count : 0.0;
      st.lateness_p50_ms = lateness_.Percentile(0.5);
      st.lateness_p99_ms = snap_.lateness_p99_ms;
      st.lateness_max_ms = lateness_.max_ms;
      st.compute_mean_ms = snap_.tick_compute_ms;
      st.compute_p99_ms = compute_.Percentile(0.99);
      st.rtf_desired = fast_ ? 0.0 : rtf_;
      st.rtf_measured = st.wall_time_run_s > 0 ? st.sim_time_run_s / st.wall_time_run_s : 0.0;
      st.plot_samples_dropped = samples_.dropped();
      st.record_rows_dropped = recorder_ ? recorder_->dropped.load() : 0;
      std::lock_guard<std::mutex> lock(stats_mu_);
      stats_shared_ = st;
    }
    snap_.late_ticks = st.late_ticks;
    Publish();
  }

  // Final figures and the state dump (off the hot path, the loop is over).
  timespec cpu{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu);
  st.cpu_time_s = static_cast<double>(cpu.tv_sec) + 1e-9 * static_cast<double>(cpu.tv_nsec);
  st.lateness_p50_ms = lateness_.Percentile(0.5);
  st.lateness_p99_ms = lateness_.Percentile(0.99);
  st.lateness_max_ms = lateness_.max_ms;
  st.compute_mean_ms = compute_.count ? compute_.sum_ms / compute_.count : 0.0;
  st.compute_p99_ms = compute_.Percentile(0.99);
  st.rtf_desired = fast_ ? 0.0 : rtf_;
  st.rtf_measured = st.wall_time_run_s > 0 ? st.sim_time_run_s / st.wall_time_run_s : 0.0;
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
    const sim::Disturbances& d = session_->disturbances();
    j["disturbances"] = {{"coulomb_Nm", d.coulomb_Nm.size() ? d.coulomb_Nm[0] : 0.0},
                         {"viscous_Nms", d.viscous_Nms.size() ? d.viscous_Nms[0] : 0.0},
                         {"tau_amp_Nm", d.tau_amp_Nm.size() ? d.tau_amp_Nm[0] : 0.0},
                         {"tau_freq_rad_s", d.tau_freq_rad_s.size() ? d.tau_freq_rad_s[0] : 0.0},
                         {"torque_noise_Nm", d.torque_noise_Nm},
                         {"q_noise_rad", d.q_noise_rad}};
    nlohmann::json metrics;
    for (const auto& [k, v] : session_->metrics().Named()) metrics[k] = v;
    j["metrics"] = metrics;
  }
  std::lock_guard<std::mutex> lock(state_mu_);
  state_json_ = j.dump(2);
}

}  // namespace armlab::gui
