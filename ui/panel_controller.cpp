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
    OfferGains(what, std::move(gains), file, controller);
  } else {  // before the run (t = 0): now and at the next reset are the same
    PostGains(gains, false, 0.0, false, what);
    GainsFromFile(file, controller);
  }
}

void LabUi::GainsFromFile(const std::string& file, const std::string& controller) {
  gains_from_ = {file, controller, scene_info_.gain_set};
}

// Gains by name: at once, ramped over ramp_s, or held for the next reset; the note says which.
void LabUi::PostGains(const std::vector<std::pair<std::string, double>>& gains, bool at_reset,
                      double ramp_s, bool reset_weights, const std::string& what) {
  for (const auto& [name, value] : gains) {
    for (auto& p : params_) {
      if (p.name != name) continue;
      p.value = value;
      PostParam(p, at_reset ? 0.0 : ramp_s);
      if (at_reset) commands_.back().at_reset = true;
    }
  }
  if (reset_weights && !at_reset) Post(CommandType::kResetWeights);
  char how[96] = "";
  if (at_reset) {
    std::snprintf(how, sizeof how, ", held for the next reset%s",
                  reset_weights ? " (which resets the weights)" : "");
  } else if (ramp_s > 0) {
    std::snprintf(how, sizeof how, ", ramped over %.2g s%s", ramp_s,
                  reset_weights ? ", weights reset" : "");
  } else if (reset_weights) {
    std::snprintf(how, sizeof how, ", weights reset");
  }
  restored_note_ = what + how;
}

void LabUi::OfferGains(std::string what, std::vector<std::pair<std::string, double>> gains,
                       const std::string& file, const std::string& controller) {
  gain_offer_.open = true;
  gain_offer_.what = std::move(what);
  gain_offer_.gains = std::move(gains);
  gain_offer_.file = file;
  gain_offer_.controller = controller;
  // After a runaway the weights are what is wrong: the gains alone, even back at sane values,
  // leave f_hat far off for the rest of the run (issue 21: a 26 mm spike and > 1 mm after).
  gain_offer_.reset_weights = runaway_;
}

bool LabUi::IsGainJump(double from, double to) {
  if (from == 0.0 || !std::isfinite(from) || !std::isfinite(to)) return false;
  const double k = to / from;
  return k > 2.0 || k < 0.5;
}

