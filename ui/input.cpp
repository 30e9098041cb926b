// Keyboard shortcuts and mouse input of the 3D view (orbit camera).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "ui/lab_ui.h"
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
      BeginSeek(snap);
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
}

// The ray under the mouse, in the arm's base frame.
bool LabUi::CursorRayBase(Eigen::Vector3d* origin, Eigen::Vector3d* dir) const {
  const ImGuiIO& io = ImGui::GetIO();
  const float w = view_x1_ - view_x0_, h = view_y1_ - view_y0_;
  if (w < 1.f || h < 1.f) return false;
  const float nx = 2.f * (io.MousePos.x - view_x0_) / w - 1.f;
  const float ny = 1.f - 2.f * (io.MousePos.y - view_y0_) / h;
  Eigen::Vector3f o, d;
  CursorRay(camera_, w / h, nx, ny, &o, &d);
  *origin = (W_.transpose() * o).cast<double>();
  *dir = (W_.transpose() * d).cast<double>().normalized();
  return origin->allFinite() && dir->allFinite();
}

void LabUi::HandleMouse() {
  ImGuiIO& io = ImGui::GetIO();
  static bool dragging[3] = {false, false, false};
  const bool in_view = io.MousePos.x >= view_x0_ && io.MousePos.y >= view_y0_ &&
                       io.MousePos.x <= view_x1_ && io.MousePos.y <= view_y1_;
  // Ctrl + right-drag on a link: a spring from the grabbed point to the cursor ray (the loop
  // applies it every tick), released with the button.
  if (ImGui::IsMouseClicked(1) && io.KeyCtrl && !io.WantCaptureMouse && in_view && model_ &&
      poses_.size() == model_->bodies.size()) {
    Eigen::Vector3d o, d;
    if (CursorRayBase(&o, &d)) {
      const PickHit hit = PickBody(*model_, MakeMeshStandIns(*model_), poses_, o, d);
      if (hit.body >= 0) {
        grab_.active = true;
        grab_.body = hit.body;
        grab_.point = poses_[static_cast<size_t>(hit.body)].inverse() * hit.point;
      }
    }
  }
  if (grab_.active) {
    Command c;
    c.type = CommandType::kGrab;
    if (!io.MouseDown[1]) {
      grab_.active = false;
      c.index = -1;
    } else {
      CursorRayBase(&grab_.origin, &grab_.dir);
      c.index = grab_.body;
      for (int i = 0; i < 3; ++i) {
        c.vec[static_cast<size_t>(i)] = grab_.point[i];
        c.vec[static_cast<size_t>(3 + i)] = grab_.origin[i];
        c.vec[static_cast<size_t>(6 + i)] = grab_.dir[i];
      }
    }
    commands_.push_back(c);
  }
  for (int b = 0; b < 3; ++b) {
    if (ImGui::IsMouseClicked(b) && !io.WantCaptureMouse && in_view && !grab_.active)
      dragging[b] = true;
    if (!io.MouseDown[b]) dragging[b] = false;
  }
  const ImVec2 d = io.MouseDelta;
  if (dragging[0] && !io.KeyShift) camera_.Orbit(d.x, d.y);
  if (dragging[1] || dragging[2] || (dragging[0] && io.KeyShift)) {
    camera_.Pan(d.x, d.y, view_y1_ - view_y0_);
  }
  if (!io.WantCaptureMouse && in_view && io.MouseWheel != 0.f) camera_.Zoom(io.MouseWheel);
}

}  // namespace armlab::ui
