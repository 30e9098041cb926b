// The timeline under the scopes (issue 20 item 1): the loop's state ring (Snapshot::timeline,
// one snapshot every 10 ms since the run's last reset) as a slider across the plots' width.
// Dragging it pauses and shows that moment (the 3D view, a cursor in every scope); Branch
// resumes from it with whatever was changed since, and the abandoned continuation stays as a
// kept run, pinned, so that the scopes draw it as the ghost.
#include "ui/panel_timeline.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "ui/panel_plots.h"
#include "ui/panel_runs.h"
#include "ui/panels.h"

namespace armlab::ui {

namespace {

std::string Fixed(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace

TimelinePanel::TimelinePanel(Plots& plots, RunsPanel& runs, PostFn post,
                             std::function<void(const char*)> on_item,
                             std::function<void()> on_branch)
    : plots_(plots),
      runs_(runs),
      post_(std::move(post)),
      on_item_(std::move(on_item)),
      on_branch_(std::move(on_branch)) {}

void TimelinePanel::BeginSeek(const Snapshot& snap) {
  if (snap.timeline.back) return;  // already shown back in time: the live run was kept then
  abandoned_ = runs_.live();
  abandoned_.events = EventsOf(snap);
  abandoned_valid_ = true;
}

void TimelinePanel::Draw(const Snapshot& snap, double dt) {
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
    post_(CommandType::kSeek, 0, timeline_t_);
  }
  timeline_drag_ = ImGui::IsItemActive();
  on_item_("timeline");
  ImGui::EndDisabled();
  SameLineIfFits(branch_w);  // else below (a narrow panel at a large UI scale)
  ImGui::BeginDisabled(!tl.back);
  if (ImGui::Button(branch)) BranchHere(snap, dt);
  on_item_("branch");
  ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled)) {
    ImGui::SetTooltip(tl.back ? "run on from t = %.2f s with the gains as they are now"
                              : "drag the timeline back first (Left arrow: one snapshot back)",
                      tl.t_shown);
  }
}

void TimelinePanel::BranchHere(const Snapshot& snap, double dt) {
  const Timeline& tl = snap.timeline;
  if (!tl.back) return;
  const double tb = tl.t_shown;  // the state before the tick of t_b: samples from t_b on go
  SignalHistory& history = plots_.history();
  const size_t end = history.end();
  const size_t cut = std::max(runs_.live_begin(), history.LowerBound(tb - 0.5 * dt));
  if (cut < end) {
    RunDescription d = abandoned_valid_ ? abandoned_ : runs_.live();
    if (!abandoned_valid_) d.events = EventsOf(snap);
    std::vector<RunEvent> after;  // the continuation's own events
    for (const RunEvent& e : d.events) {
      if (e.t >= tb - 1e-9) after.push_back(e);
    }
    d.events = std::move(after);
    d.label = d.label + ", abandoned after " + Fixed(tb, 2) + " s";
    d.status = "the continuation after t = " + Fixed(tb, 2) + " s, left by a branch";
    d.duration_s = history.Time(end - 1);
    d.loop_run = 0;  // not a run of the loop's: its final metrics are those above
    RunHistory& runs = runs_.history();
    if (const KeptRun* kept = runs.Keep(d, plots_.ChannelNames(), history, cut, end))
      runs.Pin(kept->id);
    history.Truncate(cut);
  }
  on_branch_();  // the 3D view's tip trace starts again from the branch
  abandoned_valid_ = false;
  runs_.BranchedAt(tb);
  post_(CommandType::kBranch, 0, 0.0);
}

}  // namespace armlab::ui