// The choice of an offered gain change: a small modal popup in the middle of the window (it
// covers, never moves, the panel's widgets).
void LabUi::DrawGainOffer() {
  if (gain_offer_.open && !ImGui::IsPopupOpen("apply gains")) ImGui::OpenPopup("apply gains");
  if (!ImGui::BeginPopupModal("apply gains", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) return;
  ImGui::TextUnformatted(gain_offer_.what.c_str());
  Remember("gains_offer");
  if (runaway_) {
    ImGui::TextColored(ImVec4(1, 0.6f, 0.4f, 1),
                       "The divergence watch warned: the networks' weights ran away.");
  }
  char now[48];
  std::snprintf(now, sizeof now, "apply now (ramp %.2g s)", gain_ramp_s_);
  int pick = 0;
  if (ImGui::Button(now)) pick = 1;
  Remember("gains_apply_now");
  ImGui::SameLine();
  if (ImGui::Button("at the next reset")) pick = 2;
  Remember("gains_apply_at_reset");
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip(
        "The run keeps its gains; Reset (Backspace), the loop's next pass or Reset weights "
        "applies them, as if set at t = 0.");
  ImGui::Checkbox("reset the weights", &gain_offer_.reset_weights);
  Remember("gains_reset_weights");
  ImGui::SameLine();
  if (ImGui::Button("cancel")) pick = 3;
  Remember("gains_cancel");
  if (pick != 0) {
    if (pick != 3) {
      PostGains(gain_offer_.gains, pick == 2, gain_ramp_s_, gain_offer_.reset_weights,
                gain_offer_.what);
      GainsFromFile(gain_offer_.file, gain_offer_.controller);
    }
    gain_offer_.open = false;
    gain_offer_.gains.clear();
    ImGui::CloseCurrentPopup();
  }
  ImGui::EndPopup();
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
      if (ImGui::IsItemActivated()) jump_from_ = before;
      if (changed && run_t_ > 0.0 && (jump_held_ == p.name || IsGainJump(jump_from_, p.value))) {
        jump_held_ = p.name;
        changed = false;
      }
      if (jump_held_ == p.name && ImGui::IsItemDeactivated()) {
        jump_held_.clear();
        if (IsGainJump(jump_from_, p.value)) {
          char what[128];
          std::snprintf(what, sizeof what, "%s %.4g -> %.4g (x %.3g)", p.name.c_str(), jump_from_,
                        p.value, p.value / jump_from_);
          OfferGains(what, {{p.name, p.value}}, "", "");
        } else {
          changed = true;  // back within 2x before the release: as any small move
        }
      }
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
  ImGui::SetNextItemWidth(5.f * ImGui::GetFontSize());
  if (SliderD("##gain_ramp", &gain_ramp_s_, 0.0, 2.0, "ramp %.2f s", false))
    gain_ramp_s_ = std::max(0.0, gain_ramp_s_);
  Remember("gain_ramp");
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip(
        "A gain set (Load gains, Tune > Apply, a gain-set file) or a slider jump past 2x while "
        "the run is under way asks: apply now moves each gain linearly from its value to the "
        "new one over this much simulated time (0: at once; a step of several gains mid-run is "
        "a jolt the observer and the networks answer with a transient), or at the next reset.");
  if (!gains_message_.empty()) ImGui::TextWrapped("%s", gains_message_.c_str());
  if (!restored_note_.empty()) {
    ImGui::TextWrapped("%s", restored_note_.c_str());
    Remember("gains_note");
  }
  DrawGainOffer();
  DrawTune();
  DrawFrequency();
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

// Tune: a small NLopt run in the background (the app's worker, on a copy of the scenario with
// the live controller and gains); progress while it runs, then Apply loads the best gains.
void LabUi::DrawTune() {
  const auto& names = scene_info_.controller_names;
  if (controller_ < 0 || controller_ >= static_cast<int>(names.size())) return;
  const std::string controller = names[static_cast<size_t>(controller_)];
  const bool open = ImGui::CollapsingHeader("Tune");
  Remember("tune_header");
  if (!open) return;
  if (!tune_) {
    ImGui::TextDisabled("no tuning worker in this build");
    return;
  }
  tune_->CopyView(&tune_view_);
  const TuneView& v = tune_view_;
  ImGui::PushID("tune");
  // The real-valued gains, by name (the command line's default three ticked at first), under
  // a node that names the ticked ones.
  auto& pick = tune_pick_[controller];
  std::string ticked_names;
  int ticked = 0;
  for (const auto& p : params_) {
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
  Remember("tune_gains");
  if (pick_open) {
    if (ImGui::BeginTable("tune_gains", 3)) {
      for (const auto& p : params_) {
        auto it = pick.find(p.name);
        if (it == pick.end()) continue;  // not a real-valued gain with a range
        ImGui::TableNextColumn();
        ImGui::BeginDisabled(v.running);
        ImGui::Checkbox(p.name.c_str(), &it->second);
        ImGui::EndDisabled();
        Remember(("tune_gain:" + p.name).c_str());
      }
      ImGui::EndTable();
    }
    ImGui::TreePop();
  }
  ImGui::BeginDisabled(v.running);
  ImGui::SetNextItemWidth(120.f);
  if (ImGui::InputInt("evaluations", &tune_budget_, 0, 0))
    tune_budget_ = std::clamp(tune_budget_, 1, 5000);
  Remember("tune_budget");
  ImGui::SetNextItemWidth(120.f);
  if (ImGui::InputDouble("run length (s)", &tune_duration_s_, 0.0, 0.0, "%.2f"))
    tune_duration_s_ = std::clamp(tune_duration_s_, 0.0, 3600.0);
  Remember("tune_duration");
  ImGui::EndDisabled();
  HelpMarker(
      "Minimises J = mse_x + mse_y + mse_z (Eq. 54) of the scenario with NLopt (BOBYQA), from "
      "the gains the controller runs now, in the background on a copy: the live simulation goes "
      "on untouched. Run length 0: the scenario's duration. The best gains are saved as a gain "
      "set (gains_tuned_<controller>.json in the settings folder); Apply loads them.");
  ImGui::BeginDisabled(v.running || ticked == 0 || scene_info_.scenario_path.empty());
  if (ImGui::Button("Start tuning")) {
    TuneCommand c;
    c.scenario = scene_info_.scenario_path;
    c.controller = controller;
    for (const auto& p : params_) {
      c.gains.emplace_back(p.name, p.value);
      auto it = pick.find(p.name);
      if (it != pick.end() && it->second) c.tune.push_back(p.name);
    }
    c.budget = tune_budget_;
    c.duration_s = tune_duration_s_;
    c.out = config_dir_ + "/gains_tuned_" + controller + ".json";
    tune_->Post(c);
    tune_message_.clear();
  }
  ImGui::EndDisabled();
  Remember("tune_start");
  ImGui::SameLine();
  ImGui::BeginDisabled(!v.running);
  if (ImGui::Button("Cancel")) {
    TuneCommand c;
    c.type = TuneCommandType::kCancel;
    tune_->Post(c);
  }
  ImGui::EndDisabled();
  Remember("tune_cancel");
  DrawTuneStatus(v);
  ImGui::PopID();
}

// The Tune section's state: progress, the best gains so far, Apply once a run wrote them.
void LabUi::DrawTuneStatus(const TuneView& v) {
  if (v.run > 0) {
    char text[128];
    std::snprintf(text, sizeof text, "%d / %d evaluations", v.evaluations, v.budget);
    ImGui::ProgressBar(v.budget > 0 ? static_cast<float>(v.evaluations) / v.budget : 0.f,
                       ImVec2(-1, 0), text);
    Remember("tune_progress");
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
    Remember("tune_status");
    if (v.done && !v.running) {
      if (ImGui::Button("Apply")) LoadGainSet(v.gains_file, &tune_message_);
      Remember("tune_apply");
      ImGui::SameLine();
      ImGui::TextDisabled("%s", fs::path(v.gains_file).filename().string().c_str());
      HelpMarker("Apply loads the tuned gains into the live controller, by name.");
      if (!tune_message_.empty()) {
        ImGui::TextWrapped("%s", tune_message_.c_str());
        Remember("tune_message");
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
