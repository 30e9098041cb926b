#include "ui/link_panel.h"

#include <imgui.h>

#include <cstdio>
#include <memory>

namespace armlab::ui {

LinkPanel::LinkPanel() {
  scope_.title = "link: joint";
  scope_.unit = "rad";
  real_scope_.title = "simulated vs measured joint";
  real_scope_.unit = "rad";
  tip_scope_.title = "tip, simulated vs measured (real arm FK)";
  tip_scope_.unit = "mm";
  // The Cartesian scopes' axis colours (panel_plots.cpp); the simulated tip in their ghost shade.
  const ImU32 axis[3] = {IM_COL32(235, 80, 70, 255), IM_COL32(90, 200, 90, 255),
                         IM_COL32(80, 140, 245, 255)};
  const char* names[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    tip_scope_.series.push_back(
        {std::string(names[a]) + " sim", 14 + a, GhostColor(axis[a]), true});
    tip_scope_.series.push_back({std::string(names[a]) + " meas", 17 + a, axis[a], true});
  }
}

bool LinkPanel::Ghost(int dof, Eigen::VectorXd* q) const {
  if (!channel_ || !view_.connected || !view_.measured_valid) return false;
  if (dof == 7) {
    *q = view_.q_measured_real;
  } else {
    *q = view_.q_measured;
  }
  return true;
}

void LinkPanel::Post(LinkCommandType type) {
  LinkCommand c;
  c.type = type;
  channel_->Post(c);
}

void LinkPanel::Update() {
  if (!channel_) return;
  channel_->CopyView(&view_);
  for (const LinkJointSample& s : view_.samples) {
    float v[12];
    for (int j = 0; j < 6; ++j) {
      v[j] = static_cast<float>(s.q_desired[j]);
      v[6 + j] = static_cast<float>(s.q_measured[j]);
    }
    // A new connection starts its clock at 0.
    if (history_.end() > history_.begin() && s.t < history_.Time(history_.end() - 1))
      history_.Clear();
    history_.Push(s.t, v);
    if (!s.real) continue;
    float r[20];
    for (int j = 0; j < 7; ++j) {
      r[j] = static_cast<float>(s.q_sim[j]);
      r[7 + j] = static_cast<float>(s.q_meas[j]);
    }
    for (int a = 0; a < 3; ++a) {
      r[14 + a] = static_cast<float>(1e3 * s.p_sim[a]);
      r[17 + a] = static_cast<float>(1e3 * s.p_meas[a]);
    }
    if (real_.end() > real_.begin() && s.t < real_.Time(real_.end() - 1)) real_.Clear();
    real_.Push(s.t, r);
  }
  for (const std::string& e : view_.events) {
    log_.push_back(e);
    if (log_.size() > 200) log_.erase(log_.begin());
  }
}

void LinkPanel::Draw(const SceneInfo& scene) {
  if (!channel_) {
    ImGui::TextWrapped("This build has no robot link (engine/link was not built).");
    return;
  }
  const bool busy = view_.busy;
  const bool connected = view_.connected;
  if (!connected) {  // the connection settings (the port line says them once connected)
    ImGui::BeginDisabled(busy);
    ImGui::InputText("device", device_, sizeof device_);
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("serial port (e.g. /dev/ttyUSB0) or \"emu\" for the emulated robot");
    ImGui::InputText("tables dir", tables_, sizeof tables_);
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("stroke-table CSV directory; empty: built-in linear model");
    ImGui::SliderFloat("link rate", &rate_, 10.f, 100.f, "%.0f Hz");
    ImGui::EndDisabled();
  }
  if (!connected) {
    ImGui::BeginDisabled(busy);
    const bool clicked = ImGui::Button(busy ? "Connecting..." : "Connect");
    if (on_item_) on_item_("link_connect");
    if (clicked) {
      LinkCommand c;
      c.type = LinkCommandType::kConnect;
      c.device = device_;
      c.tables_dir = tables_;
      c.rate_hz = rate_;
      channel_->Post(c);
    }
    ImGui::EndDisabled();
    ImGui::SameLine();
    if (ImGui::Button("Emulated robot")) std::snprintf(device_, sizeof device_, "emu");
  } else {
    ImGui::BeginDisabled(busy);
    if (ImGui::Button("Disconnect")) Post(LinkCommandType::kDisconnect);
    ImGui::SameLine();
    // The button follows the link's state, not the servo bit alone: after an alarm is cleared
    // the board still holds the last target with the servo on (servo off would drop the arm)
    // while the link is "connected" and must be enabled again. One press then enables.
    const bool enabled = view_.state == "enabled";
    const char* label =
        enabled ? "Servo off" : (view_.servo_on ? "Servo on (holding)###servo" : "Servo on");
    if (ImGui::Button(label))
      Post(enabled ? LinkCommandType::kServoOff : LinkCommandType::kServoOn);
    if (!enabled && view_.servo_on && ImGui::IsItemHovered()) {
      ImGui::SetTooltip("the servo holds the last target since the alarm; enable to stream again");
    }
    ImGui::EndDisabled();
    if (on_item_) on_item_("link_servo");
    const char* modes[] = {"Monitor", "Mirror", "Execute"};
    const char* items[] = {"link_mode:monitor", "link_mode:mirror", "link_mode:execute"};
    for (int i = 0; i < 3; ++i) {
      if (i > 0) ImGui::SameLine();
      const bool picked = ImGui::RadioButton(modes[i], &mode_, i);
      if (on_item_) on_item_(items[i]);
      if (picked) {
        LinkCommand c;
        c.type = LinkCommandType::kSetMode;
        c.mode = static_cast<LinkModeChoice>(mode_);
        channel_->Post(c);
      }
    }
    if (mode_ == 2) {
      // The real arm streams its last completed simulated run; other models their q_d(t).
      const bool real = scene.real_arm;
      const bool ready = !real || !view_.sim_run.empty();
      ImGui::BeginDisabled(busy || !ready);
      const bool clicked = ImGui::Button(real ? "Execute the simulated run" : "Execute q_d(t)");
      ImGui::EndDisabled();
      if (on_item_) on_item_("link_execute");
      if (real) {
        ImGui::SameLine();
        if (ready) {
          ImGui::TextDisabled("%s", view_.sim_run.c_str());
        } else {
          ImGui::TextDisabled("(waiting for the simulated run to reach its end)");
        }
      }
      if (clicked) {
        LinkCommand c;
        c.type = LinkCommandType::kExecute;
        c.model = scene.model;
        c.q_d = std::make_shared<const std::vector<Eigen::VectorXd>>(scene.q_d);
        c.dt = scene.dt;
        channel_->Post(c);
      }
    }
    if (view_.alarm) {
      ImGui::TextColored(ImVec4(1, 0.35f, 0.3f, 1), "ALARM: %s", view_.alarm_reason.c_str());
      const bool clear = ImGui::Button("Clear alarm");
      if (on_item_) on_item_("link_clear_alarm");
      if (clear && !busy) Post(LinkCommandType::kClearAlarm);
    }
  }
  ImGui::Text("state %s  mode %s  servo %s", view_.state.c_str(), view_.mode.c_str(),
              view_.servo_on ? "on" : "off");
  if (connected) {
    ImGui::Text("port %s  replies %llu  misses %llu  rtt p99 %.1f ms", view_.device.c_str(),
                static_cast<unsigned long long>(view_.replies),
                static_cast<unsigned long long>(view_.misses), view_.rtt_p99_s * 1e3);
  }
  DrawMessages();
  if (view_.real_arm) {
    DrawReal(scene);
  } else if (history_.end() > history_.begin()) {
    int joint1 = joint_ + 1;
    if (ImGui::SliderInt("joint##link", &joint1, 1, 6, "joint %d")) joint_ = joint1 - 1;
    scope_.series = {{"desired", joint_, IM_COL32(90, 180, 255, 255), true},
                     {"measured", 6 + joint_, IM_COL32(255, 170, 60, 255), true}};
    ScopeView v;
    v.t_end = history_.Time(history_.end() - 1);
    v.window = 10.0;
    DrawScope("linkscope", scope_, history_, v, ImVec2(-1, ImGui::GetFontSize() * 9));
  }
  if (!log_.empty() && ImGui::TreeNode("events")) {
    for (const auto& l : log_) ImGui::TextUnformatted(l.c_str());
    ImGui::TreePop();
  }
}

// The last command's outcome, then what the last Execute of a D-H q_d leaves of the real joint
// limits (armlab link's words).
void LinkPanel::DrawMessages() {
  if (!view_.message.empty()) ImGui::TextWrapped("%s", view_.message.c_str());
  if (view_.execute_note.empty()) return;
  ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.f, 0.75f, 0.3f, 1.f));
  ImGui::TextWrapped("%s", view_.execute_note.c_str());
  ImGui::PopStyleColor();
  if (on_item_) on_item_("link_limits_note");
}

