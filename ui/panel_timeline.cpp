// The timeline under the scopes (issue 20 item 1): the loop's state ring (Snapshot::timeline,
// one snapshot every 10 ms since the run's last reset) as a slider across the plots' width.
// Dragging it pauses and shows that moment (the 3D view, a cursor in every scope); Branch
// resumes from it with whatever was changed since, and the abandoned continuation stays as a
// kept run, pinned, so that the scopes draw it as the ghost.
#include <cmath>
#include <cstdio>

#include "ui/lab_ui.h"
#include "ui/panels.h"

namespace armlab::ui {

namespace {

std::string Fixed(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace

std::vector<RunEvent> LabUi::EventsOf(const Snapshot& snap, double t_from) {
  std::vector<RunEvent> out;
  for (int i = 0; i < snap.n_events && i < kMaxEvents; ++i) {
    const EventView& e = snap.events[static_cast<size_t>(i)];
    if (!e.valid || e.t < t_from) continue;
    out.push_back({e.kind.data(),
                   e.t,
                   {{"peak_deviation_m", e.peak_m},
                    {"time_to_peak_s", e.time_to_peak_s},
                    {"settling_time_s", e.settling_s},
                    {"iae_m_s", e.iae_m_s},
                    {"itae_m_s2", e.itae_m_s2},
                    {"peak_torque_Nm", e.peak_torque_Nm},
                    {"torque_rms_Nm", e.torque_rms_Nm}}});
  }
  return out;
}

void LabUi::BeginSeek(const Snapshot& snap) {
  if (snap.timeline.back) return;  // already shown back in time: the live run was kept then
  abandoned_ = current_run_;
  abandoned_.events = EventsOf(snap);
  abandoned_valid_ = true;
}

void LabUi::DrawTimeline(const Snapshot& snap) {
  const Timeline& tl = snap.timeline;
  const ImGuiStyle& st = ImGui::GetStyle();
  const char* branch = "Branch";
  const float branch_w = ImGui::CalcTextSize(branch).x + 2 * st.FramePadding.x;
  ImGui::AlignTextToFramePadding();
  ImGui::TextUnformatted(tl.back ? "shown" : "timeline");
  if (ImGui::IsItemHovered()) {
    ImGui::SetTooltip(
        "The loop keeps a snapshot of the whole state every 10 ms since the run's last reset\n"
        "(a looping trajectory resets at the end of each pass, so the timeline covers the\n"
        "current pass). Drag: pause and show that moment. Left / Right: one snapshot.\n"
        "Branch: run on from the moment shown with the gains as they are now; the abandoned\n"
        "continuation is kept in the Runs tab and pinned as the ghost.");
  }
  ImGui::SameLine();
  const float slider_w = std::max(ImGui::GetFontSize() * 3,
                                  ImGui::GetContentRegionAvail().x - branch_w - st.ItemSpacing.x);
  ImGui::SetNextItemWidth(slider_w);
  const double lo = tl.t_oldest, hi = std::max(tl.t_newest, tl.t_oldest + 1e-3);
  if (!timeline_drag_) timeline_t_ = tl.back ? tl.t_shown : tl.t_newest;
  // The span in the slider's text when it fits (a narrow slider: the time alone).
  std::string fmt = "%.2f s  (" + Fixed(lo, 2) + " .. " + Fixed(tl.t_newest, 2) + " s" +
                    (tl.back ? "" : ", live") + ")";
  if (ImGui::CalcTextSize(fmt.c_str()).x + 2 * st.FramePadding.x > slider_w) fmt = "%.2f s";
  ImGui::BeginDisabled(tl.count == 0);
  if (SliderD("##timeline", &timeline_t_, lo, hi, fmt.c_str())) {
    BeginSeek(snap);
    Post(CommandType::kSeek, 0, timeline_t_);
  }
  timeline_drag_ = ImGui::IsItemActive();
  Remember("timeline");
  ImGui::EndDisabled();
  SameLineIfFits(branch_w);  // else below (a narrow panel at a large UI scale)
  ImGui::BeginDisabled(!tl.back);
  if (ImGui::Button(branch)) BranchHere(snap);
  Remember("branch");
  ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled)) {
    ImGui::SetTooltip(tl.back ? "run on from t = %.2f s with the gains as they are now"
                              : "drag the timeline back first (Left arrow: one snapshot back)",
                      tl.t_shown);
  }
}

void LabUi::BranchHere(const Snapshot& snap) {
  const Timeline& tl = snap.timeline;
  if (!tl.back) return;
  const double tb = tl.t_shown;  // the state before the tick of t_b: samples from t_b on go
  const size_t end = history_->end();
  const size_t cut = std::max(run_begin_, history_->LowerBound(tb - 0.5 * scene_info_.dt));
  if (cut < end) {
    RunDescription d = abandoned_valid_ ? abandoned_ : current_run_;
    if (!abandoned_valid_) d.events = EventsOf(snap);
    std::vector<RunEvent> after;  // the continuation's own events
    for (const RunEvent& e : d.events) {
      if (e.t >= tb - 1e-9) after.push_back(e);
    }
    d.events = std::move(after);
    d.label = d.label + ", abandoned after " + Fixed(tb, 2) + " s";
    d.status = "the continuation after t = " + Fixed(tb, 2) + " s, left by a branch";
    d.duration_s = history_->Time(end - 1);
    d.loop_run = 0;  // not a run of the loop's: its final metrics are those above
    std::vector<std::string> names;
    for (const auto& c : channels_) names.push_back(c.name);
    if (const KeptRun* kept = runs_.Keep(d, names, *history_, cut, end)) runs_.Pin(kept->id);
    history_->Truncate(cut);
  }
  view3d_->ClearTrace();  // the 3D view's tip trace starts again from the branch
  abandoned_valid_ = false;
  live_branch_t_ = tb;
  Post(CommandType::kBranch);
}

}  // namespace armlab::ui
