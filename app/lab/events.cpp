#include "app/lab/events.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

namespace armlab::sim {

namespace {
// A change of the tip force below this is not an event (N; the force is set, not measured).
constexpr double kForceTolerance_N = 1e-9;
}  // namespace

const char* ToString(EventKind kind) {
  switch (kind) {
    case EventKind::kForceStepOn:
      return "force_step_on";
    case EventKind::kForceStepOff:
      return "force_step_off";
    case EventKind::kImpulse:
      return "impulse";
    case EventKind::kHeldOn:
      return "held_force_on";
    case EventKind::kHeldOff:
      return "held_force_off";
    case EventKind::kPerturbation:
      return "perturbation";
    case EventKind::kRelease:
      return "perturbation_release";
    case EventKind::kBranch:
      return "branch";
  }
  return "?";
}

const std::vector<std::string>& EventMetricNames() {
  static const std::vector<std::string> names = {
      "peak_deviation_m", "time_to_peak_s", "settling_time_s", "iae_m_s",
      "itae_m_s2",        "peak_torque_Nm", "torque_rms_Nm"};
  return names;
}

double ResponseEvent::Value(const std::string& name) const {
  if (name == "peak_deviation_m") return peak_deviation_m;
  if (name == "time_to_peak_s") return time_to_peak_s;
  if (name == "settling_time_s") return settling_time_s;
  if (name == "iae_m_s") return iae_m_s;
  if (name == "itae_m_s2") return itae_m_s2;
  if (name == "peak_torque_Nm") return peak_torque_Nm;
  if (name == "torque_rms_Nm") return torque_rms_Nm;
  return NAN;
}

void EventTracker::Configure(const EventSettings& settings, double dt) {
  settings_ = settings;
  dt_ = dt;
  const size_t window =
      std::max<size_t>(1, static_cast<size_t>(std::llround(settings.window_s / dt)));
  dev_.assign(window, 0.0);
  tau_abs_.assign(window, 0.0);
  tau_sq_.assign(window, 0.0);
  history_.assign(std::max<size_t>(1, static_cast<size_t>(std::llround(settings.baseline_s / dt))),
                  Eigen::Vector3d::Zero());
  events_.clear();
  events_.reserve(kMaxEvents);
  Reset();
}

void EventTracker::Reset() {
  events_.clear();
  count_ = 0;
  open_ = false;
  history_count_ = history_head_ = 0;
  prev_f_.setZero();
  prev2_f_.setZero();
  prev_held_.setZero();
  prev_link_ = -1.0;
  ticks_ = 0;
  marked_ = false;
  dropped_ = 0;
}

void EventTracker::Mark(EventKind kind) {
  marked_ = true;
  mark_ = kind;
}

void EventTracker::Start(EventKind kind, const Sample& s) {
  if (open_) {
    Evaluate(events_.back());
    events_.back().open = false;
    open_ = false;
  }
  if (events_.size() >= kMaxEvents) {
    ++dropped_;
    return;
  }
  ResponseEvent ev;
  ev.kind = kind;
  ev.t_s = s.t;
  ev.force_change_N = s.f_ext_N - prev_f_;
  // The baseline: the mean error over the ticks kept before this one (none: the error now).
  if (history_count_ == 0) {
    ev.baseline_m = s.e_p;
  } else {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < history_count_; ++i) sum += history_[i];
    ev.baseline_m = sum / static_cast<double>(history_count_);
  }
  ev.open = true;
  events_.push_back(ev);
  count_ = 0;
  open_ = true;
}

