// The run bar (run, pause, step, reset, pacing); the Scenario tab is panel_scenario.cpp.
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

void LabUi::DrawRunBar(const Snapshot& snap) {
  const float bw = ImGui::GetFontSize() * 4.6f;
  if (ImGui::Button(snap.paused ? "Run" : "Pause", ImVec2(bw, 0))) {
    Post(snap.paused ? CommandType::kRun : CommandType::kPause);
  }
  Remember(snap.paused ? "run" : "pause");
  SameLineIfFits(bw);
  if (ImGui::Button("Step", ImVec2(bw, 0))) Post(CommandType::kStep);
  Remember("step");
  SameLineIfFits(bw);
  if (ImGui::Button("Reset", ImVec2(bw, 0))) Post(CommandType::kReset);
  Remember("reset");
  const char* state = snap.loading ? "loading" : snap.paused ? "paused" : "running";
  SameLineIfFits(ImGui::CalcTextSize(state).x);
  ImGui::TextColored(snap.paused ? ImVec4(1, 0.8f, 0.3f, 1) : ImVec4(0.4f, 0.85f, 0.5f, 1), "%s",
                     state);
  Remember("run_state");
  const float frac = snap.duration > 0
                         ? static_cast<float>(std::fmod(snap.t, snap.duration) / snap.duration)
                         : 0.f;
  char buf[160];
  // The duration to three significant figures: a 20 ms lesson reads "/ 0.02 s", not "/ 0.0 s".
  std::snprintf(buf, sizeof buf, "t = %.3f / %.3g s  (tick %llu)", snap.t, snap.duration,
                static_cast<unsigned long long>(snap.tick));
  // A short window has no RTF line: "cannot keep up" goes into the time line, in red.
  const bool behind_compact = compact_ && CannotKeepUp(snap);
  if (behind_compact) {
    const size_t n = std::strlen(buf);
    std::snprintf(buf + n, sizeof buf - n, " - cannot keep up: %.2fx of %.3gx", snap.rtf_measured,
                  snap.rtf_desired);
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1, 0.45f, 0.35f, 1));
  }
  run_bar_text_ = buf;
  ImGui::ProgressBar(frac, ImVec2(-1, 0), buf);
  if (behind_compact) {
    ImGui::PopStyleColor();
    Remember("cannot_keep_up");
  }
  // The divergence watch (app/loops/sim_loop.h): the estimate ran away in this run.
  if (snap.watch[0]) {
    ImGui::PushTextWrapPos(0.f);
    ImGui::TextColored(ImVec4(1, 0.35f, 0.3f, 1), "%s", snap.watch.data());
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip(
          "The divergence watch: the model estimate |f_hat| of a joint passed 5x its effort "
          "limit (100 N m where it has none), or a network's weight norm passed 1e4. File > "
          "Pause on runaway pauses the run here.");
    ImGui::PopTextWrapPos();
    Remember("runaway_warning");
  }
  if (SliderD("real-time factor", &settings_.rtf, 0.1, 20.0, settings_.rtf < 2 ? "%.2fx" : "%.0fx",
              true))
    Changed();
  Remember("rtf");
  if (ImGui::Checkbox("as fast as possible", &settings_.as_fast_as_possible)) Changed();
  Remember("fast");
  SameLineIfFits(LabelledWidth("loop", ImGui::GetFrameHeight()) + ImGui::GetFontSize() * 2);
  if (ImGui::Checkbox("loop", &settings_.loop_trajectory)) Changed();
  Remember("loop");
  HelpMarker("At the end of the trajectory: reset and run again (metrics restart).");
  // A paced run the machine cannot step at the asked rate is said in red on a line that is
  // there anyway (the RTF line; in a short window the time line), so nothing below moves.
  const bool behind = CannotKeepUp(snap);
  if (compact_) {  // a short window: the pacing figures are in the menu bar
    ImGui::Spacing();
    return;
  }
  if (behind) {
    ImGui::TextColored(ImVec4(1, 0.45f, 0.35f, 1), "cannot keep up: %.3fx measured of %.3gx",
                       snap.rtf_measured, snap.rtf_desired);
    Remember("cannot_keep_up");
  } else if (snap.rtf_desired > 0) {
    ImGui::Text("RTF %.2fx desired, %.3fx measured", snap.rtf_desired, snap.rtf_measured);
  } else {
    ImGui::Text("RTF as fast as possible: %.2fx measured", snap.rtf_measured);
  }
  ImGui::Text("late ticks %lld  p99 lateness %.3f ms", static_cast<long long>(snap.late_ticks),
              snap.lateness_p99_ms);
  HelpMarker(
      "The loop thread steps at the scenario's control rate, paced to wall clock x RTF. "
      "A tick is late when it starts more than one period after its schedule; lateness is "
      "its start minus its schedule. Tick compute is the mean time of one Step().");
  ImGui::TextDisabled("tick compute %.3f ms", snap.tick_compute_ms);
  if (snap.diverged) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1, 0.4f, 0.35f, 1));
    ImGui::TextWrapped("DIVERGED: %s", snap.status.data());
    ImGui::PopStyleColor();
  }
  ImGui::Spacing();
}

bool LabUi::CannotKeepUp(const Snapshot& snap) {
  // The loop's figure is over its last 0.5 s of running; 1 % is the promise of issue 21.
  return snap.rtf_desired > 0 && !snap.paused && snap.rtf_measured > 0 &&
         snap.rtf_measured < 0.99 * snap.rtf_desired;
}

}  // namespace armlab::ui
