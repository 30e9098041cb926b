#include "app/loops/link_loop.h"

#include <pthread.h>

#include <chrono>
#include <cstdio>
#include <exception>

#include "engine/link/joint_trajectory.h"

namespace armlab::gui {
namespace {

constexpr const char* kExecuteStarted = "execute: started";

constexpr std::size_t kMaxPendingSamples = std::size_t{1} << 14;  // when nobody copies
constexpr std::size_t kMaxPendingEvents = 256;

const char* Name(ui::LinkCommandType t) {
  switch (t) {
    case ui::LinkCommandType::kConnect:
      return "connect";
    case ui::LinkCommandType::kDisconnect:
      return "disconnect";
    case ui::LinkCommandType::kServoOn:
      return "servo on";
    case ui::LinkCommandType::kServoOff:
      return "servo off";
    case ui::LinkCommandType::kSetMode:
      return "mode";
    case ui::LinkCommandType::kExecute:
      return "execute";
    case ui::LinkCommandType::kClearAlarm:
      return "clear alarm";
  }
  return "?";
}

link::LinkMode ToLinkMode(ui::LinkModeChoice m) {
  switch (m) {
    case ui::LinkModeChoice::kMirror:
      return link::LinkMode::kMirror;
    case ui::LinkModeChoice::kExecute:
      return link::LinkMode::kExecute;
    case ui::LinkModeChoice::kMonitor:
      break;
  }
  return link::LinkMode::kMonitor;
}

const char* Name(link::ExecutePhase p) {
  switch (p) {
    case link::ExecutePhase::kApproach:
      return "approach";
    case link::ExecutePhase::kRunning:
      return "running";
    case link::ExecutePhase::kDone:
      return "done";
    case link::ExecutePhase::kIdle:
      break;
  }
  return "idle";
}

std::string RunLabel(const CompletedRun& r) {
  char text[256];
  std::snprintf(text, sizeof text, "run %llu, %s, %.2f s",
                static_cast<unsigned long long>(r.run_id), r.controller.c_str(),
                r.dt * static_cast<double>(r.ticks() > 0 ? r.ticks() - 1 : 0));
  return text;
}

}  // namespace

LinkLoop::LinkLoop(MirrorSource mirror, RunSource runs)
    : mirror_(std::move(mirror)), runs_(std::move(runs)) {}

LinkLoop::~LinkLoop() { Stop(); }

void LinkLoop::Start() {
  if (thread_.joinable()) return;
  quit_ = false;
  thread_ = std::thread([this] { Run(); });
}

void LinkLoop::Stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    quit_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  session_.Disconnect();
}

void LinkLoop::Post(const ui::LinkCommand& command) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    queue_.push_back(command);
    view_.busy = true;
  }
  wake_.notify_all();
}

void LinkLoop::CopyView(ui::LinkView* out) {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<ui::LinkJointSample> samples = std::move(view_.samples);
  std::vector<std::string> events = std::move(view_.events);
  view_.samples.clear();
  view_.events.clear();
  *out = view_;
  out->samples = std::move(samples);
  out->events = std::move(events);
}

std::string LinkLoop::Handle(const ui::LinkCommand& c) {
  std::string why;
  switch (c.type) {
    case ui::LinkCommandType::kConnect: {
      link::LinkConfig config;
      config.device = c.device;
      config.tables_dir = c.tables_dir;
      config.rate_hz = c.rate_hz;
      // The window's emulated robot on a socket pair: no pty kernel worker between the link's
      // and the emulator's real-time threads (issue 21 item 4; engine/link/emulator.h).
      config.emu_socket_pair = true;
      session_.SetConfig(config);
      return robot_.Configure(&why) ? std::string() : why;
    }
    case ui::LinkCommandType::kDisconnect:
      session_.Disconnect();
      return "";
    case ui::LinkCommandType::kServoOn:
      return robot_.Activate(&why) ? std::string() : why;
    case ui::LinkCommandType::kServoOff:
      robot_.Deactivate();
      return "";
    case ui::LinkCommandType::kSetMode:
      session_.SetMode(ToLinkMode(c.mode));
      return "";
    case ui::LinkCommandType::kExecute:
      return Execute(c);
    case ui::LinkCommandType::kClearAlarm:
      return session_.ClearAlarm(&why) ? std::string() : why;
  }
  return "";
}