void LinkPanel::DrawReal(const SceneInfo& scene) {
  ImGui::Text("execute %s: simulated joints, unmapped", view_.execute_phase.c_str());
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("streams %s", view_.execute_source.c_str());
  const LinkGap& g = view_.gap;
  if (g.ticks > 0) {
    ImGui::Text("gap simulated - measured (%d replies)", g.ticks);
    ImGui::Text("tip RMS %.3f mm, max %.3f mm", 1e3 * g.tip_rms_m, 1e3 * g.tip_max_m);
  } else {
    ImGui::TextDisabled("gap simulated - measured: no replies while running yet");
  }
  if (on_item_) on_item_("link_gap");
  if (g.ticks > 0 && ImGui::BeginTable("link_gap_joints", 8, ImGuiTableFlags_SizingFixedFit)) {
    ImGui::TableNextRow();
    ImGui::TableNextColumn();
    ImGui::TextDisabled("mrad");
    for (int j = 0; j < 7; ++j) {
      ImGui::TableNextColumn();
      ImGui::TextDisabled("j%d", j + 1);
      if (ImGui::IsItemHovered() && scene.model && scene.model->joints.size() == 7)
        ImGui::SetTooltip("%s", scene.model->joints[static_cast<size_t>(j)].name.c_str());
    }
    const char* rows[2] = {"RMS", "max"};
    for (int r = 0; r < 2; ++r) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(rows[r]);
      for (int j = 0; j < 7; ++j) {
        ImGui::TableNextColumn();
        ImGui::Text("%.3f", 1e3 * (r == 0 ? g.rms[j] : g.max[j]));
      }
    }
    ImGui::EndTable();
  }
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip(
        "against the simulated joints one tick earlier (a reply reports the pose reached "
        "under the previous command); same tick: tip RMS %.3f mm",
        1e3 * g.tip_rms_same_tick_m);
  if (real_.end() <= real_.begin()) return;
  int joint1 = real_joint_ + 1;
  const bool named = scene.model && scene.model->joints.size() == 7;
  const std::string name =
      named ? scene.model->joints[static_cast<size_t>(real_joint_)].name : std::string();
  if (ImGui::SliderInt("joint##real", &joint1, 1, 7, named ? name.c_str() : "joint %d"))
    real_joint_ = joint1 - 1;
  real_scope_.series = {{"simulated", real_joint_, IM_COL32(90, 180, 255, 255), true},
                        {"measured", 7 + real_joint_, IM_COL32(255, 170, 60, 255), true}};
  ScopeView v;
  v.t_end = real_.Time(real_.end() - 1);
  v.window = 10.0;
  const float h = ImGui::GetFontSize() * 6;
  DrawScope("realscope", real_scope_, real_, v, ImVec2(-1, h));
  if (on_item_) on_item_("link_scope_joint");
  DrawScope("tipscope", tip_scope_, real_, v, ImVec2(-1, h));
  if (on_item_) on_item_("link_scope_tip");
}

}  // namespace armlab::ui