void EventTracker::Add(const Sample& s, const Eigen::Vector3d& held_force_N) {
  const Eigen::Vector3d& f = s.f_ext_N;
  {  // before the first tick the force was none (an injection at t = 0 is an event)
    const bool force_changed = (f - prev_f_).norm() > kForceTolerance_N;
    // A one-tick spike: this tick's force is back to the one before the spike. The event the
    // spike started becomes an impulse, and its return is not an event of its own.
    const bool spike_over = force_changed && ticks_ > 1 && open_ && count_ == 1 &&
                            (f - prev2_f_).norm() <= kForceTolerance_N &&
                            (events_.back().kind == EventKind::kForceStepOn ||
                             events_.back().kind == EventKind::kForceStepOff);
    const bool held_changed = (held_force_N - prev_held_).norm() > kForceTolerance_N;
    const bool grabbed = s.link_body >= 0 && prev_link_ < 0;
    const bool released = s.link_body < 0 && prev_link_ >= 0;
    if (spike_over) {
      events_.back().kind = EventKind::kImpulse;
    } else if (marked_) {
      Start(mark_, s);
    } else if (grabbed || released) {
      Start(grabbed ? EventKind::kPerturbation : EventKind::kRelease, s);
    } else if (held_changed) {
      Start(held_force_N.norm() > prev_held_.norm() ? EventKind::kHeldOn : EventKind::kHeldOff, s);
    } else if (force_changed) {
      Start(f.norm() > prev_f_.norm() ? EventKind::kForceStepOn : EventKind::kForceStepOff, s);
    }
  }
  marked_ = false;
  if (open_) {
    ResponseEvent& ev = events_.back();
    dev_[count_] = (s.e_p - ev.baseline_m).norm();
    const int n = static_cast<int>(s.tau.size());
    double mx = 0.0, sq = 0.0;
    for (int j = 0; j < n; ++j) {
      mx = std::max(mx, std::abs(s.tau[j]));
      sq += s.tau[j] * s.tau[j];
    }
    tau_abs_[count_] = mx;
    tau_sq_[count_] = n > 0 ? sq / n : 0.0;
    ++count_;
    if (count_ == dev_.size()) {  // the window is over
      Evaluate(ev);
      ev.open = false;
      open_ = false;
    } else if (count_ % kLiveTicks == 0) {
      Evaluate(ev);
    }
  }
  history_[history_head_] = s.e_p;
  history_head_ = (history_head_ + 1) % history_.size();
  history_count_ = std::min(history_count_ + 1, history_.size());
  prev2_f_ = prev_f_;
  prev_f_ = f;
  prev_held_ = held_force_N;
  prev_link_ = s.link_body;
  ++ticks_;
}

void EventTracker::Save(Checkpoint* c) const {
  c->events = events_.size();
  if (!events_.empty()) c->last = events_.back();
  c->samples = open_ ? count_ : 0;
  c->open = open_;
  c->history = history_;
  c->history_count = history_count_;
  c->history_head = history_head_;
  c->prev_f = prev_f_;
  c->prev2_f = prev2_f_;
  c->prev_held = prev_held_;
  c->prev_link = prev_link_;
  c->ticks = ticks_;
  c->marked = marked_;
  c->mark = mark_;
  c->dropped = dropped_;
}

void EventTracker::CopySamples(size_t from, size_t count, double* out) const {
  for (size_t i = from; i < from + count && i < dev_.size(); ++i) {
    *out++ = dev_[i];
    *out++ = tau_abs_[i];
    *out++ = tau_sq_[i];
  }
}

bool EventTracker::Fits(const Checkpoint& c, const std::vector<ResponseEvent>* events,
                        bool samples) const {
  const size_t have = events ? events->size() : events_.size();
  return c.history.size() == history_.size() && c.history_head < history_.size() &&
         c.history_count <= history_.size() && c.samples <= dev_.size() && c.events <= kMaxEvents &&
         (events ? have == c.events : have >= c.events) && !(c.open && c.events == 0) &&
         !(c.samples > 0 && !samples);
}

bool EventTracker::Restore(const Checkpoint& c, const std::vector<ResponseEvent>* events,
                           const double* samples) {
  if (!Fits(c, events, samples != nullptr)) return false;
  if (events) {
    events_.assign(events->begin(), events->end());
  } else {
    events_.resize(c.events);
  }
  if (!events_.empty()) events_.back() = c.last;
  count_ = c.samples;
  for (size_t i = 0; i < count_; ++i) {
    dev_[i] = samples[3 * i];
    tau_abs_[i] = samples[3 * i + 1];
    tau_sq_[i] = samples[3 * i + 2];
  }
  open_ = c.open;
  history_ = c.history;
  history_count_ = c.history_count;
  history_head_ = c.history_head;
  prev_f_ = c.prev_f;
  prev2_f_ = c.prev2_f;
  prev_held_ = c.prev_held;
  prev_link_ = c.prev_link;
  ticks_ = c.ticks;
  marked_ = c.marked;
  mark_ = c.mark;
  dropped_ = c.dropped;
  return true;
}

void EventTracker::Refresh() {
  if (open_) Evaluate(events_.back());
}

