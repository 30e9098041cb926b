// The Controller tab: controller chooser, gains by name (acknowledged by the loop), gain files.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "engine/model/input_file.h"
#include "ui/lab_ui.h"
#include "ui/panels.h"

namespace armlab::ui {

namespace fs = std::filesystem;

void LabUi::ApplySavedGains(const std::string& controller, const std::string& source, bool ask) {
  auto it = saved_gains_.find(controller);
  if (it == saved_gains_.end()) return;
  std::vector<std::pair<std::string, double>> gains;
  for (const auto& p : params_) {
    auto g = it->second.find(p.name);
    if (g == it->second.end() || g->second == p.value) continue;
    gains.emplace_back(p.name, std::clamp(g->second, p.min, p.max));
  }
  if (gains.empty() && source == "gui.json") return;  // nothing restored at start: no note
  const std::string what =
      std::to_string(gains.size()) + " gains of " + controller + " from " + source;
  const std::string file = source == "gui.json" ? std::string() : source;
  if (ask && run_t_ > 0.0 && !gains.empty()) {
    offer_->Offer(what, std::move(gains), file, controller);
  } else {  // before the run (t = 0): now and at the next reset are the same
    restored_note_ = offer_->Post(gains, false, 0.0, false, what);
    GainsFromFile(file, controller);
  }
}

void LabUi::GainsFromFile(const std::string& file, const std::string& controller) {
  gains_from_ = {file, controller, scene_info_.gain_set};
}

void LabUi::PostParam(const ParamView& p, double ramp_s) {
  Command c;
  c.type = CommandType::kSetParam;
  c.SetName(p.name);
  c.value = p.value;
  c.params_version = scene_info_.params_version;
  c.ramp_s = ramp_s;
  commands_.push_back(c);
}

void LabUi::SyncParams(const Snapshot& snap) {
  // The applied values, as the loop reports them, except the widget being dragged.
  if (snap.params_version != scene_info_.params_version) return;
  int applied = 0;  // held gains the loop's reset has just applied
  for (size_t i = 0; i < params_.size() && i < static_cast<size_t>(snap.n_params); ++i) {
    ParamView& p = params_[i];
    applied += p.pending && !snap.param_is_pending[i] && snap.param_value[i] == p.pending_value;
    p.pending = snap.param_is_pending[i];
    p.pending_value = snap.param_pending[i];
    if (p.name == active_param_) continue;
    p.value = p.pending ? p.pending_value : snap.param_value[i];
  }
  if (applied > 0) {
    char note[96];
    std::snprintf(note, sizeof note, "%d held gain%s applied at the reset (t = %.3g s)", applied,
                  applied == 1 ? "" : "s", snap.t);
    restored_note_ = note;
  }
}

// One gain by its kind: checkbox (bool), int slider, combo (enum), slider (real, log scale
// where the range spans decades). A needs-reset gain shows the value it will take at Reset.
void LabUi::DrawParam(ParamView& p) {
  const std::string label = p.name + (p.needs_reset ? " *" : "");
  bool changed = false;
  switch (p.kind) {
    case ParamKind::kBool: {
      bool on = p.value != 0.0;
      if (ImGui::Checkbox(label.c_str(), &on)) {
        p.value = on ? 1.0 : 0.0;
        changed = true;
      }
      break;
    }
    case ParamKind::kInt: {
      int v = static_cast<int>(std::lround(p.value));
      const int lo = static_cast<int>(std::ceil(p.min)), hi = static_cast<int>(std::floor(p.max));
      if (ImGui::SliderInt(label.c_str(), &v, lo, hi, "%d", ImGuiSliderFlags_AlwaysClamp)) {
        p.value = v;
        changed = true;
      }
      break;
    }
    case ParamKind::kEnum: {
      const int v = static_cast<int>(std::lround(p.value));
      const char* cur = v >= 0 && v < static_cast<int>(p.choices.size())
                            ? p.choices[static_cast<size_t>(v)].c_str()
                            : "?";
      if (ImGui::BeginCombo(label.c_str(), cur)) {
        for (size_t k = 0; k < p.choices.size(); ++k) {
          if (ImGui::Selectable(p.choices[k].c_str(), static_cast<int>(k) == v)) {
            p.value = static_cast<double>(k);
            changed = true;
          }
        }
        ImGui::EndCombo();
      }
      break;
    }
    case ParamKind::kReal: {
      // A drag or a typed value past 2x (or under 1/2) of the value at its start, while a run
      // is under way, is not sent as it goes: on release it asks (apply now or at the reset).
      const double before = p.value;
      changed = SliderD(label.c_str(), &p.value, p.min, p.max, "%.4g", p.log_scale);
      changed = offer_->HoldJump(p.name, before, p.value, changed, run_t_ > 0.0);
      break;
    }
  }
  if (changed) PostParam(p);
  if (ImGui::IsItemActive()) {
    active_param_ = p.name;
  } else if (active_param_ == p.name) {
    active_param_.clear();
  }
  rects_["param:" + p.name] = ImVec4(ImGui::GetItemRectMin().x, ImGui::GetItemRectMin().y,
                                     ImGui::GetItemRectMax().x, ImGui::GetItemRectMax().y);
  if (ImGui::IsItemHovered()) {
    ImGui::SetTooltip("%s\n%s%s", p.help.c_str(),
                      p.kind == ParamKind::kReal ? "Ctrl+click to type a value" : "",
                      p.needs_reset ? "\n* applies at the next Reset (keeps the learned state "
                                      "until then)"
                                    : "");
  }
  if (p.pending) {
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "-> %.4g", p.pending_value);
  }
}

