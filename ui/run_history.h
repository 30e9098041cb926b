// The lab's run history (issue 9 item 2): every run that ends (reset, loop, scenario load,
// controller switch, lesson) is kept with what it was run with, what changed against the run
// before, its metrics and its scope traces. One kept run can be pinned as the reference: the
// scopes draw it as ghosts and the metrics table shows both with the ratio. A kept run exports
// as the headless log format (log.csv with the record's column names, metrics.json).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "ui/scope.h"

namespace armlab::ui {

using Named = std::vector<std::pair<std::string, double>>;

// One disturbance event's response figures (app/lab/events.h, as metrics.json names them:
// peak_deviation_m, time_to_peak_s, settling_time_s (NaN: not settled), iae_m_s, itae_m_s2,
// peak_torque_Nm, torque_rms_Nm); lower is better for each.
struct RunEvent {
  std::string kind;  // "force_step_on", ...
  double t = 0.0;    // s
  Named figures;
};
// The event of `events` of the same kind nearest `e` in time (within 50 ms), or nullptr.
const RunEvent* MatchingEvent(const std::vector<RunEvent>& events, const RunEvent& e);
// "better" / "worse" / "same" of a figure against the reference's (lower is better; NaN, an
// event that did not settle, is the worst).
const char* Compare(double value, double reference);

// What a run was run with, and what came of it.
struct RunDescription {
  std::string label;  // e.g. "lesson ndo: A observer on"; empty: the controller's name
  std::string scenario, controller;
  Named gains;                   // every gain of the controller
  Named settings;                // every disturbance and model setting, by name
  Named metrics;                 // the run's metrics at its end (as metrics.json names them)
  std::vector<RunEvent> events;  // its disturbance events (the last ui::kMaxEvents)
  std::string status;            // "finished", "diverged at t = ...", "reset at t = 3.2 s"
  double duration_s = 0.0;
  uint64_t loop_run = 0;  // the loop's id of the run (Snapshot::run_id)
};

struct KeptRun {
  int id = 0;  // 1, 2, ... in the order the runs ended
  RunDescription d;
  std::vector<std::string> changes;      // against the run kept before: "ndo_on 1 -> 0"
  std::vector<std::string> channels;     // trace channel names (log.csv columns)
  std::unique_ptr<SignalHistory> trace;  // the run's samples (its time from its reset, 0)
};

// One line per value that differs: "name a -> b"; names only in `after` as "name = b".
std::vector<std::string> Changes(const RunDescription& before, const RunDescription& after);

class RunHistory {
 public:
  explicit RunHistory(size_t keep = 10) : keep_(keep) {}

  // Keeps samples [i0, i1) of `live` (channels named `channels`) as a new run; the oldest run
  // beyond `keep` goes (never the pinned one). Returns the kept run, or nullptr for an empty
  // range (nothing ran).
  const KeptRun* Keep(const RunDescription& d, const std::vector<std::string>& channels,
                      const SignalHistory& live, size_t i0, size_t i1);

  const std::deque<KeptRun>& runs() const { return runs_; }
  const KeptRun* Find(int id) const;
  // The kept run of the loop's run `loop_run` (its final metrics arrive after it is kept).
  KeptRun* FindLoopRun(uint64_t loop_run);
  void Pin(int id) { pinned_ = Find(id) ? id : 0; }
  void Unpin() { pinned_ = 0; }
  // Runs the window shows under the pointer: not dropped while held (like the pinned one), so
  // that the history may hold up to `keep` more runs meanwhile.
  void Hold(std::vector<int> ids) { held_ = std::move(ids); }
  const KeptRun* pinned() const { return Find(pinned_); }
  int pinned_id() const { return pinned_; }
  // Index of a channel in the pinned run's trace, -1 when it has none of that name.
  int GhostChannel(const std::string& name) const;
  // Writes DIR/log.csv (time and every trace channel at every kept tick, the headless log's
  // column names) and DIR/metrics.json (metrics, gains, settings).
  bool Export(int id, const std::string& dir, std::string* error) const;
  void Clear() {
    runs_.clear();
    pinned_ = 0;
  }

 private:
  size_t keep_;
  int next_id_ = 1, pinned_ = 0;
  std::vector<int> held_;
  std::deque<KeptRun> runs_;
};

}  // namespace armlab::ui
