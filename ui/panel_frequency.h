// The Controller tab's Frequency section, the Bode overlay window over the 3D view and the
// Lessons menu's bandwidth lesson: a measured frequency response of the closed loop with the
// live controller and gains, run by the app's worker (app/loops/freq_worker.h) on a copy of the
// scenario. It owns what they keep between frames: the worker's view, what to measure, whether
// the Bode window is open. It starts no thread: without a channel the section says so and the
// Lessons menu has no bandwidth lesson.
#pragma once

#include <imgui.h>

#include <functional>
#include <string>
#include <vector>

#include "ui/exchange/freq_view.h"
#include "ui/exchange/snapshot.h"

namespace armlab::ui {

class FrequencyPanel {
 public:
  // scenario_dir: the scenarios folder (the lesson's scenario is named below its parent).
  // on_item: after a widget worth locating (the lab's widget map).
  FrequencyPanel(std::string scenario_dir, std::function<void(const char*)> on_item)
      : scenario_dir_(std::move(scenario_dir)), on_item_(std::move(on_item)) {}
  void SetChannel(FreqChannel* channel) { channel_ = channel; }
  // Called at the start of every frame: copies the worker's view (the section, the window and
  // the menu draw that one).
  void Update() {
    if (channel_) channel_->CopyView(&view_);
  }
  const FreqView& view() const { return view_; }
  bool plot_shown() const { return plot_shown_; }  // the Bode window was drawn this frame
  // The Bode window's rectangle (display pixels x0 y0 x1 y1) when plot_shown().
  const ImVec4& window_rect() const { return window_rect_; }
  // The section, for the live controller (controller_index into scene.controller_names), the
  // gains it runs now and a model of `dof` joints.
  void DrawSection(const SceneInfo& scene, int controller_index,
                   const std::vector<ParamView>& params, int dof);
  // The Bode window over the 3D view's top right (view: display pixels x0 y0 x1 y1), while
  // there is something to show, the user has not closed it and the panels are not hidden.
  void DrawWindow(const ImVec4& view, bool panels_hidden);
  // The Lessons menu's item (none without a worker or a lesson); true when it started the
  // lesson this frame.
  bool DrawLessonItem();
  bool has_lesson() const { return channel_ && !view_.lesson_title.empty(); }  // in the menu

 private:
  void DrawBode(float width, float height);
  void StartLesson();

  std::string scenario_dir_;
  std::function<void(const char*)> on_item_;
  FreqChannel* channel_ = nullptr;
  FreqView view_;
  int joint_ = 2;  // 1-based
  int input_ = 0;  // 0: joint torque; 1, 2, 3: tip force along x, y, z
  double lo_Hz_ = 0.5, hi_Hz_ = 100.0;
  bool hold_ = true;
  bool show_plot_ = false;   // the user's (the section's checkbox, the window's close)
  bool plot_shown_ = false;  // drawn this frame
  ImVec4 window_rect_;
};

}  // namespace armlab::ui