// The gain set of the active controller: its defaults, the paper's literal values, or a saved
// gain file (gains*.json in the config folder, or the path below).
void LabUi::DrawGainSetChooser(const Snapshot& snap) {
  const std::string cur = scene_info_.gain_set.empty() ? "default" : scene_info_.gain_set;
  // A gain-set file applied over this controller and set: its name (held for the next reset:
  // the gains still marked -> say so beside them).
  const auto& names = scene_info_.controller_names;
  const bool from_file = !gains_from_.file.empty() &&
                         gains_from_.gain_set == scene_info_.gain_set && snap.controller >= 0 &&
                         snap.controller < static_cast<int>(names.size()) &&
                         names[static_cast<size_t>(snap.controller)] == gains_from_.controller;
  const std::string shown = from_file ? gains_from_.file : cur;
  gain_set_shown_ = shown;
  if (ImGui::BeginCombo("gain set", shown.c_str())) {
    for (const char* set : {"default", "paper"}) {
      if (ImGui::Selectable(set, cur == set)) {
        gains_from_ = {};  // the set's own gains again
        Command c;
        c.type = CommandType::kSwitchController;
        c.index = snap.controller;
        c.SetName(set);
        commands_.push_back(c);
      }
    }
    std::error_code ec;
    if (!config_dir_.empty() && fs::is_directory(config_dir_, ec)) {
      std::vector<std::string> files;
      for (const auto& e : fs::directory_iterator(config_dir_, ec)) {
        const std::string name = e.path().filename().string();
        if (name.rfind("gains", 0) == 0 && e.path().extension() == ".json") files.push_back(name);
      }
      std::sort(files.begin(), files.end());
      for (const auto& f : files) {
        if (ImGui::Selectable(f.c_str(), false)) {
          LoadGainSet(config_dir_ + "/" + f, &gains_message_);
        }
        Remember(("gain_set_file:" + f).c_str());
      }
    }
    ImGui::EndCombo();
  }
  Remember("gain_set");
  HelpMarker(
      "default: the project's gains; paper: the paper's literal values (they may diverge); a "
      "file: gains saved with Save gains (gains*.json in the settings folder).");
}

