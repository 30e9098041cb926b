// Session::SaveState / RestoreState (session_state.h: what a state holds).
#include "app/lab/session_state.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <random>

#include "app/lab/output_dir.h"
#include "app/lab/reference.h"
#include "app/lab/session.h"
#include "app/lab/session_impl.h"
#include "engine/plant/bullet_plant.h"

namespace armlab::sim {

uint64_t NewTimeline() {
  static const uint64_t process = [] {
    std::random_device rd;
    const uint64_t now =
        static_cast<uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
    return ((static_cast<uint64_t>(rd()) << 32) ^ rd() ^ now) | 1;
  }();
  static std::atomic<uint64_t> counter{0};
  // splitmix64 of the process's random part plus a counter: unique in the process, and two
  // processes' ids collide with probability ~2^-64.
  uint64_t z = process + 0x9e3779b97f4a7c15ULL * (++counter);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return (z ^ (z >> 31)) | 1;  // never 0
}

namespace {
size_t VecBytes(const Eigen::VectorXd& v) { return static_cast<size_t>(v.size()) * sizeof(double); }
template <typename T>
size_t CapBytes(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}
}  // namespace

size_t SessionState::Bytes() const {
  size_t b = sizeof(SessionState) + VecBytes(inject_tau);
  b += CapBytes(plant) + CapBytes(controller_state);
  for (const Eigen::VectorXd* v :
       {&sample.q_d, &sample.qd_d, &sample.q, &sample.qd, &sample.e, &sample.tau, &sample.r,
        &sample.rho, &sample.rho_hat, &sample.rho_lumped, &sample.f_hat, &sample.f,
        &sample.f_nominal, &metrics.joint_rms_rad, &metrics.peak_torque_Nm,
        &metrics.ndo_error_rms_Nm, &metrics.rho_lumped_rms_Nm}) {
    b += VecBytes(*v);
  }
  b += metrics.message.capacity();
  MetricsAccumulator& sc = const_cast<MetricsAccumulator&>(scores);
  sc.ForEachSum([&](const auto& x) {
    if constexpr (std::is_same_v<std::decay_t<decltype(x)>, Eigen::VectorXd>) b += VecBytes(x);
  });
  b += CapBytes(events.history) + CapBytes(event_samples) + CapBytes(event_list);
  const Learning& l = learning_result;
  b += CapBytes(l.windows);
  for (const std::vector<double>* v : {&l.t, &l.f_err, &l.f_err_nominal, &l.m_err, &l.c_err,
                                       &l.g_err, &l.w_M, &l.w_C, &l.w_G, &l.w_F}) {
    b += CapBytes(*v);
  }
  return b;
}

void Session::SaveState(SessionState* out, bool with_history) const {
  const Impl& m = *impl_;
  SessionState& s = *out;
  s.controller = controller_name_;
  s.dof = dof();
  s.dt = m.dt;
  s.timeline = timeline_;
  s.with_history = with_history;
  s.tick = tick_;
  s.t = t_;
  s.status = static_cast<int>(status_);
  s.plant.resize(m.plant->StateSize());
  m.plant->SaveState(s.plant.data());
  s.controller_state.resize(controller_->StateSize());
  controller_->SaveState(s.controller_state.data());
  s.sample = sample_;
  s.metrics = metrics_;
  s.scores = m.scores;
  s.rng = m.rng;
  s.normal = m.normal;
  s.step_until = m.step_until;
  s.step_force = m.step_force;
  s.impulse_tick = m.impulse_tick;
  s.impulse_force = m.impulse_force;
  s.grab_wrench_body = m.grab_wrench_body;
  s.inject_tau = m.inject_tau;
  s.inject_force = m.inject_force;
  s.grab_body = grab_.body;
  s.grab_point = grab_.point;
  s.grab_origin = grab_.origin;
  s.grab_dir = grab_.dir;
  events_.Save(&s.events);
  learning_.Save(&s.learning);
  s.log_rows = log_.rows();
  if (with_history) {
    // The open event's samples (sized once to the event window) and the histories.
    const size_t window =
        static_cast<size_t>(std::max(1LL, std::llround(events_.settings().window_s / m.dt)));
    if (s.event_samples.capacity() < 3 * window) s.event_samples.reserve(3 * window);
    s.event_samples.resize(3 * s.events.samples);
    events_.CopySamples(0, s.events.samples, s.event_samples.data());
    if (s.event_list.capacity() < EventTracker::kMaxEvents) {
      s.event_list.reserve(EventTracker::kMaxEvents);
    }
    s.event_list.assign(events_.events().begin(), events_.events().end());
    s.learning_result = learning_.result();
  } else {
    s.event_samples.clear();
    s.event_list.clear();
  }
}

namespace {
bool Fail(std::string* why, const std::string& text) {
  if (why) *why = text;
  return false;
}
}  // namespace

bool Session::RestoreState(const SessionState& s, std::string* why) {
  Impl& m = *impl_;
  if (s.controller != controller_name_) {
    return Fail(why, "the state is of controller " + s.controller + ", this session runs " +
                         controller_name_);
  }
  if (s.dof != dof() || std::abs(s.dt - m.dt) > 1e-12 * m.dt) {
    return Fail(why, "the state is of " + std::to_string(s.dof) + " joints at dt " +
                         std::to_string(s.dt) + " s, this session has " + std::to_string(dof()) +
                         " at dt " + std::to_string(m.dt) + " s");
  }
  if (s.controller_state.size() != controller_->StateSize()) {
    return Fail(why, "the controller's state has " + std::to_string(s.controller_state.size()) +
                         " values, this session's controller " +
                         std::to_string(controller_->StateSize()) +
                         " (a gain that needs a reset, e.g. nodes, differs)");
  }
  const bool own = s.timeline == timeline_ && s.tick <= tick_;
  if (!s.with_history && !own) {
    return Fail(why, "a snapshot without history restores only into its own timeline");
  }
  if (s.tick < 0 ||
      (!scenario_.trajectory.loop && static_cast<size_t>(s.tick) > reference_->size())) {
    return Fail(why, "the state's tick " + std::to_string(s.tick) + " is outside this run");
  }
  if (s.events.samples > 0 && s.event_samples.size() != 3 * s.events.samples) {
    return Fail(why, "the state lacks its open event's samples");
  }
  if (s.sample.dof() != dof() || s.sample.tau.size() != dof()) {
    return Fail(why, "the state's tick record is not of this arm");
  }
  // Everything that can refuse is checked before anything changes.
  const std::vector<ResponseEvent>* event_list = s.with_history ? &s.event_list : nullptr;
  const Learning* learning = s.with_history ? &s.learning_result : nullptr;
  if (!events_.Fits(s.events, event_list, !s.event_samples.empty())) {
    return Fail(why, "the state's event tracker does not fit this session's (event settings)");
  }
  if (!learning_.Fits(s.learning, learning)) {
    return Fail(why, "the state's learning tracker does not fit this session's");
  }
  if (!m.plant->RestoreState(s.plant.data(), s.plant.size())) {
    return Fail(why, "the state's plant does not fit this session's");
  }
  controller_->RestoreState(s.controller_state.data(), s.controller_state.size());
  events_.Restore(s.events, event_list, s.event_samples.data());
  learning_.Restore(s.learning, learning);
  // The log: cut back on its own timeline, else a new start at the next tick's row.
  if (own) {
    log_.DropNewest(options_.log_ring ? static_cast<size_t>(tick_ - s.tick)
                                      : log_.rows() - std::min(log_.rows(), s.log_rows));
  } else {
    log_.Clear();
  }
  tick_ = s.tick;
  t_ = s.t;
  status_ = static_cast<Status>(s.status);
  sample_ = s.sample;
  metrics_ = s.metrics;
  m.scores = s.scores;
  m.rng = s.rng;
  m.normal = s.normal;
  m.step_until = s.step_until;
  m.step_force = s.step_force;
  m.impulse_tick = s.impulse_tick;
  m.impulse_force = s.impulse_force;
  m.grab_wrench_body = s.grab_wrench_body;
  if (s.inject_tau.size() == dof()) {
    m.inject_tau = s.inject_tau;
  } else {
    m.inject_tau.resize(0);
  }
  m.inject_force = s.inject_force;
  grab_.body = s.grab_body;
  grab_.point = s.grab_point;
  grab_.origin = s.grab_origin;
  grab_.dir = s.grab_dir;
  return true;
}

StateIdentity IdentityOf(const Session& session, const SessionState& state) {
  StateIdentity id;
  id.scenario = session.scenario().name;
  id.reference_key = ReferenceKey(session.scenario());
  id.controller = state.controller;
  id.dof = state.dof;
  id.dt = state.dt;
  id.tick = state.tick;
  id.t = state.t;
  return id;
}

void WriteStateFile(const std::string& path, const StateIdentity& id, const SessionState& state) {
  const std::string bytes = StateFileBytes(id, state);
  OutputFile file(path, "--state-out");
  WriteTextFile(file.staging(), bytes);
  file.Commit();
}

void CheckStateIdentity(const std::string& path, const StateIdentity& id, const Session& session) {
  std::string differs = StateIdentityDifferences(
      id, session.scenario().name, ReferenceKey(session.scenario()), session.controller_name());
  if (id.dof != session.dof()) {
    differs += (differs.empty() ? "" : "; ") + std::to_string(id.dof) +
               " joints (this run: " + std::to_string(session.dof()) + ")";
  }
  if (!differs.empty()) {
    throw ScenarioError(path + ": the state file is for another run: " + differs);
  }
}

void RestoreStateFile(const std::string& path, Session* session) {
  StateIdentity id;
  SessionState state;
  ReadStateFile(path, &id, &state);
  CheckStateIdentity(path, id, *session);
  std::string why;
  if (!session->RestoreState(state, &why)) throw ScenarioError(path + ": " + why);
}

}  // namespace armlab::sim
