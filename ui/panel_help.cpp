// The keys and mouse window (F1).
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

void LabUi::DrawHelp() {
  ImGui::SetNextWindowSize(ImVec2(420, 0), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowPos(
      ImVec2(ImGui::GetIO().DisplaySize.x * 0.5f, ImGui::GetIO().DisplaySize.y * 0.35f),
      ImGuiCond_FirstUseEver, ImVec2(0.5f, 0.5f));
  if (ImGui::Begin("Help", &show_help_)) {
    const char* rows[][2] = {{"Space", "pause / run"},
                             {"Backspace", "reset to t = 0"},
                             {"Right arrow", "one control tick (pauses)"},
                             {"+ / -", "real-time factor up / down (past 1x: as fast as possible)"},
                             {"F12", "screenshot (PNG in the working directory)"},
                             {"F1, ?", "this window"},
                             {"left drag", "orbit the 3D view"},
                             {"right / middle drag, Shift+left", "pan"},
                             {"wheel", "zoom"},
                             {"Ctrl+click a slider", "type a value"},
                             {"plots", "right-click: autoscale / fixed range; legend: toggle"}};
    if (ImGui::BeginTable("keys", 2, ImGuiTableFlags_RowBg)) {
      for (auto& r : rows) {
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(r[0]);
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(r[1]);
      }
      ImGui::EndTable();
    }
    ImGui::TextDisabled("Settings: %s", config_dir_.c_str());
  }
  ImGui::End();
}

}  // namespace armlab::ui
