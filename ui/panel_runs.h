// The Runs tab and the run bookkeeping behind it: the run history (every run that ended, the
// pinned reference), the live run's description (what it runs with, updated every frame), and
// the moves between runs: a new run (reset, loop, load, lesson arm) keeps the live history's
// samples as a run and clears it; the loop's final metrics of a run that ended go into its kept
// entry. The live history is the Plots' (a reference, never a copy).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "ui/exchange/snapshot.h"
#include "ui/run_history.h"

namespace armlab::ui {

class Plots;

// The snapshot's disturbance events from t_from on, as the run history keeps them.
std::vector<RunEvent> EventsOf(const Snapshot& snap, double t_from = -1e300);

class RunsPanel {
 public:
  // on_item: called with a name after drawing a widget worth locating (the lab's widget map);
  // on_cleared: the live history was cleared (the 3D view's tip trace starts again).
  RunsPanel(Plots& plots, std::function<void(const char*)> on_item,
            std::function<void()> on_cleared);

  RunHistory& history() { return runs_; }
  const RunHistory& history() const { return runs_; }
  uint64_t live_run() const { return live_run_; }  // the run the live history holds
  const RunDescription& live() const { return current_run_; }
  size_t live_begin() const { return run_begin_; }  // its first sample in the live history
  // The live run was branched from t (the timeline's Branch): its label says so.
  void BranchedAt(double t) { live_branch_t_ = t; }

  // The run in the live history so far goes into the run history (reset, loop, load, lesson);
  // the scopes then show run `id` (Snapshot::run_id) from its start.
  void StartRun(uint64_t id, int lesson, int lesson_arm, const SceneInfo& scene);
  void EndRun();
  // What the live run is run with (controller: Snapshot::controller's index, params: its gains).
  void DescribeRun(const Snapshot& snap, const SceneInfo& scene, int controller,
                   const std::vector<ParamView>& params);
  void ApplyEndedRun(const Snapshot& snap);

  void BeginFrame();  // the rows are held again this frame only if the pointer is over them
  void Draw();        // the tab's contents
  // The tab as drawn: its rows' run ids (top to bottom), whether they are held under the
  // pointer, and the reference table (metric, now, ref, now/ref).
  const std::vector<int>& shown() const { return runs_shown_; }
  bool held() const { return runs_held_; }
  const std::vector<std::array<std::string, 4>>& table() const { return runs_table_; }

 private:
  std::string RunLabel(
      const SceneInfo& scene) const;     // "lesson ndo A: observer on", or the controller
  void DrawRunEvents(const KeptRun& r);  // a kept run's events against the pinned run's
  void EventRows(const std::vector<RunEvent>& now, const KeptRun& ref);  // into the A/B table

  Plots& plots_;
  std::function<void(const char*)> on_item_;
  std::function<void()> on_cleared_;
  // Run history (reset and loop start a new run; the pinned one is drawn as ghosts).
  RunHistory runs_{10};
  size_t run_begin_ = 0;        // first sample of the current run in the live history
  RunDescription current_run_;  // what the current run is run with (updated every frame)
  uint64_t live_run_ = 0;       // the run the live history holds (Snapshot::run_id)
  int live_lesson_ = -1;        // the lesson that run belongs to (-1: none), and its arm
  int live_lesson_arm_ = 0;
  // The time the live run last branched from (NaN: it did not).
  double live_branch_t_ = std::numeric_limits<double>::quiet_NaN();
  std::string export_dir_ = "armlab-run";
  std::string runs_message_;
  uint64_t ended_applied_ = 0;   // the newest Snapshot::ended run whose metrics are kept
  std::vector<int> runs_shown_;  // the tab's rows (held while the pointer is over them)
  bool runs_held_ = false;
  std::map<int, float> runs_row_h_;                     // each row's height as last drawn
  std::vector<std::array<std::string, 4>> runs_table_;  // the A/B table as drawn
};

}  // namespace armlab::ui
