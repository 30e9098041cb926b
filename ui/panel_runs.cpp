// The run history: every run that ended, what changed against the one before, pin one as the
// reference (ghost traces in the scopes, its metrics beside the live ones), export one.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "ui/lab_ui.h"
#include "ui/panels.h"

namespace armlab::ui {

namespace fs = std::filesystem;

namespace {

double Metric(const Named& m, const std::string& name) {
  for (const auto& [k, v] : m) {
    if (k == name) return v;
  }
  return std::nan("");
}

}  // namespace

void LabUi::EndRun() {
  const size_t end = history_->end();
  if (end > run_begin_) {
    std::vector<std::string> names;
    for (const auto& c : channels_) names.push_back(c.name);
    runs_.Keep(current_run_, names, *history_, run_begin_, end);
  }
  history_->Clear();
  run_begin_ = 0;
  trace_head_ = 0;
  trace_ordered_.clear();
}

void LabUi::UpdateGhosts() {
  for (auto& scope : scopes_) {
    for (auto& s : scope.series) {
      s.ghost_channel = s.channel >= 0 && s.channel < static_cast<int>(channels_.size())
                            ? runs_.GhostChannel(channels_[static_cast<size_t>(s.channel)].name)
                            : -1;
    }
  }
}

void LabUi::DrawRuns(const Snapshot& snap) {
  (void)snap;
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
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(name.c_str());
        ImGui::TableNextColumn();
        ImGui::Text("%.3g", v);
        ImGui::TableNextColumn();
        ImGui::Text("%.3g", r);
        ImGui::TableNextColumn();
        if (r != 0 && std::isfinite(r)) {
          ImGui::Text("%.3g", v / r);
        } else {
          ImGui::TextDisabled("-");
        }
      }
      ImGui::EndTable();
    }
    if (ImGui::Button("Unpin")) runs_.Unpin();
    Remember("unpin");
    ImGui::Separator();
  }
  InputString("export to", &export_dir_);
  if (!runs_message_.empty()) ImGui::TextWrapped("%s", runs_message_.c_str());
  if (runs_.runs().empty())
    ImGui::TextDisabled("No run has ended yet: Reset (Backspace) keeps one.");
  const auto& runs = runs_.runs();
  for (auto it = runs.rbegin(); it != runs.rend(); ++it) {
    const KeptRun& r = *it;
    ImGui::PushID(r.id);
    ImGui::Separator();
    const bool pinned = runs_.pinned_id() == r.id;
    ImGui::Text("#%d %s  %.2f s  rms_x %.3g mm", r.id, r.d.label.c_str(), r.d.duration_s,
                Metric(r.d.metrics, "rms_x") * 1e3);
    if (!r.d.status.empty()) ImGui::TextDisabled("%s", r.d.status.c_str());
    for (const auto& c : r.changes) ImGui::BulletText("%s", c.c_str());
    if (ImGui::SmallButton(pinned ? "pinned" : "pin")) runs_.Pin(r.id);
    Remember(("pin:" + std::to_string(r.id)).c_str());
    ImGui::SameLine();
    if (ImGui::SmallButton("export")) {
      const std::string dir = export_dir_ + "-" + std::to_string(r.id);
      std::string error;
      runs_message_ = runs_.Export(r.id, dir, &error) ? "wrote " + dir + "/log.csv" : error;
    }
    ImGui::PopID();
  }
}

}  // namespace armlab::ui
