// The timeline under the scopes: the loop's state ring (Snapshot::timeline) from its oldest to
// its newest snapshot as a slider, and Branch. Dragging it pauses and shows that moment; Branch
// resumes from it, and the live run's samples after that moment become a kept run, pinned (the
// abandoned continuation, drawn as the ghost): it cuts the Plots' live history back and keeps
// the continuation in the RunsPanel's history (references to both, no copies).
#pragma once

#include <functional>

#include "ui/exchange/snapshot.h"
#include "ui/run_history.h"

namespace armlab::ui {

class Plots;
class RunsPanel;

class TimelinePanel {
 public:
  // Sends a command (type, index, value) to the loop (the lab's command queue).
  using PostFn = std::function<void(CommandType, int, double)>;
  // on_item: after a widget worth locating (the widget map); on_branch: the live history was
  // cut back at a branch (the 3D view's tip trace starts again).
  TimelinePanel(Plots& plots, RunsPanel& runs, PostFn post,
                std::function<void(const char*)> on_item, std::function<void()> on_branch);
  // Draws the timeline's row (inside the Plots window); dt: the scene's tick.
  void Draw(const Snapshot& snap, double dt);
  // Before leaving the live state (the slider, the Left key): what the live run ran with.
  void BeginSeek(const Snapshot& snap);

 private:
  // The live run's samples after the moment shown become a kept run, pinned (its ghost), the
  // live history is cut back to that moment, and the loop restores it (kBranch).
  void BranchHere(const Snapshot& snap, double dt);

  Plots& plots_;
  RunsPanel& runs_;
  PostFn post_;
  std::function<void(const char*)> on_item_;
  std::function<void()> on_branch_;
  // The slider held, the time it asks for; the live run as it was when the timeline left it
  // (its gains and events: the abandoned continuation's description).
  bool timeline_drag_ = false;
  double timeline_t_ = 0.0;
  RunDescription abandoned_;
  bool abandoned_valid_ = false;
};

}  // namespace armlab::ui
