// The Controller tab's Tune section (ui/panel_tune.h): the gains to tune, the budget and run
// length, Start / Cancel, the worker's progress and Apply.
#include "ui/panel_tune.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "ui/panels.h"

namespace armlab::ui {

namespace fs = std::filesystem;

// Tune: a small NLopt run in the background (the app's worker, on a copy of the scenario with
// the live controller and gains); progress while it runs, then Apply loads the best gains.
void TunePanel::Draw(const SceneInfo& scene, int controller_index,
                     const std::vector<ParamView>& params) {
  const auto& names = scene.controller_names;
  if (controller_index < 0 || controller_index >= static_cast<int>(names.size())) return;
  const std::string controller = names[static_cast<size_t>(controller_index)];
  const bool open = ImGui::CollapsingHeader("Tune");
  on_item_("tune_header");
  if (!open) return;
  if (!channel_) {
    ImGui::TextDisabled("no tuning worker in this build");
    return;
  }
  channel_->CopyView(&view_);
  const TuneView& v = view_;
  ImGui::PushID("tune");
  // The real-valued gains, by name (the command line's default three ticked at first), under
  // a node that names the ticked ones.
  auto& pick = pick_[controller];
  std::string ticked_names;
  int ticked = 0;
  for (const auto& p : params) {
    if (p.kind != ParamKind::kReal || !(p.max > p.min)) continue;
    auto it = pick.find(p.name);
    if (it == pick.end())
      it = pick.emplace(p.name, p.name == "lambda" || p.name == "kv" || p.name == "ndo_c").first;
    if (!it->second) continue;
    ticked_names += (ticked_names.empty() ? "" : ", ") + p.name;
    ++ticked;
  }
  const std::string node = "gains to tune: " + (ticked ? ticked_names : "none") + "###tune_gains";
  const bool pick_open = ImGui::TreeNode(node.c_str());
  on_item_("tune_gains");
  if (pick_open) {
    if (ImGui::BeginTable("tune_gains", 3)) {
      for (const auto& p : params) {
        auto it = pick.find(p.name);
        if (it == pick.end()) continue;  // not a real-valued gain with a range
        ImGui::TableNextColumn();
        ImGui::BeginDisabled(v.running);
        ImGui::Checkbox(p.name.c_str(), &it->second);
        ImGui::EndDisabled();
        on_item_(("tune_gain:" + p.name).c_str());
      }
      ImGui::EndTable();
    }
    ImGui::TreePop();
  }
  ImGui::BeginDisabled(v.running);
  ImGui::SetNextItemWidth(120.f);
  if (ImGui::InputInt("evaluations", &budget_, 0, 0)) budget_ = std::clamp(budget_, 1, 5000);
  on_item_("tune_budget");
  ImGui::SetNextItemWidth(120.f);
  if (ImGui::InputDouble("run length (s)", &duration_s_, 0.0, 0.0, "%.2f"))
    duration_s_ = std::clamp(duration_s_, 0.0, 3600.0);
  on_item_("tune_duration");
  ImGui::EndDisabled();
  HelpMarker(
      "Minimises J = mse_x + mse_y + mse_z (Eq. 54) of the scenario with NLopt (BOBYQA), from "
      "the gains the controller runs now, in the background on a copy: the live simulation goes "
      "on untouched. Run length 0: the scenario's duration. The best gains are saved as a gain "
      "set (gains_tuned_<controller>.json in the settings folder); Apply loads them.");
  ImGui::BeginDisabled(v.running || ticked == 0 || scene.scenario_path.empty());
  if (ImGui::Button("Start tuning")) {
    TuneCommand c;
    c.scenario = scene.scenario_path;
    c.controller = controller;
    for (const auto& p : params) {
      c.gains.emplace_back(p.name, p.value);
      auto it = pick.find(p.name);
      if (it != pick.end() && it->second) c.tune.push_back(p.name);
    }
    c.budget = budget_;
    c.duration_s = duration_s_;
    c.out = config_dir_ + "/gains_tuned_" + controller + ".json";
    channel_->Post(c);
    message_.clear();
  }
  ImGui::EndDisabled();
  on_item_("tune_start");
  ImGui::SameLine();
  ImGui::BeginDisabled(!v.running);
  if (ImGui::Button("Cancel")) {
    TuneCommand c;
    c.type = TuneCommandType::kCancel;
    channel_->Post(c);
  }
  ImGui::EndDisabled();
  on_item_("tune_cancel");
  DrawStatus();
  ImGui::PopID();
}

// The Tune section's state: progress, the best gains so far, Apply once a run wrote them.
void TunePanel::DrawStatus() {
  const TuneView& v = view_;
  if (v.run > 0) {
    char text[128];
    std::snprintf(text, sizeof text, "%d / %d evaluations", v.evaluations, v.budget);
    ImGui::ProgressBar(v.budget > 0 ? static_cast<float>(v.evaluations) / v.budget : 0.f,
                       ImVec2(-1, 0), text);
    on_item_("tune_progress");
    if (std::isfinite(v.best_objective) && std::isfinite(v.default_objective)) {
      ImGui::Text("best J %.4g m^2 (starting gains %.4g, x %.3g)", v.best_objective,
                  v.default_objective,
                  v.default_objective > 0 ? v.best_objective / v.default_objective : 0.0);
      std::string gains;
      for (size_t i = 0; i < v.names.size() && i < v.best_gains.size(); ++i) {
        char g[64];
        std::snprintf(g, sizeof g, "%s%s %.4g", gains.empty() ? "" : ", ", v.names[i].c_str(),
                      v.best_gains[i]);
        gains += g;
      }
      ImGui::TextWrapped("best: %s", gains.c_str());
    }
    ImGui::TextWrapped("%s %.1f s: %s", v.running ? "elapsed" : "took", v.elapsed_s,
                       v.message.c_str());
    on_item_("tune_status");
    if (v.done && !v.running) {
      if (ImGui::Button("Apply")) load_gains_(v.gains_file, &message_);
      on_item_("tune_apply");
      ImGui::SameLine();
      ImGui::TextDisabled("%s", fs::path(v.gains_file).filename().string().c_str());
      HelpMarker("Apply loads the tuned gains into the live controller, by name.");
      if (!message_.empty()) {
        ImGui::TextWrapped("%s", message_.c_str());
        on_item_("tune_message");
      }
    }
  }
}

}  // namespace armlab::ui