// The real arm (its own model): the joints its simulated run followed, unmapped; any other
// model: the scenario's D-H joint reference q_d.
std::string LinkLoop::Execute(const ui::LinkCommand& c) {
  std::string why;
  if (c.model && link::IsRealArm(*c.model)) {
    const std::shared_ptr<const CompletedRun> run = runs_ ? runs_() : nullptr;
    if (!run || run->dof != link::kRealJoints || !run->model || !link::IsRealArm(*run->model) ||
        run->ticks() < 2)
      return "no completed simulated run of this arm yet: let the simulation reach the end of "
             "its trajectory, then Execute";
    auto q = std::make_shared<std::vector<link::RealJoints>>(run->ticks());
    for (size_t k = 0; k < q->size(); ++k)
      for (int j = 0; j < link::kRealJoints; ++j)
        (*q)[k][j] = run->q[k * link::kRealJoints + static_cast<size_t>(j)];
    link::RealJointPath path;
    path.dt = run->dt;
    path.q = q;
    session_.SetRealTrajectory(path.AsFunction());
    if (!session_.StartExecute(&why)) return why;
    gap_ = std::make_unique<link::RealGapAccumulator>(run->model);
    execute_source_ = "the simulated " + RunLabel(*run) + ", no D-H mapping";
    execute_note_.clear();
    return "";
  }
  if (!c.q_d || c.q_d->empty()) return "no joint reference (load a scenario)";
  const auto q_d = c.q_d;  // immutable, owned by the trajectory
  const double dt = c.dt;
  session_.SetTrajectory([q_d, dt](double t, link::DhJoints* out) {
    const std::size_t k = static_cast<std::size_t>(t / dt);
    if (k >= q_d->size() || (*q_d)[k].size() != 6) return false;
    *out = (*q_d)[k];
    return true;
  });
  if (!session_.StartExecute(&why)) return why;
  gap_.reset();
  execute_source_ = "the scenario's q_d(t), through the D-H mapping";
  // What `armlab link` says of the same q_d: how far it leaves the real joint limits.
  double worst = 0.0, at = 0.0;
  int joint = 0;
  for (std::size_t k = 0; k < q_d->size(); ++k) {
    if ((*q_d)[k].size() != 6) continue;
    int j = 0;
    const double out = link::JointTrajectory::OutsideRealLimits((*q_d)[k], &j);
    if (out > worst) {
      worst = out;
      joint = j;
      at = static_cast<double>(k) * dt;
    }
  }
  execute_note_ = worst > 0.0 ? link::JointTrajectory::LimitsNote(worst, joint, at) : "";
  return "";
}

void LinkLoop::Mirror() {
  ui::LinkJoints q;
  if (robot_.lifecycle() != RobotLifecycle::kActive || !mirror_ || !mirror_(&q)) return;
  robot_.Write(q);  // refused (false) unless in Mirror mode: nothing to do then
}

