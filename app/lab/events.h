// Response metrics per disturbance event (issue 20 item 2), detected online from the tick
// record (record.h's Sample) by the metrics step of Session::Step (Score()).
//
// What an event is: a tick where the tip force the plant gets (Sample::f_ext_N) changes (a
// force step on or off, the held force on or off, an impulse: a one-tick spike), where the
// mouse perturbation (Sample::link_body) starts or is released, or a mark set from outside
// (MarkEvent: a branch point). The event's time t0 is that tick's time (the record's state at
// t0 is before the new force acts).
//
// What the deviation is measured against: the tip error vector minus its pre-event baseline,
//   dev(t) = || e_p(t) - mean(e_p over the baseline_s before t0) ||   (m),
// not the error norm itself. On a moving reference the tracking error before the event is not
// zero (the paper's spiral: ~1e-5 m) and it points somewhere; subtracting the baseline vector
// leaves what the event added, so that an event that pushes the tip back towards the path is
// not read as an improvement, and a held pose's static offset is not read as deviation.
//
// The figures of one event (its window: from t0 until the next event, window_s, or the end):
//   peak_deviation_m   max dev over the window; time_to_peak_s: when (from t0)
//   band_m             max(band_fraction * peak, band_floor_m)
//   settling_time_s    from t0 to the first tick after which dev stays <= band until the window
//                      ends (0 when it never leaves the band); NaN (json null) when dev is
//                      outside the band at the window's last tick: not settled
//   iae_m_s, itae_m_s2 sum dev dt and sum (t - t0) dev dt over the recovery: the ticks from t0
//                      to the settling time, at least through the peak (the whole window when
//                      not settled); recovery_s its length
//   peak_torque_Nm     max_j |tau_j| over the window; torque_rms_Nm: sqrt(mean over the window's
//                      ticks and joints of tau_j^2)
// Sums are rectangle rules over the ticks (sample i at t0 + i dt), so a reader of log.csv
// recomputes them exactly.
//
// Step() allocates nothing: buffers are sized by Configure (window_s / dt ticks); events past
// kMaxEvents since the last Reset are counted (dropped()) and not kept.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "app/lab/record.h"
#include "app/lab/scenario.h"

namespace armlab::sim {

enum class EventKind : uint8_t {
  kForceStepOn,   // the tip force grew (scheduled or injected step)
  kForceStepOff,  // the tip force fell
  kImpulse,       // a one-tick spike of the tip force
  kHeldOn,        // the held force switched on
  kHeldOff,
  kPerturbation,  // the mouse perturbation started
  kRelease,       // ... and was released
  kBranch,        // MarkEvent: a branch point
};
const char* ToString(EventKind kind);  // "force_step_on", ...

struct ResponseEvent {
  EventKind kind = EventKind::kForceStepOn;
  double t_s = 0.0;                                          // t0
  Eigen::Vector3d force_change_N = Eigen::Vector3d::Zero();  // f_ext(t0) - f_ext(t0 - dt)
  Eigen::Vector3d baseline_m = Eigen::Vector3d::Zero();      // the baseline error vector
  double peak_deviation_m = 0.0, time_to_peak_s = 0.0;
  double band_m = 0.0;
  double settling_time_s = 0.0;  // NaN: not settled
  bool settled = true;
  double iae_m_s = 0.0, itae_m_s2 = 0.0;
  double peak_torque_Nm = 0.0, torque_rms_Nm = 0.0;
  double recovery_s = 0.0;  // the ticks IAE and ITAE sum over
  double observed_s = 0.0;  // the window's length so far
  bool open = false;        // still observed (its figures are provisional)
  // The figure under its name (EventMetricNames(); settling_time_s is NaN when not settled).
  double Value(const std::string& name) const;
};

class EventTracker {
 public:
  static constexpr size_t kMaxEvents = 1024;
  // Sizes the buffers (allocates); then Reset().
  void Configure(const EventSettings& settings, double dt);
  void Reset();  // no event, no history (no allocation)
  // One tick's record; `held_force_N` is the held part of f_ext (held on / off vs a step).
  void Add(const Sample& s, const Eigen::Vector3d& held_force_N);
  // The next Add() starts an event of this kind (a branch point).
  void Mark(EventKind kind);
  // Every event since Reset, in time order; the last one's figures are kept up to date while
  // it is observed (recomputed every kLiveTicks ticks and when it closes).
  const std::vector<ResponseEvent>& events() const { return events_; }
  // The open event's figures now (not the cached ones): for metrics.json at the run's end.
  void Refresh();
  size_t dropped() const { return dropped_; }
  const EventSettings& settings() const { return settings_; }

