// Keyboard shortcuts and mouse input of the 3D view (orbit camera).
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
}

// The ray through the display pixel (x, y), in the arm's base frame.
bool LabUi::RayAt(float x, float y, Eigen::Vector3d* origin, Eigen::Vector3d* dir) const {
  const float w = view_x1_ - view_x0_, h = view_y1_ - view_y0_;
  if (w < 1.f || h < 1.f) return false;
  const float nx = 2.f * (x - view_x0_) / w - 1.f;
  const float ny = 1.f - 2.f * (y - view_y0_) / h;
  Eigen::Vector3f o, d;
  CursorRay(camera_, w / h, nx, ny, &o, &d);
  *origin = (W_.transpose() * o).cast<double>();
  *dir = (W_.transpose() * d).cast<double>().normalized();
  return origin->allFinite() && dir->allFinite();
}

// The ray under the mouse, in the arm's base frame.
bool LabUi::CursorRayBase(Eigen::Vector3d* origin, Eigen::Vector3d* dir) const {
  const ImGuiIO& io = ImGui::GetIO();
  return RayAt(io.MousePos.x, io.MousePos.y, origin, dir);
}

// The link under the cursor in the poses drawn on screen (poses_, the last frame's), or, when
// the cursor is just beside a thin or moving link, the nearest one within kPickTolerancePx:
// rings of rays around the cursor, the first ring with a hit, its nearest hit.
PickHit LabUi::PickAtCursor(float* offset_px) const {
  PickHit best;
  *offset_px = 0.f;
  if (!model_ || poses_.size() != model_->bodies.size()) return best;
  const MeshStandIns stand_ins = MakeMeshStandIns(*model_);
  const ImVec2 c = ImGui::GetIO().MousePos;
  const float tol = kPickTolerancePx * std::max(1.f, ui_scale_);
  constexpr int kRings = 4, kRays = 12;
  for (int ring = 0; ring <= kRings && best.body < 0; ++ring) {
    const float r = tol * static_cast<float>(ring) / kRings;
    for (int k = 0; k < (ring == 0 ? 1 : kRays); ++k) {
      const float a = 6.2831853f * static_cast<float>(k) / kRays;
      Eigen::Vector3d o, d;
      if (!RayAt(c.x + r * std::cos(a), c.y + r * std::sin(a), &o, &d)) return best;
      const PickHit hit = PickBody(*model_, stand_ins, poses_, o, d);
      if (hit.body >= 0 && (best.body < 0 || hit.distance < best.distance)) {
        best = hit;
        *offset_px = r;
      }
    }
  }
  return best;
}

void LabUi::HandleMouse() {
  ImGuiIO& io = ImGui::GetIO();
  static bool dragging[3] = {false, false, false};
  const bool in_view = io.MousePos.x >= view_x0_ && io.MousePos.y >= view_y0_ &&
                       io.MousePos.x <= view_x1_ && io.MousePos.y <= view_y1_;
  // Ctrl + right-drag on a link: a spring from the grabbed point to the cursor ray (the loop
  // applies it every tick), released with the button. It never pans the camera, also when it
  // finds no link (the overlay then says so).
  const bool ctrl_right = ImGui::IsMouseClicked(1) && io.KeyCtrl && !io.WantCaptureMouse && in_view;
  if (ctrl_right) {
    const PickHit hit = PickAtCursor(&grab_pick_px_);
    grab_missed_ = hit.body < 0;
    if (hit.body >= 0) {
      grab_.active = true;
      grab_.body = hit.body;
      grab_.point = poses_[static_cast<size_t>(hit.body)].inverse() * hit.point;
    }
  }
  if (!io.MouseDown[1]) grab_missed_ = false;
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
    if (ImGui::IsMouseClicked(b) && !io.WantCaptureMouse && in_view && !grab_.active &&
        !(b == 1 && ctrl_right))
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