void EventTracker::Evaluate(ResponseEvent& ev) const {
  const size_t n = count_;
  ev.observed_s = static_cast<double>(n) * dt_;
  if (n == 0) return;
  size_t k_peak = 0;
  for (size_t i = 1; i < n; ++i) {
    if (dev_[i] > dev_[k_peak]) k_peak = i;
  }
  ev.peak_deviation_m = dev_[k_peak];
  ev.time_to_peak_s = static_cast<double>(k_peak) * dt_;
  ev.band_m = std::max(settings_.band_fraction * ev.peak_deviation_m, settings_.band_floor_m);
  size_t settle = 0;  // the first sample from which dev stays in the band
  for (size_t i = n; i-- > 0;) {
    if (dev_[i] > ev.band_m) {
      settle = i + 1;
      break;
    }
  }
  ev.settled = settle < n;
  ev.settling_time_s = ev.settled ? static_cast<double>(settle) * dt_ : NAN;
  // The recovery: up to the settling time, and at least through the peak.
  const size_t rec = ev.settled ? std::max(settle, k_peak + 1) : n;
  double iae = 0.0, itae = 0.0, peak = 0.0, sq = 0.0;
  for (size_t i = 0; i < rec; ++i) {
    iae += dev_[i] * dt_;
    itae += static_cast<double>(i) * dt_ * dev_[i] * dt_;
  }
  for (size_t i = 0; i < n; ++i) {
    peak = std::max(peak, tau_abs_[i]);
    sq += tau_sq_[i];
  }
  ev.recovery_s = static_cast<double>(rec) * dt_;
  ev.iae_m_s = iae;
  ev.itae_m_s2 = itae;
  ev.peak_torque_Nm = peak;
  ev.torque_rms_Nm = std::sqrt(sq / static_cast<double>(n));
}

std::string EventsJson(const std::vector<ResponseEvent>& events, const EventSettings& settings) {
  (void)settings;
  nlohmann::ordered_json arr = nlohmann::ordered_json::array();
  for (const ResponseEvent& ev : events) {
    nlohmann::ordered_json j;
    j["t_s"] = ev.t_s;
    j["kind"] = ToString(ev.kind);
    j["force_change_N"] = {ev.force_change_N.x(), ev.force_change_N.y(), ev.force_change_N.z()};
    j["baseline_error_m"] = {ev.baseline_m.x(), ev.baseline_m.y(), ev.baseline_m.z()};
    j["peak_deviation_m"] = ev.peak_deviation_m;
    j["time_to_peak_s"] = ev.time_to_peak_s;
    j["band_m"] = ev.band_m;
    j["settled"] = ev.settled;
    if (ev.settled) {
      j["settling_time_s"] = ev.settling_time_s;
    } else {
      j["settling_time_s"] = nullptr;
    }
    j["iae_m_s"] = ev.iae_m_s;
    j["itae_m_s2"] = ev.itae_m_s2;
    j["peak_torque_Nm"] = ev.peak_torque_Nm;
    j["torque_rms_Nm"] = ev.torque_rms_Nm;
    j["recovery_s"] = ev.recovery_s;
    j["observed_s"] = ev.observed_s;
    arr.push_back(j);
  }
  return arr.dump();
}

std::vector<std::string> CheckEventExpectations(const Scenario& scenario,
                                                const std::vector<ResponseEvent>& events) {
  std::vector<std::string> out;
  for (const auto& x : scenario.expect) {
    if (x.metric.rfind("events.", 0) != 0) continue;
    const std::string name = x.metric.substr(7);
    const char* bound = x.is_max ? "max" : "min";
    char buf[300];
    if (events.empty()) {
      std::snprintf(buf, sizeof buf, "%s: no disturbance event in the run (expect.%s_%s)",
                    x.metric.c_str(), x.metric.c_str(), bound);
      out.emplace_back(buf);
      continue;
    }
    for (const ResponseEvent& ev : events) {
      const double v = ev.Value(name);
      if (!std::isfinite(v)) {
        std::snprintf(buf, sizeof buf, "%s of the %s at t = %.4g s: not settled (expect.%s_%s)",
                      x.metric.c_str(), ToString(ev.kind), ev.t_s, x.metric.c_str(), bound);
        out.emplace_back(buf);
      } else if (x.is_max ? v > x.bound : v < x.bound) {
        std::snprintf(buf, sizeof buf, "%s = %.4g %s %.4g at the %s at t = %.4g s (expect.%s_%s)",
                      x.metric.c_str(), v, x.is_max ? ">" : "<", x.bound, ToString(ev.kind), ev.t_s,
                      x.metric.c_str(), bound);
        out.emplace_back(buf);
      }
    }
  }
  return out;
}

double WorstEventValue(const std::vector<ResponseEvent>& events, const std::string& name) {
  double worst = NAN;
  for (const ResponseEvent& ev : events) {
    double v = ev.Value(name);
    if (name == "settling_time_s" && !ev.settled) v = ev.observed_s;
    if (std::isfinite(v) && !(v <= worst)) worst = v;
  }
  return worst;
}

}  // namespace armlab::sim