void LinkLoop::PublishView() {
  const link::LinkSnapshot snap = session_.Snapshot();
  drained_.clear();
  events_.clear();
  session_.DrainSamples(&drained_);
  session_.DrainEvents(&events_);
  const std::shared_ptr<const CompletedRun> run = runs_ ? runs_() : nullptr;
  const bool run_ready = run && run->model && link::IsRealArm(*run->model);
  std::lock_guard<std::mutex> lock(mu_);
  ui::LinkView& v = view_;
  v.sim_run = run_ready ? RunLabel(*run) : std::string();
  v.real_arm = gap_ != nullptr;
  v.execute_source = execute_source_;
  v.execute_phase = Name(snap.execute_phase);
  v.execute_note = execute_note_;
  // "execute: started" when the command is carried out; "done" once the execution is.
  if (snap.execute_phase == link::ExecutePhase::kDone && message_ == kExecuteStarted)
    message_ = "execute: done";
  for (int j = 0; j < link::kRealJoints; ++j) v.q_measured_real[j] = snap.q_measured_real[j];
  v.state = link::ToString(snap.state);
  v.mode = link::ToString(snap.mode);
  v.connected =
      snap.state != link::LinkState::kDisconnected && snap.state != link::LinkState::kHungUp;
  v.servo_on = snap.servo_on;
  v.alarm = snap.alarm;
  v.alarm_reason = snap.alarm_reason;
  v.device = snap.device;
  v.replies = snap.stats.replies;
  v.misses = snap.stats.misses;
  v.rtt_p99_s = snap.stats.rtt_p99_s;
  v.measured_valid = snap.measured_valid;
  v.q_measured = snap.q_measured;
  v.message = message_;
  v.busy = !queue_.empty();
  for (const link::LinkSample& s : drained_) {
    if (v.samples.size() >= kMaxPendingSamples) v.samples.erase(v.samples.begin());
    ui::LinkJointSample u;
    u.t = s.time_s;
    u.q_desired = s.q_desired;
    u.q_measured = s.q_measured;
    if (gap_) {
      gap_->Add(s);
      u.real = true;
      for (int j = 0; j < link::kRealJoints; ++j) {
        u.q_sim[j] = s.q_desired_real[j];
        u.q_meas[j] = s.q_measured_real[j];
      }
      u.p_sim = gap_->Tip(s.q_desired_real);
      u.p_meas = gap_->Tip(s.q_measured_real);
    }
    v.samples.push_back(u);
  }
  if (gap_) {
    const link::RealGap g = gap_->gap();
    v.gap.ticks = g.ticks;
    for (int j = 0; j < link::kRealJoints; ++j) {
      v.gap.rms[j] = g.rms[j];
      v.gap.max[j] = g.max[j];
    }
    v.gap.tip_rms_m = g.tip_rms_m;
    v.gap.tip_max_m = g.tip_max_m;
    v.gap.tip_rms_same_tick_m = g.tip_rms_same_tick_m;
  } else {
    v.gap = ui::LinkGap{};
  }
  for (const link::LinkEvent& e : events_) {
    if (v.events.size() >= kMaxPendingEvents) v.events.erase(v.events.begin());
    char line[512];
    std::snprintf(line, sizeof line, "%7.2f s  %s", e.time_s, e.text.c_str());
    v.events.emplace_back(line);
  }
}

void LinkLoop::Run() {
  pthread_setname_np(pthread_self(), "armlab-linkloop");
  while (!quit_) {
    ui::LinkCommand c;
    bool have = false;
    {
      std::unique_lock<std::mutex> lock(mu_);
      wake_.wait_for(lock, std::chrono::milliseconds(10),
                     [this] { return quit_.load() || !queue_.empty(); });
      if (quit_) break;
      if (!queue_.empty()) {
        c = queue_.front();
        have = true;
        view_.busy = true;
      }
    }
    if (have) {
      std::string err;
      try {
        err = Handle(c);
      } catch (const std::exception& e) {
        err = e.what();
      }
      message_ = !err.empty()                              ? std::string(Name(c.type)) + ": " + err
                 : c.type == ui::LinkCommandType::kExecute ? std::string(kExecuteStarted)
                                                           : std::string(Name(c.type)) + ": done";
      std::lock_guard<std::mutex> lock(mu_);
      queue_.pop_front();
    }
    Mirror();
    PublishView();
  }
}

}  // namespace armlab::gui
