// The keys and mouse window (F1).
#include "ui/panel_help.h"

#include <imgui.h>

#include <algorithm>
#include <cstdio>

namespace armlab::ui {

void HelpWindow::Draw(float top) {
  rows_.clear();
  if (!shown_) return;
  // Sized by the font (any UI scale), inside the window, resizable; the right column wraps, so
  // that nothing is cut at any width.
  const ImGuiIO& io = ImGui::GetIO();
  const float fs = ImGui::GetFontSize();
  const ImVec2 max_size(io.DisplaySize.x - 2 * fs, io.DisplaySize.y - top - fs);
  ImGui::SetNextWindowSize(ImVec2(std::min(36.f * fs, max_size.x), std::min(30.f * fs, max_size.y)),
                           ImGuiCond_Appearing);
  ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x * 0.5f, top + 0.5f * max_size.y),
                          ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  ImGui::SetNextWindowSizeConstraints(
      ImVec2(std::min(16.f * fs, max_size.x), 6.f * fs),
      ImVec2(std::max(16.f * fs, max_size.x), std::max(6.f * fs, max_size.y)));
  if (ImGui::Begin("Help", &shown_, ImGuiWindowFlags_NoSavedSettings)) {
    on_panel_("help");
    static const char* rows[][2] = {
        {"Space", "pause / run"},
        {"Backspace", "reset to t = 0 (the run so far goes to the Runs tab)"},
        {"Right arrow",
         "one control tick (pauses; held: repeats); while the timeline shows a "
         "moment back in time: one snapshot (10 ms) later"},
        {"Left arrow", "one snapshot (10 ms) back on the timeline (pauses)"},
        {"timeline (under the plots)",
         "drag: pause and show that moment (3D view, a cursor in every scope); it reaches back "
         "to the run's last reset (a looping trajectory resets each pass); Space runs the live "
         "run on; Branch runs on from the moment shown with the gains as they are now, the "
         "abandoned continuation kept in the Runs tab and pinned as the ghost"},
        {"+ / -", "real-time factor 0.1x .. 1x, 2x, 5x, 10x, 20x, then as fast as possible"},
        {"Tab", "hide / show the panels (the 3D view fills the window)"},
        {"F12", "screenshot: a PNG in the working directory; the 3D view says its path"},
        {"F1, ?", "this window"},
        {"Ctrl+Q", "quit (settings saved to gui.json)"},
        {"left drag", "orbit the 3D view"},
        {"right / middle drag, Shift+left", "pan"},
        {"wheel", "zoom"},
        {"Ctrl + right-drag on a link", "pull it with a spring (stiffness: Disturbances tab)"},
        {"Ctrl+click a slider", "type a value"},
        {"plots", "right-click: autoscale / fixed range; legend entries: show / hide"},
        {"Lessons menu",
         "six guided A/B experiments: A runs, is pinned, B runs under its dashed ghost"},
        {"Runs tab",
         "every run that ended; pin one to compare (dashed ghost traces, ratios, each event's "
         "figures better / worse)"}};
    if (ImGui::BeginTable(
            "keys", 2,
            ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingStretchProp | ImGuiTableFlags_ScrollY,
            ImVec2(0, -ImGui::GetTextLineHeightWithSpacing() * 1.3f))) {
      ImGui::TableSetupColumn("key", ImGuiTableColumnFlags_WidthStretch, 0.38f);
      ImGui::TableSetupColumn("what", ImGuiTableColumnFlags_WidthStretch, 0.62f);
      int i = 0;
      for (auto& r : rows) {
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextWrapped("%s", r[0]);
        ImGui::TableNextColumn();
        ImGui::TextWrapped("%s", r[1]);
        rows_.push_back(std::string(r[0]) + ": " + r[1]);
        char key[24];
        std::snprintf(key, sizeof key, "help:%02d", i++);
        on_item_(key);
      }
      ImGui::EndTable();
    }
    ImGui::TextDisabled("Settings: %s", config_dir_.c_str());
  }
  ImGui::End();
}

}  // namespace armlab::ui