void LabUi::DrawController(const Snapshot& snap) {
  const auto& names = scene_info_.controller_names;
  const char* cur = snap.controller >= 0 && snap.controller < static_cast<int>(names.size())
                        ? names[static_cast<size_t>(snap.controller)].c_str()
                        : "-";
  static const std::map<std::string, std::string> kPretty = {
      {"rbf_ndo", "RBF + NDO (paper)"}, {"smc_ndo", "SMC + NDO"}, {"smc_sign", "SMC (sign)"},
      {"pd_ndo", "PD + NDO"},           {"fa_smc", "FA-SMC"},     {"ctc", "computed torque"}};
  auto pretty = [&](const std::string& n) {
    auto it = kPretty.find(n);
    return it == kPretty.end() ? n : it->second + "  [" + n + "]";
  };
  if (ImGui::BeginCombo("controller", pretty(cur).c_str())) {
    for (size_t i = 0; i < names.size(); ++i) {
      if (ImGui::Selectable(pretty(names[i]).c_str(), static_cast<int>(i) == snap.controller)) {
        Post(CommandType::kSwitchController, static_cast<int>(i));
      }
    }
    ImGui::EndCombo();
  }
  Remember("controller");
  HelpMarker(
      "Switching while running keeps time, plant state, reference, metrics, log and "
      "disturbances. The new controller starts fresh (RBF weights, observer state) from "
      "the measured state, with its default gains plus the scenario's overrides.");
  DrawGainSetChooser(snap);
  // Gain files (beside the chooser, above the long list of gains), then the Tune and Frequency
  // sections.
  InputString("##gainpath", &gains_path_);
  Remember("gains_path");
  if (ImGui::Button("Save gains")) SaveGainSet(gains_path_, &gains_message_);
  Remember("save_gains");
  ImGui::SameLine();
  if (ImGui::Button("Load gains")) LoadGainSet(gains_path_, &gains_message_);
  Remember("load_gains");
  // A gain set applied mid-run (Load gains, Tune > Apply) is ramped, not stepped: on the same
  // row, so that the gains below do not move.
  SameLineIfFits(5.f * ImGui::GetFontSize());
  offer_->DrawRamp();
  if (!gains_message_.empty()) ImGui::TextWrapped("%s", gains_message_.c_str());
  if (!restored_note_.empty()) {
    ImGui::TextWrapped("%s", restored_note_.c_str());
    Remember("gains_note");
  }
  GainOfferPopup::Applied applied;
  if (offer_->Draw(&applied)) {
    restored_note_ = applied.note;
    GainsFromFile(applied.file, applied.controller);
  }
  tune_->Draw(scene_info_, controller_, params_);
  freq_->DrawSection(scene_info_, controller_, params_, model() ? model()->dof() : 6);
  // The gains under one collapsible header per group, in the design's order.
  static const char* const kGroups[] = {"sliding surface", "robust term", "observer",
                                        "networks",        "limits",      "other"};
  for (const char* group : kGroups) {
    bool any = false;
    for (const auto& p : params_) any = any || p.group == group;
    if (!any) continue;
    const bool open = ImGui::CollapsingHeader(group, ImGuiTreeNodeFlags_DefaultOpen);
    Remember((std::string("group:") + group).c_str());
    if (!open) continue;
    for (size_t i = 0; i < params_.size(); ++i) {
      ParamView& p = params_[i];
      if (p.group != group) continue;
      ImGui::PushID(static_cast<int>(i));
      DrawParam(p);
      ImGui::PopID();
    }
  }
  bool pending = false;
  for (const auto& p : params_) pending = pending || p.pending;
  if (pending) {
    ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "* gains marked -> apply at Reset");
    ImGui::SameLine();
    if (ImGui::SmallButton("Reset now")) Post(CommandType::kReset);
    Remember("reset_pending");
  }
  if (ImGui::Button("Reset weights")) Post(CommandType::kResetWeights);
  HelpMarker(
      "Resets the controller's internal state (RBF weights and observer) at the measured state.");
  ImGui::SameLine();
  if (ImGui::Button("Scenario gains")) {
    auto it = scenario_gains_.find(cur);
    if (it != scenario_gains_.end()) {
      for (size_t i = 0; i < params_.size(); ++i) {
        auto g = it->second.find(params_[i].name);
        if (g != it->second.end()) {
          params_[i].value = g->second;
          PostParam(params_[i]);
        }
      }
    }
  }
}

bool LabUi::SaveGainSet(const std::string& path, std::string* msg) const {
  const auto& names = scene_info_.controller_names;
  if (controller_ < 0 || controller_ >= static_cast<int>(names.size())) return false;
  nlohmann::json j;
  j["controller"] = names[static_cast<size_t>(controller_)];
  for (const auto& p : params_) j["gains"][p.name] = p.value;
  std::ofstream f(path);
  if (!f) {
    *msg = "cannot write " + path;
    return false;
  }
  f << j.dump(2) << "\n";
  *msg = "saved " + std::to_string(params_.size()) + " gains to " + path;
  return true;
}

bool LabUi::LoadGainSet(const std::string& path, std::string* msg) {
  try {
    const nlohmann::json j = nlohmann::json::parse(ReadInputFile(path, kGainSetFile));
    const auto& names = scene_info_.controller_names;
    const std::string want = j.at("controller").get<std::string>();
    const auto it = std::find(names.begin(), names.end(), want);
    if (it == names.end()) {
      *msg = path + ": unknown controller \"" + want + "\"";
      return false;
    }
    saved_gains_[want] = j.at("gains").get<std::map<std::string, double>>();
    if (static_cast<int>(it - names.begin()) != controller_) {
      Post(CommandType::kSwitchController, static_cast<int>(it - names.begin()));
      pending_gains_ = want;  // applied when the switch is published
      pending_gains_source_ = fs::path(path).filename().string();
      pending_scene_version_ = scene_info_.version;
      *msg = "switching to " + want + ", then loading gains from " + path;
    } else {
      ApplySavedGains(want, fs::path(path).filename().string(), /*ask=*/true);
      *msg = "loaded gains from " + path;
    }
    return true;
  } catch (const std::exception& e) {
    *msg = path + ": " + e.what();
    return false;
  }
}

}  // namespace armlab::ui
