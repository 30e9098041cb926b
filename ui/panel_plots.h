// The Plots window's contents: the scopes over the record's scope channels (SceneInfo::channels),
// the live history they draw (one channel each), the plot window (its width, freeze, the NDO and
// RBF scopes' joint, the columns) and the tool row; gui.json's plot fields. It owns the live
// history: the Runs tab (RunsPanel) keeps runs out of it and the timeline (TimelinePanel) cuts it
// back at a branch, both through a reference to this object. LabUi places the window.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "ui/exchange/snapshot.h"
#include "ui/scope.h"

namespace armlab::ui {

struct GuiSettings;
class RunHistory;

class Plots {
 public:
  // on_item: called with a name after drawing a widget worth locating (the lab's widget map).
  explicit Plots(std::function<void(const char*)> on_item);
  ~Plots();

  // The live history (replaced when the record's channel count changes: hold the Plots, not it).
  SignalHistory& history() { return *history_; }
  const SignalHistory& history() const { return *history_; }
  size_t live_samples() const { return history_->end() - history_->begin(); }
  std::vector<std::string> ChannelNames() const;  // the history's channels (log.csv columns)
  // A scene with these channels needs a new history (the run so far must be kept first).
  bool NeedsNewHistory(const std::vector<ChannelInfo>& channels) const;
  // The scene's channels: a new history when NeedsNewHistory, the scopes rebuilt (ranges and
  // visibility kept) when the channels' names changed; dof bounds the NDO/RBF joint.
  void OnChannels(const std::vector<ChannelInfo>& channels, int dof);

  // The plot window a lesson zooms to and puts back when it closes.
  struct Window {
    double window_s = 10.0, t_end = 0.0;
    bool freeze = false;
  };
  Window window() const { return {window_s_, view_.t_end, freeze_}; }
  void SetWindow(const Window& w);

  void BeginFrame();  // before Draw: this frame's plot backgrounds and scope layouts start empty
  // Points every scope series at its channel in the pinned run (the ghosts).
  void UpdateGhosts(const RunHistory& runs);
  // Draws the tool row, the scopes (the pinned run of `runs` as their ghosts) and, through
  // draw_timeline, the timeline's row under them (above them when the scopes scroll).
  void Draw(const Snapshot& snap, int dof, const RunHistory& runs,
            const std::function<void()>& draw_timeline);
  // Rectangles (window pixels x0 y0 x1 y1) of this frame's plot areas (LabUi::plot_backgrounds).
  const std::vector<ImVec4>& backgrounds() const { return plot_bgs_; }
  const std::vector<ScopeLayout>& layouts() const { return scope_layouts_; }
  const std::vector<ScopeConfig>& scopes() const { return scopes_; }  // layouts' order

  // gui.json: plot_window_s, plot_columns, scope_joint, scopes (ranges, visible series).
  void Load(const GuiSettings& g);
  void Save(nlohmann::json* j) const;

 private:
  void DrawTools(int dof);
  void ScopeGrid(ImVec2 avail, int* cols, float* w, float* h) const;
  void MarkLastEvent(const EventView& e);

  std::function<void(const char*)> on_item_;
  std::vector<ChannelInfo> channels_;       // the record's scope channels (SceneInfo)
  std::unique_ptr<SignalHistory> history_;  // one channel each
  std::vector<ScopeConfig> scopes_;
  ScopeView view_;
  double window_s_ = 10.0;
  bool freeze_ = false;
  int scope_joint_ = 1;  // 0-based joint for the NDO and RBF scopes
  int plot_columns_ = 3;
  std::vector<ImVec4> plot_bgs_;
  std::vector<ScopeLayout> scope_layouts_;  // as the scopes were drawn this frame
};

}  // namespace armlab::ui
