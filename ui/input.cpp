// Keyboard shortcuts, and where the 3D view is (its mouse input: view_panel.cpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "ui/lab_ui.h"
#include "ui/panel_timeline.h"
#include "ui/panels.h"

namespace armlab::ui {

namespace fs = std::filesystem;

void LabUi::HandleKeys(const Snapshot& snap) {
  ImGuiIO& io = ImGui::GetIO();
  std::vector<int> keys;
  keys.swap(key_queue_);
  if (io.WantTextInput) return;
  auto pressed = [&keys](int key) {
    return key >= 0 && std::find(keys.begin(), keys.end(), key) != keys.end();
  };
  bool paused = snap.paused;
  for (int k : keys) {  // in order: Space twice in one frame pauses and runs again
    if (k == keys_.space && snap.lesson < 0 && snap.lesson_parked) {
      CloseLesson();  // a finished lesson: Space brings the user's session back
      continue;
    }
    if (k == keys_.space) {
      Post(paused ? CommandType::kRun : CommandType::kPause);
      paused = !paused;
    }
    // Right: one snapshot while the timeline shows one back in time, else one tick; Left: one
    // snapshot back (pauses).
    if (k == keys_.right) Post(snap.timeline.back ? CommandType::kSeekStep : CommandType::kStep, 1);
    if (k == keys_.left) {
      timeline_->BeginSeek(snap);
      Post(CommandType::kSeekStep, -1);
    }
  }
  if (pressed(keys_.backspace)) Post(CommandType::kReset);
  if (pressed(keys_.f12)) {
    requests_.screenshot = true;
    requests_.screenshot_path = "armlab-" + Timestamp() + ".png";
  }
  if (pressed(keys_.f1)) help_->Toggle();
  if (pressed(keys_.tab)) panels_hidden_ = !panels_hidden_;
  int rtf_dir = 0;
  if (pressed(keys_.kp_add)) rtf_dir = 1;
  if (pressed(keys_.kp_sub)) rtf_dir = -1;
  for (ImWchar ch : io.InputQueueCharacters) {
    if (ch == '+' || ch == '=') rtf_dir = 1;
    if (ch == '-' || ch == '_') rtf_dir = -1;
    if (ch == '?' || ch == 'h') help_->Toggle();
  }
  if (rtf_dir != 0) {
    // 0.1x .. 1x, then 2x, 5x, 10x, 20x, then as fast as possible (and back down the same way).
    static const double kSteps[] = {0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0};
    constexpr int kLast = static_cast<int>(sizeof kSteps / sizeof kSteps[0]) - 1;
    int k = 0;
    while (k < kLast && kSteps[k] < settings_.rtf - 1e-9) ++k;
    if (settings_.as_fast_as_possible && rtf_dir < 0) {
      settings_.as_fast_as_possible = false;
    } else if (rtf_dir > 0 && k == kLast && settings_.rtf >= kSteps[kLast] - 1e-9) {
      settings_.as_fast_as_possible = true;
    } else {
      k = std::clamp(k + rtf_dir, 0, kLast);
      settings_.rtf = kSteps[k];
    }
    Changed();
  }
}

// The 3D view's rectangle (display pixels): right of the controls, between the menu bar and
// the plots; the whole window while the panels are hidden.
void LabUi::UpdateViewRect() {
  const ImGuiIO& io = ImGui::GetIO();
  view_x0_ = panels_hidden_ ? 0.f : left_w_;
  view_y0_ = panels_hidden_ ? 0.f : menu_h_;
  view_x1_ = io.DisplaySize.x;
  view_y1_ = panels_hidden_ ? io.DisplaySize.y : io.DisplaySize.y - plots_h_;
  view3d_->SetRect(view_rect(), ui_scale_);
}

}  // namespace armlab::ui
