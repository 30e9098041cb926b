// The run history: every run that ended, what changed against the one before, pin one as the
// reference (ghost traces in the scopes, its metrics beside the live ones), export one.
#include "ui/panel_runs.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "ui/panel_plots.h"
#include "ui/panels.h"

namespace armlab::ui {

namespace fs = std::filesystem;

namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

double Metric(const Named& m, const std::string& name) {
  for (const auto& [k, v] : m) {
    if (k == name) return v;
  }
  return std::nan("");
}

// The metrics the history keeps of a run (as metrics.json names them).
Named MetricsNamed(const Metrics& m) {
  return {{"rms_x", m.rms[0]},
          {"rms_y", m.rms[1]},
          {"rms_z", m.rms[2]},
          {"max_abs_x", m.max[0]},
          {"max_abs_y", m.max[1]},
          {"max_abs_z", m.max[2]},
          {"peak_torque", m.peak_torque},
          {"chatter", m.chattering}};
}

}  // namespace

std::vector<RunEvent> EventsOf(const Snapshot& snap, double t_from) {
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

RunsPanel::RunsPanel(Plots& plots, std::function<void(const char*)> on_item,
                     std::function<void()> on_cleared)
    : plots_(plots), on_item_(std::move(on_item)), on_cleared_(std::move(on_cleared)) {}

// A run can end before the window drew one snapshot of it (the paper's gains diverge in 3 ms):
// it is kept with its label and trace, and says that its metrics were not seen.
void RunsPanel::StartRun(uint64_t id, int lesson, int lesson_arm, const SceneInfo& scene) {
  EndRun();
  live_run_ = id;
  live_lesson_ = lesson;
  live_lesson_arm_ = lesson_arm;
  live_branch_t_ = std::nan("");
  current_run_.label = RunLabel(scene);
  current_run_.metrics.clear();
  current_run_.status = "ended before the window drew it: no metrics seen";
  current_run_.duration_s = 0.0;
  current_run_.loop_run = id;
}

// The loop's final metrics of the runs that ended (Snapshot::ended) into their kept entries:
// exact, and there even for a run shorter than a frame (lesson (e)'s 20 ms arms).
// Oldest first; one not kept yet (its samples are on their way) is tried again next frame.
void RunsPanel::ApplyEndedRun(const Snapshot& snap) {
  for (auto e = snap.ended.rbegin(); e != snap.ended.rend(); ++e) {
    if (e->run_id == 0 || e->run_id <= ended_applied_) continue;
    KeptRun* r = runs_.FindLoopRun(e->run_id);
    if (!r) continue;
    ended_applied_ = e->run_id;
    r->d.metrics = MetricsNamed(e->metrics);
    r->d.duration_s = e->t;  // its last tick (the window may not have drawn it)
    // A looping pass (or one as fast as possible) ends between two drawn snapshots: its status
    // is the loop's, not that of the last snapshot drawn ("ended at t = 7.56 s" for 8 s).
    if (e->finished) {
      r->d.status = "finished";
    } else if (r->d.status.rfind("ended ", 0) == 0) {
      r->d.status = "ended at t = " + Num(e->t) + " s";
    }
  }
}

std::string RunsPanel::RunLabel(const SceneInfo& scene) const {
  if (live_lesson_ >= 0 && live_lesson_ < static_cast<int>(scene.lessons.size())) {
    const LessonInfo& l = scene.lessons[static_cast<size_t>(live_lesson_)];
    return "lesson " + l.name + (live_lesson_arm_ ? " B: " + l.label_b : " A: " + l.label_a);
  }
  if (std::isfinite(live_branch_t_))
    return current_run_.controller + ", branched at " + Num(live_branch_t_) + " s";
  return current_run_.controller;
}

void RunsPanel::EndRun() {
  SignalHistory& history = plots_.history();
  const size_t end = history.end();
  if (end > run_begin_) {
    current_run_.duration_s = history.Time(end - 1);  // its last tick, not the last frame
    const KeptRun* kept = runs_.Keep(current_run_, plots_.ChannelNames(), history, run_begin_, end);
    // A lesson's A run is the reference its B run is drawn against.
    if (kept && live_lesson_ >= 0 && live_lesson_arm_ == 0) runs_.Pin(kept->id);
  }
  live_lesson_ = -1;
  live_lesson_arm_ = 0;
  history.Clear();
  run_begin_ = 0;
  on_cleared_();
}

void RunsPanel::DescribeRun(const Snapshot& snap, const SceneInfo& scene, int controller,
                            const std::vector<ParamView>& params) {
  if (snap.run_id != live_run_) return;  // a snapshot of a run whose samples went before
  live_lesson_ = snap.lesson;
  live_lesson_arm_ = snap.lesson_arm;
  RunDescription& d = current_run_;
  const auto& names = scene.controller_names;
  d.controller = controller >= 0 && controller < static_cast<int>(names.size())
                     ? names[static_cast<size_t>(controller)]
                     : "";
  d.scenario = fs::path(scene.scenario_path).stem().string();
  d.label = RunLabel(scene);
  d.gains.clear();
  for (const auto& p : params) d.gains.emplace_back(p.name, p.value);
  d.settings.clear();
  for (size_t i = 0; i < scene.disturbance_names.size() && i < snap.disturbance.size(); ++i) {
    if (i == static_cast<size_t>(Disturbance::kForceHeld)) continue;  // a button held down
    d.settings.emplace_back(scene.disturbance_names[i], snap.disturbance[i]);
  }
  d.settings.emplace_back("model_uncertainty", snap.uncertainty);
  d.metrics = MetricsNamed(snap.metrics);
  d.events = EventsOf(snap);
  d.status = snap.diverged   ? std::string(snap.status.data())
             : snap.finished ? "finished"
                             : "ended at t = " + Num(snap.t) + " s";
  d.duration_s = snap.t;
}

namespace {

// A response figure as the window shows it: lengths in mm, times in ms (metrics.json keeps SI).
struct Shown {
  std::string name;
  double k = 1.0;
};
Shown ShownFigure(const std::string& name) {
  if (name == "peak_deviation_m") return {"peak [mm]", 1e3};
  if (name == "time_to_peak_s") return {"to peak [ms]", 1e3};
  if (name == "settling_time_s") return {"settling [ms]", 1e3};
  if (name == "iae_m_s") return {"IAE [mm s]", 1e3};
  if (name == "itae_m_s2") return {"ITAE [mm s2]", 1e3};
  if (name == "peak_torque_Nm") return {"peak tau [N m]", 1.0};
  if (name == "torque_rms_Nm") return {"tau RMS [N m]", 1.0};
  return {name, 1.0};
}

std::string Figure(double v, double k) { return std::isfinite(v) ? Num(v * k) : "not settled"; }

ImVec4 MarkColour(const std::string& mark) {
  if (mark == "better") return ImVec4(0.45f, 0.85f, 0.5f, 1);
  if (mark == "worse") return ImVec4(0.95f, 0.45f, 0.4f, 1);
  return ImVec4(0.6f, 0.6f, 0.6f, 1);
}

}  // namespace

// The live run's events against the pinned run's matching ones, as rows of the A/B table:
// the event's row, then one per figure ("peak [mm]", now, ref, "0.83 better"; in runs_table_
// as "force_step_on 2 s: peak [mm]").
void RunsPanel::EventRows(const std::vector<RunEvent>& now, const KeptRun& ref) {
  for (const RunEvent& e : now) {
    const RunEvent* r = MatchingEvent(ref.d.events, e);
    if (!r) continue;
    ImGui::TableNextRow();  // the event, then its figures under it with short names
    ImGui::TableNextColumn();
    ImGui::TextDisabled("%s at %s s", e.kind.c_str(), Num(e.t).c_str());
    for (size_t i = 0; i < e.figures.size() && i < r->figures.size(); ++i) {
      const auto& [name, v] = e.figures[i];
      const double rv = r->figures[i].second;
      const Shown f = ShownFigure(name);
      const std::string mark = Compare(v, rv);
      const std::string row = e.kind + " " + Num(e.t) + " s: " + f.name;
      const std::string ratio =
          (std::isfinite(v) && std::isfinite(rv) && rv != 0 ? Num(v / rv) + " " : "") + mark;
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(f.name.c_str());
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(Figure(v, f.k).c_str());
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(Figure(rv, f.k).c_str());
      ImGui::TableNextColumn();
      ImGui::TextColored(MarkColour(mark), "%s", ratio.c_str());
      runs_table_.push_back({row, Figure(v, f.k), Figure(rv, f.k), ratio});
    }
  }
}

// A kept run's events: each figure, the pinned run's for the same event, better or worse.
void RunsPanel::DrawRunEvents(const KeptRun& r) {
  if (r.d.events.empty()) return;
  const KeptRun* pin = runs_.pinned();
  const bool against = pin && pin->id != r.id;
  if (!ImGui::TreeNodeEx("events", ImGuiTreeNodeFlags_DefaultOpen, "events (%zu)%s",
                         r.d.events.size(), against ? ", against the pinned run" : ""))
    return;
  for (const RunEvent& e : r.d.events) {
    const RunEvent* ref = against ? MatchingEvent(pin->d.events, e) : nullptr;
    ImGui::TextDisabled("%s at %.3f s", e.kind.c_str(), e.t);
    if (!ImGui::BeginTable("figures", ref ? 4 : 2, ImGuiTableFlags_SizingStretchProp)) continue;
    for (size_t i = 0; i < e.figures.size(); ++i) {
      const auto& [name, v] = e.figures[i];
      const Shown f = ShownFigure(name);
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(f.name.c_str());
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(Figure(v, f.k).c_str());
      if (!ref || i >= ref->figures.size()) continue;
      const double rv = ref->figures[i].second;
      ImGui::TableNextColumn();
      ImGui::TextDisabled("pin %s", Figure(rv, f.k).c_str());
      ImGui::TableNextColumn();
      const std::string mark = Compare(v, rv);
      ImGui::TextColored(MarkColour(mark), "%s", mark.c_str());
    }
    ImGui::EndTable();
  }
  ImGui::TreePop();
}

void RunsPanel::BeginFrame() {
  runs_.Hold({});
  runs_held_ = false;
}

void RunsPanel::Draw() {
  runs_table_.clear();
  const KeptRun* pin = runs_.pinned();
  if (pin) {
    ImGui::TextColored(ImVec4(0.75f, 0.8f, 0.9f, 1), "reference: #%d %s", pin->id,
                       pin->d.label.c_str());
    if (ImGui::BeginTable("ab", 4, ImGuiTableFlags_BordersInnerH)) {
      ImGui::TableSetupColumn("metric");
      ImGui::TableSetupColumn("now");
      ImGui::TableSetupColumn("ref");
      ImGui::TableSetupColumn("now/ref");
      ImGui::TableHeadersRow();
      for (const auto& [name, v] : current_run_.metrics) {
        const double r = Metric(pin->d.metrics, name);
        // Lengths in mm like the rest of the window (the history keeps metres, as metrics.json).
        const bool length = name.rfind("rms_", 0) == 0 || name.rfind("max_abs_", 0) == 0;
        const double k = length ? 1e3 : 1.0;
        const std::string shown = name + (length                                       ? " [mm]"
                                          : name == "peak_torque" || name == "chatter" ? " [N m]"
                                                                                       : "");
        const std::string now = Num(v * k), ref = std::isfinite(r) ? Num(r * k) : "-";
        const std::string ratio = r != 0 && std::isfinite(r) ? Num(v / r) : "-";
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(shown.c_str());
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(now.c_str());
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(ref.c_str());
        if (!std::isfinite(r) && ImGui::IsItemHovered())
          ImGui::SetTooltip("the reference run has no such metric");
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(ratio.c_str());
        runs_table_.push_back({shown, now, ref, ratio});
      }
      EventRows(current_run_.events, *pin);
      ImGui::EndTable();
    }
    if (ImGui::Button("Unpin")) runs_.Unpin();
    on_item_("unpin");
    ImGui::Separator();
  }
  InputString("export to", &export_dir_);
  if (!runs_message_.empty()) ImGui::TextWrapped("%s", runs_message_.c_str());
  if (runs_.runs().empty())
    ImGui::TextDisabled("No run has ended yet: Reset (Backspace) keeps one.");
  // Oldest first, new runs appended below, and the rows held still while the pointer is over
  // the tab: a looping run adds (and the history of 10 drops) rows many times a second, and a
  // click must land on the row the user aimed at. A row dropped meanwhile says so.
  const auto& runs = runs_.runs();
  const bool hold = ImGui::IsWindowHovered(ImGuiHoveredFlags_AllowWhenBlockedByActiveItem |
                                           ImGuiHoveredFlags_ChildWindows);
  if (!hold || runs_shown_.empty()) {
    runs_shown_.clear();
    for (const KeptRun& r : runs) runs_shown_.push_back(r.id);
    for (auto it = runs_row_h_.begin(); it != runs_row_h_.end();)  // only the rows listed
      it = runs_.Find(it->first) ? std::next(it) : runs_row_h_.erase(it);
  }
  runs_held_ = hold;
  runs_.Hold(hold ? runs_shown_ : std::vector<int>{});
  for (const int id : runs_shown_) {
    const KeptRun* kept = runs_.Find(id);
    const float row_y0 = ImGui::GetCursorPosY();
    if (!kept) {  // the same height as when it was drawn, so that the rows below stay put
      ImGui::Separator();
      ImGui::TextDisabled("#%d (dropped: the history keeps %zu runs)", id, runs.size());
      const auto h = runs_row_h_.find(id);
      const float used = ImGui::GetCursorPosY() - row_y0;
      if (h != runs_row_h_.end() && h->second > used)
        ImGui::Dummy(ImVec2(1.f, h->second - used - ImGui::GetStyle().ItemSpacing.y));
      continue;
    }
    const KeptRun& r = *kept;
    ImGui::PushID(r.id);
    ImGui::Separator();
    const bool pinned = runs_.pinned_id() == r.id;
    const double rms_x = Metric(r.d.metrics, "rms_x");
    if (std::isfinite(rms_x)) {
      ImGui::Text("#%d %s  %.3g s  rms_x %.3g mm", r.id, r.d.label.c_str(), r.d.duration_s,
                  rms_x * 1e3);
    } else {
      ImGui::Text("#%d %s  %.3g s", r.id, r.d.label.c_str(), r.d.duration_s);
    }
    if (!r.d.status.empty()) ImGui::TextDisabled("%s", r.d.status.c_str());
    for (const auto& c : r.changes) ImGui::BulletText("%s", c.c_str());
    DrawRunEvents(r);
    if (ImGui::SmallButton(pinned ? "pinned" : "pin")) runs_.Pin(r.id);
    on_item_(("pin:" + std::to_string(r.id)).c_str());
    ImGui::SameLine();
    if (ImGui::SmallButton("export")) {
      const std::string dir = export_dir_ + "-" + std::to_string(r.id);
      std::string error;
      runs_message_ = runs_.Export(r.id, dir, &error) ? "wrote " + dir + "/log.csv" : error;
    }
    ImGui::PopID();
    runs_row_h_[r.id] = ImGui::GetCursorPosY() - row_y0;
  }
}

}  // namespace armlab::ui