  // State checkpoints (app/lab/session_state.h): everything but the list of events and the
  // open event's samples, of which a checkpoint keeps the lengths (and the last event, which
  // is updated in place while open). Save and Restore allocate nothing once `history` is sized.
  struct Checkpoint {
    size_t events = 0;   // events().size()
    ResponseEvent last;  // events().back() when events > 0
    size_t samples = 0;  // of the open event
    bool open = false;
    std::vector<Eigen::Vector3d> history;
    size_t history_count = 0, history_head = 0;
    Eigen::Vector3d prev_f = Eigen::Vector3d::Zero(), prev2_f = Eigen::Vector3d::Zero();
    Eigen::Vector3d prev_held = Eigen::Vector3d::Zero();
    double prev_link = -1.0;
    long ticks = 0;
    bool marked = false;
    EventKind mark = EventKind::kBranch;
    size_t dropped = 0;
  };
  void Save(Checkpoint* c) const;
  // The open event's samples [from, from + count) as triples (deviation, max |tau|, mean
  // tau^2) into out (3 count doubles).
  void CopySamples(size_t from, size_t count, double* out) const;
  // Back to a checkpoint: `events` is the whole list (c.events entries) or nullptr to keep the
  // first c.events of this tracker's own (a checkpoint of its own past); `samples` the open
  // event's c.samples triples. False (nothing changed) when they do not fit this tracker.
  bool Restore(const Checkpoint& c, const std::vector<ResponseEvent>* events,
               const double* samples);
  bool Fits(const Checkpoint& c, const std::vector<ResponseEvent>* events, bool samples) const;

 private:
  static constexpr int kLiveTicks = 20;
  void Start(EventKind kind, const Sample& s);
  void Evaluate(ResponseEvent& ev) const;  // the figures from the buffers
  EventSettings settings_;
  double dt_ = 0.001;
  std::vector<ResponseEvent> events_;
  // The open event's samples: dev, max_j |tau_j|, mean_j tau_j^2 per tick.
  std::vector<double> dev_, tau_abs_, tau_sq_;
  size_t count_ = 0;  // samples of the open event
  bool open_ = false;
  // The last baseline ticks' tip errors (ring).
  std::vector<Eigen::Vector3d> history_;
  size_t history_count_ = 0, history_head_ = 0;
  Eigen::Vector3d prev_f_ = Eigen::Vector3d::Zero(), prev2_f_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev_held_ = Eigen::Vector3d::Zero();
  double prev_link_ = -1.0;
  long ticks_ = 0;
  bool marked_ = false;
  EventKind mark_ = EventKind::kBranch;
  size_t dropped_ = 0;
};

// metrics.json's `events` array (one object per event).
std::string EventsJson(const std::vector<ResponseEvent>& events, const EventSettings& settings);
// The scenario's expect entries on events.NAME: each event's NAME against the bound; a figure
// that is NaN (not settled) fails, and so does an expectation when there is no event.
std::vector<std::string> CheckEventExpectations(const Scenario& scenario,
                                                const std::vector<ResponseEvent>& events);
// The worst event's figure (max over events; settling_time_s of an unsettled event counts as
// its observed_s): what `armlab tune --objective events.NAME` minimises. NaN without events.
double WorstEventValue(const std::vector<ResponseEvent>& events, const std::string& name);

}  // namespace armlab::sim
