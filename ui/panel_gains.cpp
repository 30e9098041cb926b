// The Controller tab's gains (ui/panel_gains.h): the live table, the gain sets, gain files and
// the gains saved per controller.
#include "ui/panel_gains.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "engine/model/input_file.h"
#include "ui/gui_settings.h"
#include "ui/panels.h"

namespace armlab::ui {

namespace fs = std::filesystem;

GainsPanel::GainsPanel(const SceneInfo& scene, std::string config_dir,
                       std::function<void(const Command&)> post,
                       std::function<void(const char*)> on_item,
                       std::function<void(const std::string&, const ImVec4&)> on_rect)
    : scene_(scene),
      config_dir_(std::move(config_dir)),
      post_(std::move(post)),
      on_item_(std::move(on_item)),
      on_rect_(std::move(on_rect)) {
  offer_ = std::make_unique<GainOfferPopup>(
      [this](const std::string& name, double value, double ramp_s, bool at_reset) {
        for (auto& p : params_) {
          if (p.name != name) continue;
          p.value = value;
          PostParam(p, ramp_s, at_reset);
        }
      },
      [this] { Post(CommandType::kResetWeights); }, on_item_);
  gains_path_ = config_dir_.empty() ? "gains.json" : config_dir_ + "/gains.json";
}

void GainsPanel::OnScene(const SceneInfo& scene, bool new_scenario) {
  if (new_scenario) gains_from_ = {};  // a scenario's own gains
  if (!scene.model) return;            // a failed load without any session
  params_ = scene.params;
  if (new_scenario && !scene.scenario_path.empty()) scenario_gains_.clear();
}

bool GainsPanel::LiveController() const {
  return controller_ >= 0 && controller_ < static_cast<int>(scene_.controller_names.size());
}

void GainsPanel::Update(const Snapshot& snap, bool have_scene) {
  if (!snap.diverged && !scene_params_restored_ && have_scene && !params_.empty()) {
    // First scene: restore the gains saved by the previous run for this controller.
    scene_params_restored_ = true;
    if (restore_gains_ && snap.controller >= 0 &&
        snap.controller < static_cast<int>(scene_.controller_names.size())) {
      ApplySavedGains(scene_.controller_names[static_cast<size_t>(snap.controller)]);
    }
  }
  controller_ = snap.controller;
  // Paused (a moment of the timeline, or the live run held), a gain change is not offered: it
  // takes effect where the run goes on (a Branch: "same moment, new gains" in one click).
  run_t_ = snap.paused ? 0.0 : snap.t;
  offer_->SetRunaway(snap.watch[0] != '\0');
  SyncParams(snap);
}

void GainsPanel::ApplyPending(bool have_scene) {
  if (!pending_gains_.empty() && scene_.version != pending_scene_version_ && LiveController() &&
      scene_.controller_names[static_cast<size_t>(controller_)] == pending_gains_) {
    ApplySavedGains(pending_gains_, pending_gains_source_, /*ask=*/true);
    pending_gains_.clear();
  }
  if (have_scene && LiveController()) {
    auto& sg = scenario_gains_[scene_.controller_names[static_cast<size_t>(controller_)]];
    if (sg.empty()) {
      for (const auto& p : scene_.params) sg[p.name] = p.value;
    }
  }
}

void GainsPanel::Post(CommandType t, int index) {
  Command c;
  c.type = t;
  c.index = index;
  post_(c);
}

void GainsPanel::Load(const GuiSettings& g) {
  if (g.restore_gains) restore_gains_ = *g.restore_gains;
  saved_gains_ = g.gains;
}

void GainsPanel::Save(nlohmann::json* j) const {
  (*j)["restore_gains"] = restore_gains_;
  auto gains = saved_gains_;
  if (LiveController()) {
    auto& g = gains[scene_.controller_names[static_cast<size_t>(controller_)]];
    for (const auto& p : params_) g[p.name] = p.value;
  }
  (*j)["gains"] = gains;
}

void GainsPanel::DrawMenuItems() {
  if (ImGui::MenuItem("Save gains", nullptr, false, !params_.empty())) {
    SaveGainSet(gains_path_, &gains_message_);
  }
  if (ImGui::MenuItem("Load gains")) LoadGainSet(gains_path_, &gains_message_);
  ImGui::MenuItem("Restore last gains at start", nullptr, &restore_gains_);
}

void GainsPanel::ApplySavedGains(const std::string& controller, const std::string& source,
                                 bool ask) {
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

void GainsPanel::GainsFromFile(const std::string& file, const std::string& controller) {
  gains_from_ = {file, controller, scene_.gain_set};
}

void GainsPanel::PostParam(const ParamView& p, double ramp_s, bool at_reset) {
  Command c;
  c.type = CommandType::kSetParam;
  c.SetName(p.name);
  c.value = p.value;
  c.params_version = scene_.params_version;
  c.ramp_s = ramp_s;
  c.at_reset = at_reset;
  post_(c);
}

void GainsPanel::SyncParams(const Snapshot& snap) {
  // The applied values, as the loop reports them, except the widget being dragged.
  if (snap.params_version != scene_.params_version) return;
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
void GainsPanel::DrawParam(ParamView& p) {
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
  on_rect_("param:" + p.name, ImVec4(ImGui::GetItemRectMin().x, ImGui::GetItemRectMin().y,
                                     ImGui::GetItemRectMax().x, ImGui::GetItemRectMax().y));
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
void GainsPanel::DrawGainSetChooser(const Snapshot& snap) {
  const std::string cur = scene_.gain_set.empty() ? "default" : scene_.gain_set;
  // A gain-set file applied over this controller and set: its name (held for the next reset:
  // the gains still marked -> say so beside them).
  const auto& names = scene_.controller_names;
  const bool from_file = !gains_from_.file.empty() && gains_from_.gain_set == scene_.gain_set &&
                         snap.controller >= 0 && snap.controller < static_cast<int>(names.size()) &&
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
        post_(c);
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
        on_item_(("gain_set_file:" + f).c_str());
      }
    }
    ImGui::EndCombo();
  }
  on_item_("gain_set");
  HelpMarker(
      "default: the project's gains; paper: the paper's literal values (they may diverge); a "
      "file: gains saved with Save gains (gains*.json in the settings folder).");
}

void GainsPanel::DrawGainSets(const Snapshot& snap) {
  DrawGainSetChooser(snap);
  // Gain files (beside the chooser, above the long list of gains), then the Tune and Frequency
  // sections.
  InputString("##gainpath", &gains_path_);
  on_item_("gains_path");
  if (ImGui::Button("Save gains")) SaveGainSet(gains_path_, &gains_message_);
  on_item_("save_gains");
  ImGui::SameLine();
  if (ImGui::Button("Load gains")) LoadGainSet(gains_path_, &gains_message_);
  on_item_("load_gains");
  // A gain set applied mid-run (Load gains, Tune > Apply) is ramped, not stepped: on the same
  // row, so that the gains below do not move.
  SameLineIfFits(5.f * ImGui::GetFontSize());
  offer_->DrawRamp();
  if (!gains_message_.empty()) ImGui::TextWrapped("%s", gains_message_.c_str());
  if (!restored_note_.empty()) {
    ImGui::TextWrapped("%s", restored_note_.c_str());
    on_item_("gains_note");
  }
  GainOfferPopup::Applied applied;
  if (offer_->Draw(&applied)) {
    restored_note_ = applied.note;
    GainsFromFile(applied.file, applied.controller);
  }
}

void GainsPanel::DrawTable(const std::string& controller) {
  // The gains under one collapsible header per group, in the design's order.
  static const char* const kGroups[] = {"sliding surface", "robust term", "observer",
                                        "networks",        "limits",      "other"};
  for (const char* group : kGroups) {
    bool any = false;
    for (const auto& p : params_) any = any || p.group == group;
    if (!any) continue;
    const bool open = ImGui::CollapsingHeader(group, ImGuiTreeNodeFlags_DefaultOpen);
    on_item_((std::string("group:") + group).c_str());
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
    on_item_("reset_pending");
  }
  if (ImGui::Button("Reset weights")) Post(CommandType::kResetWeights);
  HelpMarker(
      "Resets the controller's internal state (RBF weights and observer) at the measured state.");
  ImGui::SameLine();
  if (ImGui::Button("Scenario gains")) {
    auto it = scenario_gains_.find(controller);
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

bool GainsPanel::SaveGainSet(const std::string& path, std::string* msg) const {
  const auto& names = scene_.controller_names;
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

bool GainsPanel::LoadGainSet(const std::string& path, std::string* msg) {
  try {
    const nlohmann::json j = nlohmann::json::parse(ReadInputFile(path, kGainSetFile));
    const auto& names = scene_.controller_names;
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
      pending_scene_version_ = scene_.version;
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
