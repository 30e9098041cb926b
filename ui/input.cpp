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
    if (k == keys_.space) {
      Post(paused ? CommandType::kRun : CommandType::kPause);
      paused = !paused;
    }
    if (k == keys_.right) Post(CommandType::kStep);
  }
  if (pressed(keys_.backspace)) Post(CommandType::kReset);
  if (pressed(keys_.f12)) {
    requests_.screenshot = true;
    requests_.screenshot_path = "armlab-" + Timestamp() + ".png";
  }
  if (pressed(keys_.f1)) show_help_ = !show_help_;
  int rtf_dir = 0;
  if (pressed(keys_.kp_add)) rtf_dir = 1;
  if (pressed(keys_.kp_sub)) rtf_dir = -1;
  for (ImWchar ch : io.InputQueueCharacters) {
    if (ch == '+' || ch == '=') rtf_dir = 1;
    if (ch == '-' || ch == '_') rtf_dir = -1;
    if (ch == '?' || ch == 'h') show_help_ = !show_help_;
  }
  if (rtf_dir != 0) {
    static const double kSteps[] = {0.1, 0.2, 0.25, 0.5, 1.0};
    int k = 0;
    while (k < 4 && kSteps[k] < settings_.rtf - 1e-9) ++k;
    if (settings_.as_fast_as_possible && rtf_dir < 0) {
      settings_.as_fast_as_possible = false;
    } else if (rtf_dir > 0 && k == 4 && settings_.rtf >= 1.0 - 1e-9) {
      settings_.as_fast_as_possible = true;
    } else {
      k = std::clamp(k + rtf_dir, 0, 4);
      settings_.rtf = kSteps[k];
    }
    Changed();
  }
}

void LabUi::HandleMouse() {
  ImGuiIO& io = ImGui::GetIO();
  static bool dragging[3] = {false, false, false};
  int rx, ry, rw, rh;
  ViewRegion(static_cast<int>(io.DisplaySize.x), static_cast<int>(io.DisplaySize.y), &rx, &ry, &rw,
             &rh);
  const bool in_view = io.MousePos.x >= left_w_ && io.MousePos.y >= menu_h_ &&
                       io.MousePos.y <= io.DisplaySize.y - plots_h_;
  for (int b = 0; b < 3; ++b) {
    if (ImGui::IsMouseClicked(b) && !io.WantCaptureMouse && in_view) dragging[b] = true;
    if (!io.MouseDown[b]) dragging[b] = false;
  }
  const ImVec2 d = io.MouseDelta;
  if (dragging[0] && !io.KeyShift) camera_.Orbit(d.x, d.y);
  if (dragging[1] || dragging[2] || (dragging[0] && io.KeyShift)) {
    camera_.Pan(d.x, d.y, static_cast<float>(rh));
  }
  if (!io.WantCaptureMouse && in_view && io.MouseWheel != 0.f) camera_.Zoom(io.MouseWheel);
}

}  // namespace armlab::ui
